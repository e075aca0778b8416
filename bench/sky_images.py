"""Render the sky documentation images (docs/images/sky_*.png) at 320x180 on the headless
context: noon, sunset, night (turned towards the moon) and the buffer view of the cascades.

    python bench/sky_images.py [--out docs/images]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import esper
import numpy as np
from PIL import Image

from engine.components import Camera
from engine.gpu.context import create_headless_context
from engine.sky_model import moon_direction
from game.scene import build_app

SIZE = (320, 180)


def shot(gl, out: Path, tod: float, config: dict | None = None, turn=None, frames: int = 2) -> None:
    app = build_app(0, {"time_of_day": tod, **(config or {})}, gl, SIZE, script=None,
                    use_entry_points=False)
    try:
        app.start()
        if turn is not None:
            turn(esper.get_component(Camera)[0][1])
        for _ in range(frames):
            app.frame(1 / 60)
        img = np.ascontiguousarray(app.runtime.read_output()[..., :3])
    finally:
        app.close()
    Image.fromarray(img).save(out)
    print(out, "mean", img.reshape(-1, 3).mean(axis=0).round(1))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/images"))
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    gl = create_headless_context()
    shot(gl, args.out / "sky_noon.png", 0.5)
    shot(gl, args.out / "sky_sunset.png", 0.735, turn=lambda c: setattr(c, "yaw", -2.2))
    shot(gl, args.out / "sky_sunset_west.png", 0.735,
         turn=lambda c: (setattr(c, "yaw", 0.97), setattr(c, "pitch", -0.1)))

    def to_moon(cam: Camera) -> None:
        m = moon_direction(0.9, 0.6, 0.42)
        cam.yaw = math.atan2(-m[0], -m[2])
        cam.pitch = math.asin(m[1]) - 0.32

    shot(gl, args.out / "sky_night.png", 0.9, {"settings": {"sky.cloud_coverage": "0.3"}},
         turn=to_moon)
    shot(gl, args.out / "sky_cascades.png", 0.4,
         {"buffer_view": ["ldr", "shadow_map"]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
