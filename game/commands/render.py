"""`terra render`: headless frames of the demo along the default camera path."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from engine.errors import TerraError
from game.commands._checks import float_in, int_in, output_dir, output_file, require_memory
from game.commands._common import (
    add_app_arguments,
    add_view_arguments,
    check_streamed_blocks,
    placed_camera,
    report_mods,
    scene_config,
)

if TYPE_CHECKING:
    import numpy as np

__all__ = ["register", "render_headless"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `render` subcommand."""
    p = sub.add_parser("render", help="render frames headless to PNG files or an MP4 video",
                       description="Render the demo headless (EGL) along the default camera "
                                   "path (the 'flyover' input script).")
    add_app_arguments(p)
    p.add_argument("--frames", type=int_in(1, 100_000), default=1,
                   help="number of frames (default 1)")
    p.add_argument("--ticks-per-frame", type=int_in(0, 3600), default=10,
                   help="simulation ticks between frames, 0..3600 (default 10 = 1/6 s); an "
                        ".mp4 plays at the simulation's speed (60 ticks a second / N)")
    p.add_argument("--out", type=Path, default=Path("out/render"),
                   help="a directory (PNG per frame), a .png file or an .mp4 file")
    p.add_argument("--script", default=None,
                   help="input script for the camera path (default: flyover; with --camera, "
                        "--pos or --look-at: idle)")
    add_view_arguments(p)
    p.add_argument("--time-of-day", type=float_in(0.0, 1.0), default=None,
                   help="sun time 0..1 (0.5 noon)")
    p.add_argument("--view", default=None, metavar="NAMES",
                   help="split-screen buffer view of comma-separated graph resources, "
                        "e.g. ldr,albedo,normal,depth,shadow_map")
    p.add_argument("--menu", action="store_true",
                   help="draw the graphics menu over the frames (same as --set menu.enabled=true)")
    p.add_argument("--hud", action="store_true",
                   help="draw the HUD: fps, frame time, per-pass times (profiler on)")
    p.add_argument("--debug", choices=("clipmap-levels", "wireframe", "texel-density"),
                   default=None, help="clipmap debug view: colour by level, wireframe, or the "
                   "texel density (red: texels per repeat along the most stretched direction / 4)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Render and print the written paths."""
    check_render_out(args.out, args.frames, args.size)
    config = scene_config(args)
    if args.time_of_day is not None:
        config["time_of_day"] = args.time_of_day
    if args.view is not None:  # checked against the graph once the app is built
        config["buffer_view"] = [n.strip() for n in args.view.split(",") if n.strip()]
    overlays = {"menu.enabled": "true"} if args.menu else {}
    if args.hud:
        overlays["hud.enabled"] = "true"
        config["profile"] = True
    if overlays:
        given = config.get("settings")
        config["settings"] = {**(given if isinstance(given, dict) else {}), **overlays}
    script = args.script or ("idle" if placed_camera(args) else "flyover")
    return render_headless(args, config, args.ticks_per_frame, script, args.debug)


def check_render_out(out: Path, frames: int, size: tuple[int, int]) -> None:
    """Check --out (a folder, a .png or an .mp4) and the memory the frames need, up front."""
    out = Path(out)
    if out.suffix.lower() in (".png", ".mp4"):
        output_file(out, "--out", (".png", ".mp4"))
    elif out.suffix:
        raise TerraError(f"--out {out}: give a directory, a .png file or an .mp4 file")
    else:
        output_dir(out, "--out")
    require_memory(frames * size[0] * size[1] * 4, f"{frames} frames of {size[0]}x{size[1]}")


def video_rate(ticks_per_second: float, ticks_per_frame: int) -> float:
    """Frames a second at which a video of frames `ticks_per_frame` ticks apart plays at the
    simulation's speed (30 for frames of one instant, `--ticks-per-frame 0`)."""
    return ticks_per_second / ticks_per_frame if ticks_per_frame > 0 else 30.0


def render_headless(args: argparse.Namespace, config: dict[str, object], ticks_per_frame: int,
                    script: str = "flyover", debug: str | None = None) -> int:
    """Build the demo headless, render `args.frames` frames, write them to `args.out`."""
    from engine.gpu.context import create_headless_context
    from engine.progress import progress_bar
    from game.headless import render_frames, write_outputs
    from game.input_scripts import get_script
    from game.scene import build_app

    get_script(script)  # an unknown name fails before the world is built
    app = build_app(args.seed, config, create_headless_context(), args.size, mods=args.mod,
                    script=script, use_entry_points=not args.no_entry_point_mods,
                    profile=bool(config.get("profile")), strict_mods=args.strict_mods)
    try:
        if debug:
            from systems.clipmap import set_debug_view

            set_debug_view(app, debug)
        with progress_bar(args.frames, "render", "frame") as bar:
            def on_frame(i: int, img: np.ndarray) -> None:
                report_mods(app)
                bar.update()

            images = render_frames(app, args.frames, ticks_per_frame, on_frame=on_frame)
        check_streamed_blocks(app)
        report_mods(app)
        for path in write_outputs(images, args.out, video_rate(app.clock.rate_hz, ticks_per_frame)):
            print(path)
    finally:
        app.close()
        report_mods(app)  # failures in teardown too
    return 0
