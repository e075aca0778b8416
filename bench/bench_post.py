"""Cost of each post effect on this machine's GL (llvmpipe here), the report's version
against the better one, at 480x270 and 960x540.

Each pass is timed with `ctx.finish()` fences around it (the profiler's fenced-CPU mode,
the only meaningful one on a software renderer); an effect's cost is the sum of its
passes' times in a frame. The variants of one effect are measured in alternating runs
(A, B, A, B, ...), each run the median of a few frames after a warm-up frame that
recompiles the graph; the figure is the median over runs. Scene: the small mesh scene
with every effect on (plants off, so the frame is quick to repeat).

    python bench/bench_post.py [--runs 5] [--frames 3] [--sizes 480x270,960x540] [--smoke]
"""

from __future__ import annotations

import argparse
import statistics

from common import parse_args

from engine.gpu.context import create_headless_context
from engine.gpu.timers import PassTimer
from game.scene import build_app

# (effect, settings group whose passes are summed, the variants to alternate)
CASES = [
    ("ssao", "ssao", [("report", {"ssao.method": "report"}), ("gtao", {"ssao.method": "gtao"})]),
    ("god rays", "god_rays", [("mitchell", {})]),
    ("bloom", "bloom", [("report", {"bloom.method": "report"}),
                        ("pyramid", {"bloom.method": "pyramid"})]),
    ("tone mapping", "tonemap", [("aces", {"tonemap.operator": "aces"}),
                                 ("report", {"tonemap.operator": "report"}),
                                 ("reinhard", {"tonemap.operator": "reinhard"}),
                                 ("fusion", {"tonemap.operator": "fusion"})]),
    ("auto exposure", "exposure", [("log-average", {})]),
]
ALL_ON = {"ssao.enabled": "true", "god_rays.enabled": "true", "bloom.enabled": "true",
          "exposure.enabled": "true", "vegetation.enabled": "false"}


def effect_ms(app, group: str) -> float:  # type: ignore[no-untyped-def]
    """This frame's time of the passes of `group` (tone mapping: the operator's pass and
    the luminance chain it reads; auto exposure: its pass and the luminance chain)."""
    times = app.profiler.last_frame("gpu")
    total = 0.0
    for p in app.compiled.passes:
        groups = {f.split(":")[0] for f in p.features}
        if group in groups or (p.name == "luminance" and group in ("exposure",)):
            total += times.get(p.name, 0.0)
    return total


def measure(size: tuple[int, int], runs: int, frames: int) -> list[tuple[str, str, float]]:
    gl = create_headless_context()
    app = build_app(0, {"scene": "mesh", "mesh_size": 129, "settings": dict(ALL_ON)}, gl=gl,
                    size=size, script=None, use_entry_points=False, profile=True)
    app.profiler.keep_frames = 4
    out = []
    try:
        app.start()
        app.pass_timer = PassTimer(gl, app.profiler, mode="fenced-cpu")
        app.frame(app.clock.dt)
        for effect, group, variants in CASES:
            samples: dict[str, list[float]] = {name: [] for name, _ in variants}
            for _ in range(runs):
                for name, settings in variants:  # alternated: A, B, A, B, ...
                    for k, v in settings.items():
                        app.settings.set(k, v)
                    app.frame(app.clock.dt)  # recompile, prepare, warm
                    run = []
                    for _ in range(frames):
                        app.frame(app.clock.dt)
                        run.append(effect_ms(app, group))
                    samples[name].append(statistics.median(run))
            for name, _ in variants:
                out.append((effect, name, statistics.median(samples[name])))
    finally:
        app.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--sizes", default="480x270,960x540")
    args = parse_args(parser, smoke={"runs": 1, "frames": 1, "sizes": "64x36"})
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    results = {s: measure(s, args.runs, args.frames) for s in sizes}  # type: ignore[arg-type]
    header = f"{'effect':14} {'version':12}" + "".join(f"{f'{w}x{h} ms':>14}" for w, h in sizes)
    print(f"median of {args.runs} alternated runs x median of {args.frames} frames, "
          "fenced per-pass time")
    print(header)
    for i, (effect, name, _) in enumerate(results[sizes[0]]):
        print(f"{effect:14} {name:12}" + "".join(f"{results[s][i][2]:14.2f}" for s in sizes))


if __name__ == "__main__":
    main()
