"""The water images of docs/water.md: river, lake shore, the fluid's buffers, the filters.

Run: python bench/water_images.py [--out docs/images]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from PIL import Image


def render(camera: str, size: tuple[int, int], view: list[str] | None = None,
           settings: dict[str, str] | None = None) -> np.ndarray:
    from engine.gpu.context import create_headless_context
    from game.scene import build_app

    config: dict[str, object] = {"camera": camera, "settings": settings or {}}
    if view:
        config["buffer_view"] = view
    app = build_app(0, config, create_headless_context(), size, script="idle",
                    use_entry_points=False)
    try:
        app.start()
        app.frame(1 / 60)
        return app.runtime.read_output()[..., :3].copy()
    finally:
        app.close()


def filters(size: tuple[int, int]) -> np.ndarray:
    """Normals of a ball of particles: raw, then each filter, side by side."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from engine.gpu.context import create_headless_context
    from tests.water_scenes import ball, look_at_camera
    from tests.water_scenes import render as render_particles

    gl = create_headless_context()
    pts = ball((0.0, 0.0, 0.0), 3.0, 0.5)
    tiles = []
    for settings in ({"water.filter_radius": 0.0}, {"water.filter": "gaussian"},
                     {"water.filter": "narrow-range"}, {"water.filter": "bilateral"}):
        out = render_particles(gl, pts, look_at_camera((0.0, 0.0, 15.0), (0.0, 0.0, 0.0)),
                               settings, size=size)
        n = out["fluid_normal"]
        tiles.append(((n[..., :3] * 0.5 + 0.5) * 255 * (n[..., 3:] > 0)).astype(np.uint8))
    return np.concatenate(tiles, axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/images"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    images = {
        "water_river.png": render("river", (320, 180)),
        "water_spring.png": render("spring", (320, 180)),
        "water_lake_shore.png": render("lake", (320, 180)),
        "water_buffers.png": render("spring", (320, 180),
                                    ["ldr", "fluid_depth", "fluid_thickness", "fluid_normal"]),
        "water_filters.png": filters((96, 72)),
    }
    for name, img in images.items():
        Image.fromarray(img).quantize(colors=192).save(args.out / name, optimize=True)
        print(args.out / name)


if __name__ == "__main__":
    main()
