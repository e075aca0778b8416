"""Cost of the deferred `lighting` pass by its variants on this machine's GL (llvmpipe
here), on the demo scene at 640x360, and how far each variant's picture is from the
defaults'.

Variants: the defaults (aerial perspective from the `sky.aerial` LUT, the report's 5x5
shadow taps), `sky.aerial=march` (integrated per pixel) and `shadow.filter=bilinear`
(four bilinear compares). They alternate (A, B, C, A, B, C, ...) on one standing camera,
each run the median of a few fenced frames after a frame that applies the setting; the
figure is the median over runs. The `sky.aerial` LUT pass is timed in the frame that
draws it (the first with the camera standing; later frames keep it). MAE: the mean
absolute difference of the final 8-bit picture from the defaults', over the channels,
in 1/255.

    python bench/bench_lighting.py [--runs 5] [--frames 3] [--size 640x360] [--smoke]

Against an older checkout, the whole frame alternated between two processes:
`bench/bench_frame.py --base PATH --profile-out DIR`, then `terra profile --compare
DIR/base DIR/new` (its `gpu lighting` row).
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
from common import parse_args

from engine.gpu.context import create_headless_context
from engine.gpu.timers import PassTimer
from game.scene import build_app

DEFAULTS = {"sky.aerial": "lut", "shadow.filter": "report"}
VARIANTS = [("defaults (lut, report)", {}),
            ("sky.aerial=march", {"sky.aerial": "march"}),
            ("shadow.filter=bilinear", {"shadow.filter": "bilinear"})]


def measure(size: tuple[int, int], runs: int, frames: int) -> tuple[dict[str, float],
                                                                       dict[str, float], float]:
    """(lighting ms per variant, picture MAE per variant, the aerial LUT pass's ms)."""
    gl = create_headless_context()
    app = build_app(0, {"settings": {"sky.day_length": "0"}}, gl=gl, size=size, script=None,
                    use_entry_points=False, profile=True)
    samples: dict[str, list[float]] = {name: [] for name, _ in VARIANTS}
    pictures: dict[str, np.ndarray] = {}
    try:
        app.start()
        app.pass_timer = PassTimer(gl, app.profiler, mode="fenced-cpu")
        app.frame(app.clock.dt)
        lut_ms = app.profiler.last_frame("gpu").get("sky.aerial", 0.0)
        for _ in range(runs):
            for name, settings in VARIANTS:
                for k, v in {**DEFAULTS, **settings}.items():
                    app.settings.set(k, v)
                app.frame(app.clock.dt)  # the setting applied, the programs warm
                run = []
                for _ in range(frames):
                    app.frame(app.clock.dt)
                    run.append(app.profiler.last_frame("gpu").get("lighting", 0.0))
                samples[name].append(statistics.median(run))
                pictures.setdefault(name, app.runtime.read_output()[..., :3].astype(np.float64))
    finally:
        app.close()
    ref = pictures[VARIANTS[0][0]]
    mae = {name: float(np.abs(pictures[name] - ref).mean()) for name, _ in VARIANTS}
    return {n: statistics.median(s) for n, s in samples.items()}, mae, lut_ms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--size", default="640x360")
    args = parse_args(parser, smoke={"runs": 1, "frames": 1, "size": "64x36"})
    size = tuple(int(v) for v in args.size.split("x"))
    ms, mae, lut_ms = measure(size, args.runs, args.frames)  # type: ignore[arg-type]
    base = ms[VARIANTS[0][0]]
    print(f"lighting at {args.size}: median of {args.runs} alternated runs x median of "
          f"{args.frames} frames, fenced pass time")
    print(f"{'variant':26} {'ms':>9} {'/ defaults':>11} {'MAE /255':>9}")
    for name, _ in VARIANTS:
        print(f"{name:26} {ms[name]:9.2f} {ms[name] / max(base, 1e-9):11.2f} {mae[name]:9.3f}")
    print(f"sky.aerial LUT pass, the frame it is drawn in: {lut_ms:.2f} ms")


if __name__ == "__main__":
    main()
