"""Render the post chain's comparison images for docs/post.md into docs/images/.

Each strip is the same demo frame with an effect off and its versions on, left to right,
labelled; plus the menu and the HUD drawn headless over the demo.

    python bench/post_images.py [--size 320x180] [--out docs/images]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import esper
import numpy as np
from PIL import Image, ImageDraw

from engine.components import Camera, Sun
from engine.gpu.context import create_headless_context
from game.scene import build_app
from systems.menu import MenuModel

SUN_VIEW = {"yaw": -2.17, "pitch": 0.02}  # towards the sun (azimuth 0.6) at time 0.27


def frame(gl, size, settings, time_of_day=0.33, view=None, buffers=None, frames=2,  # type: ignore[no-untyped-def]
          azimuth=None):
    config = {"settings": settings, "time_of_day": time_of_day}
    app = build_app(0, config, gl, size, script=None, use_entry_points=False)
    try:
        app.start()
        if view:
            for _, cam in esper.get_component(Camera):
                cam.yaw, cam.pitch = view["yaw"], view["pitch"]
        if azimuth is not None:
            for _, sun in esper.get_component(Sun):
                sun.azimuth = azimuth
        if buffers:
            app.resources[MenuModel].show(buffers)
        for _ in range(frames):
            app.run_ticks(10)
            app.frame(0.0)
        return np.ascontiguousarray(app.runtime.read_output()[..., :3])
    finally:
        app.close()


def strip(images, labels, path: Path) -> None:
    h, w = images[0].shape[:2]
    out = Image.new("RGB", (w * len(images), h))
    draw = ImageDraw.Draw(out)
    for i, (img, label) in enumerate(zip(images, labels, strict=True)):
        out.paste(Image.fromarray(img), (i * w, 0))
        draw.rectangle((i * w + 2, 2, i * w + 8 + 6 * len(label), 14), fill=(0, 0, 0))
        draw.text((i * w + 5, 3), label, fill=(255, 255, 160))
    out.save(path, optimize=True)
    print(path)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default="320x180")
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    args.out.mkdir(parents=True, exist_ok=True)
    gl = create_headless_context()
    on = "true"
    # SSAO: the frame, and the `ao` buffer itself
    strip([frame(gl, size, {}), frame(gl, size, {"ssao.enabled": on, "ssao.method": "report"}),
           frame(gl, size, {"ssao.enabled": on, "ssao.method": "gtao"})],
          ["ssao off", "ssao report", "ssao gtao"], args.out / "ssao.png")
    strip([frame(gl, size, {"ssao.enabled": on, "ssao.method": m}, buffers=["ao"])
           for m in ("report", "gtao")], ["ao: report", "ao: gtao"], args.out / "ssao_buffer.png")
    sun = {"view": SUN_VIEW, "time_of_day": 0.27}
    rays = {"view": {"yaw": -2.0, "pitch": 0.05}, "time_of_day": 0.259, "azimuth": 0.75}
    strip([frame(gl, size, {}, **rays), frame(gl, size, {"god_rays.enabled": on}, **rays),
           frame(gl, size, {"god_rays.enabled": on, "god_rays.exposure": "2.5"}, **rays)],
          ["god rays off", "god rays on", "exposure 2.5"], args.out / "god_rays.png")
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' scenes
    from tests.test_post_effects import render_rays  # the test's ridge half across the sun

    off_r, _ = render_rays(gl, 0.0, False)
    on_r, _ = render_rays(gl, 0.0, True)
    gain = np.clip((on_r - off_r) * 4.0, 0, 255)
    strip([np.ascontiguousarray(np.kron(a, np.ones((2, 2, 1))).astype(np.uint8))
           for a in (off_r, on_r, gain)], ["ridge: off", "ridge: on", "gain x4"],
          args.out / "god_rays_ridge.png")
    strip([frame(gl, size, {}, **sun),
           frame(gl, size, {"bloom.enabled": on, "bloom.method": "report"}, **sun),
           frame(gl, size, {"bloom.enabled": on, "bloom.method": "pyramid"}, **sun)],
          ["bloom off", "bloom report", "bloom pyramid"], args.out / "bloom.png")
    strip([frame(gl, size, {"exposure.enabled": on, "tonemap.operator": op}, **sun)
           for op in ("aces", "report", "reinhard", "fusion")],
          ["aces (auto exp.)", "report local", "reinhard 2002", "exposure fusion"],
          args.out / "tonemap.png")
    strip([frame(gl, size, {}, **sun), frame(gl, size, {"exposure.enabled": on}, **sun)],
          ["fixed exposure", "auto exposure"], args.out / "exposure.png")
    big = (size[0] * 2, size[1] * 2)
    Image.fromarray(frame(gl, big, {"menu.enabled": on, "ssao.enabled": on})).save(
        args.out / "menu.png", optimize=True)
    Image.fromarray(frame(gl, big, {"menu.enabled": on, "ssao.enabled": on,
                                    "bloom.enabled": on},
                          buffers=["ldr", "ao", "bloom_up1", "depth"])).save(
        args.out / "menu_buffers.png", optimize=True)
    print(args.out / "menu.png", args.out / "menu_buffers.png")


if __name__ == "__main__":
    main()
