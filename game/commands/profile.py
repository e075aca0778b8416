"""`terra profile`: per-system and per-pass frame timings to trace.json, summary.txt, frames.png.

`terra profile --compare A B` reads two such folders instead and reports, per span, both
runs' median and p95, the ratios, and the changes beyond the noise measured within the runs
(see `engine.profile_compare`), with a side-by-side chart.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from game.commands._checks import float_in, int_in, output_dir
from game.commands._common import (
    add_app_arguments,
    add_view_arguments,
    placed_camera,
    report_mods,
    scene_config,
)

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["register", "profile_app", "compare"]

DEFAULT_OUT = Path("out/profile")
DEFAULT_COMPARE_OUT = Path("out/profile-compare")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `profile` subcommand."""
    p = sub.add_parser("profile", help="profile frames headless (Chrome trace, summary, chart)",
                       description="Render frames headless with one tick per frame, timing "
                                   "every system (CPU) and every pass (CPU and GPU); or, with "
                                   "--compare, compare two profile folders.")
    add_app_arguments(p, size="640x360")
    add_view_arguments(p)
    p.add_argument("--frames", type=int_in(1, 100_000), default=60,
                   help="frames to profile (default 60)")
    p.add_argument("--out", type=Path, default=None,
                   help=f"output directory (default {DEFAULT_OUT}; with --compare "
                        f"{DEFAULT_COMPARE_OUT})")
    c = p.add_argument_group("comparing two profiles")
    c.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"), default=None,
                   help="compare profile folders A and B (as --out writes them): per system and "
                        "pass both medians and p95s, the ratios B/A, the significant changes; "
                        "writes compare.txt and compare.png")
    c.add_argument("--warmup", type=int_in(0, 100_000), default=2,
                   help="first frames of each run left out of the comparison (default 2)")
    c.add_argument("--alpha", type=float_in(1e-9, 0.5), default=0.01,
                   help="chance of flagging any change between runs of the same code "
                        "(default 0.01)")
    c.add_argument("--min-change", type=float_in(0.0, 100.0), default=0.10,
                   help="smallest relative change of a mean or median flagged "
                        "(default 0.10: 10%%)")
    p.set_defaults(func=run)


def profile_app(app: App, frames: int, out: Path) -> dict[str, Path]:
    """Run `frames` frames of one tick each with the profiler on; write the reports."""
    from engine.gpu.timers import PassTimer
    from engine.progress import progress_bar

    app.profiler.enabled = True
    app.start()
    if app.gl is not None:
        app.pass_timer = PassTimer(app.gl, app.profiler)
    with progress_bar(frames, "profile", "frame") as bar:
        for _ in range(frames):
            app.frame(app.clock.dt)
            bar.update()
    return app.profiler.write(out)


def compare(a: Path, b: Path, out: Path, warmup: int = 2, alpha: float = 0.01,
            min_change: float = 0.10) -> tuple[str, dict[str, Path]]:
    """Compare profile folders `a` and `b`; write compare.txt and compare.png into `out`.

    Returns the report and the written paths.
    """
    from engine.atomic import atomic_path, atomic_write_bytes
    from engine.errors import TerraError
    from engine.profile_compare import compare_chart, compare_profiles, compare_report
    from engine.profiler import read_profile

    pa, pb = read_profile(a), read_profile(b)
    frames = [len({s.frame for s in p.spans}) for p in (pa, pb)]
    for folder, n in zip((a, b), frames, strict=True):
        if n <= warmup:
            raise TerraError(f"profile {folder}: {n} frame(s), not more than --warmup {warmup}")
    notes = [f"frames compared: A {frames[0] - warmup}, B {frames[1] - warmup} "
             f"(first {warmup} of each left out); tests: the mean per frame (block bootstrap) and "
             f"the typical frame (paired sign test), Holm-corrected, alpha {alpha:g}, changes "
             f"of at least {min_change:.0%}"]
    if pa.gpu_mode != pb.gpu_mode:
        notes.append(f"warning: gpu timing differs (A {pa.gpu_mode}, B {pb.gpu_mode}); "
                     "the gpu rows are not comparable")
    changes = compare_profiles(pa, pb, warmup=warmup, alpha=alpha, min_change=min_change)
    report = compare_report(changes, str(a), str(b), tuple(notes))
    paths = {"report": out / "compare.txt", "chart": out / "compare.png"}
    atomic_write_bytes(paths["report"], report.encode())
    with atomic_path(paths["chart"]) as tmp:
        compare_chart(pa, pb, changes, tmp, labels=(str(a), str(b)), warmup=warmup)
    return report, paths


def run(args: argparse.Namespace) -> int:
    """Profile and print the written paths (or compare two profiles and print the report)."""
    if args.compare is not None:
        out = output_dir(args.out or DEFAULT_COMPARE_OUT, "--out")
        first, second = args.compare
        report, paths = compare(first, second, out, args.warmup, args.alpha, args.min_change)
        print(report, end="")
        for path in paths.values():
            print(path)
        return 0

    from engine.gpu.context import create_headless_context
    from game.scene import build_app

    args.out = output_dir(args.out or DEFAULT_OUT, "--out")
    config = scene_config(args)
    gl = create_headless_context()
    app = build_app(args.seed, config, gl, args.size, profile=True, mods=args.mod,
                    script="idle" if placed_camera(args) else "flyover",
                    use_entry_points=not args.no_entry_point_mods, strict_mods=args.strict_mods)
    try:
        paths = profile_app(app, args.frames, args.out)
        report_mods(app)
    finally:
        app.close()
        report_mods(app)  # failures in teardown too
    print(f"gpu timing: {app.profiler.gpu_mode}")
    for path in paths.values():
        print(path)
    return 0
