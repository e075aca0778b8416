"""What the demo frame submits at each quality preset: draw calls, instances, triangles,
state changes, program and texture binds per frame, and the CPU time of the vegetation pass.

    python bench/bench_submitted.py [--size 640x360] [--frames 12] [--presets low,medium,high,report]
        [--smoke]

Each preset builds the demo in its own app (the default camera along the flyover script,
one tick per frame), profiles `--frames` frames and prints the medians per frame from the
profile (engine.gpu.draw_stats). The counts are the same on any machine for the same code
and settings; the vegetation pass's CPU time is this machine's (on a software rasterizer it
is mostly the driver's vertex processing inside the draw calls).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
from common import parse_args

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from engine.gpu.context import create_headless_context  # noqa: E402
from engine.gpu.draw_stats import COUNTS  # noqa: E402
from game.commands.profile import profile_app  # noqa: E402
from game.scene import build_app  # noqa: E402


def measure(gl: object, preset: str, size: tuple[int, int], frames: int, out: Path
            ) -> tuple[dict[str, float], float]:
    """Median counts per frame and the vegetation pass's median CPU ms at `preset`."""
    app = build_app(0, {"settings": {"graphics.preset": preset}}, gl, size, profile=True,
                    use_entry_points=False)
    try:
        profile_app(app, frames, out)
        per_frame = list(app.profiler.frame_counts().values())
        veg = [s.duration_ns / 1e6 for s in app.profiler.spans
               if s.category == "pass" and s.name == "gbuffer.vegetation"]
    finally:
        app.close()
    counts = {k: float(np.median([getattr(c, k) for c in per_frame])) for k in COUNTS}
    return counts, float(np.median(veg)) if veg else 0.0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", default="640x360", help="frame size")
    p.add_argument("--frames", type=int, default=12, help="profiled frames per preset")
    p.add_argument("--presets", default="low,medium,high,report", help="presets, comma-separated")
    args = parse_args(p, smoke={"size": "48x27", "frames": 1, "presets": "low,high"})
    size = tuple(int(v) for v in args.size.split("x"))
    gl = create_headless_context()
    heads = ("draws", "instances", "triangles", "states", "programs", "textures")
    print(f"per frame at {args.size}, median of {args.frames} frames")
    print(f"{'preset':8} " + " ".join(f"{h:>10}" for h in heads) + f" {'veg CPU ms':>11}")
    with tempfile.TemporaryDirectory() as tmp:
        for preset in args.presets.split(","):
            counts, veg = measure(gl, preset, size, args.frames, Path(tmp) / preset)
            print(f"{preset:8} " + " ".join(f"{counts[k]:10.0f}" for k in COUNTS)
                  + f" {veg:11.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
