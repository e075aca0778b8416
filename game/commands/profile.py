"""`terra profile`: per-system and per-pass frame timings to trace.json, summary.txt, frames.png."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from game.commands._checks import int_in, output_dir
from game.commands._common import add_app_arguments, report_mods, scene_config

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["register", "profile_app"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `profile` subcommand."""
    p = sub.add_parser("profile", help="profile frames headless (Chrome trace, summary, chart)",
                       description="Render frames headless with one tick per frame, timing "
                                   "every system (CPU) and every pass (CPU and GPU).")
    add_app_arguments(p, size="640x360")
    p.add_argument("--frames", type=int_in(1, 100_000), default=60,
                   help="frames to profile (default 60)")
    p.add_argument("--out", type=Path, default=Path("out/profile"), help="output directory")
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


def run(args: argparse.Namespace) -> int:
    """Profile and print the written paths."""
    from engine.gpu.context import create_headless_context
    from game.scene import build_app

    output_dir(args.out, "--out")
    config = scene_config(args)
    gl = create_headless_context()
    app = build_app(args.seed, config, gl, args.size, profile=True, mods=args.mod,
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
