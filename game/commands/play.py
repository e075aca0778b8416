"""`terra play` (a window) and `terra demo` (a window, or headless frames without a display)."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

from engine.errors import TerraError
from engine.interrupts import first_interrupt_only
from game.commands._checks import int_in, output_file
from game.commands._common import add_app_arguments, report_mods, report_reloads, scene_config
from game.commands.replay import add_snapshot_argument, recorded_line
from game.presets import HEADLESS_PRESET, choose_preset

if TYPE_CHECKING:
    from collections.abc import Mapping

    import moderngl

    from engine.app import App
    from engine.gpu.window import GlfwWindow

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `play` and `demo` subcommands."""
    p = sub.add_parser("play", help="play the demo in a window (WASD, Q/E, mouse, Esc)",
                       description="Open a window and fly over the terrain: W/S forward/back, "
                                   "A/D strafe, Q/E down/up, Shift faster, mouse to look, Esc "
                                   "to quit.")
    add_app_arguments(p, size="1280x720", preset=None)
    p.add_argument("--frames", type=int_in(0, 10_000_000), default=0,
                   help="quit after N frames (default 0: run until closed)")
    p.add_argument("--record", type=Path, default=None, metavar="FILE",
                   help="record the live input and state hashes into a replay file")
    add_snapshot_argument(p, "FILE")
    p.add_argument("--screenshot", type=Path, default=None,
                   help="save the window's last frame to this PNG when quitting")
    p.add_argument("--no-watch", action="store_true",
                   help="do not reload shaders and --mod files when they change on disk")
    p.set_defaults(func=run_play)

    p = sub.add_parser("demo", help="the demo: a window with a display, else headless frames",
                       description="With a display, same as `terra play`; without one, render "
                                   "frames headless and print their paths.")
    add_app_arguments(p, size="960x540", preset=None)
    p.add_argument("--frames", type=int_in(0, 100_000), default=None,
                   help="frames to show: headless default 4; in a window 0 or none runs until "
                        "closed")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="headless output dir")
    p.set_defaults(func=run_demo)


def run_play(args: argparse.Namespace) -> int:
    """Open the window and run the frame loop."""
    from engine.gpu.window import GlfwWindow
    from engine.input import InputSource, QueuedInput
    from game.scene import build_app
    from systems.present import Window

    if args.record:
        output_file(args.record, "--record")
    if getattr(args, "screenshot", None):
        output_file(args.screenshot, "--screenshot", (".png",))
    config = scene_config(args)
    events = QueuedInput()
    window = GlfwWindow(args.size, "terra", events)
    settings = dict(config.get("settings") or {})  # type: ignore[call-overload]
    why = None
    if "graphics.preset" not in settings:  # chosen from the renderer: speed matters here
        preset, why = choose_preset(window.gl.info["GL_RENDERER"])
        config["settings"] = {"graphics.preset": preset, **settings}
    if args.record:  # replays need the streamed blocks to arrive at the same ticks
        from engine.replay_checks import describe_mods

        config.update(stream_sync=True, mods=describe_mods(args.mod))
    app = build_app(args.seed, config, window.gl, window.size, mods=args.mod, script=None,
                    use_entry_points=not args.no_entry_point_mods, strict_mods=args.strict_mods)
    app.resources[InputSource] = events
    app.resources[Window] = window
    app.profiler.enabled = True  # per-pass times for the HUD (F2), the last frames only
    app.profiler.keep_frames = 4
    if not getattr(args, "no_watch", False):
        from engine.hot_reload import HotReload

        app.hot_reload = HotReload()
    frame_times: list[float] = []
    recorder = None
    with first_interrupt_only():  # a second Ctrl-C must not stop the saving of the first
        try:
            app.start()
            report_mods(app)
            print(start_line(app, window.gl, window.size, config, why), flush=True)
            if app.hot_reload is not None:
                print("terra play: reloading shaders and --mod files when they change "
                      "(--no-watch: off)", flush=True)
            if args.record:
                from engine.replay import Recorder

                recorder = Recorder(app, events, snapshot_every=args.snapshot_every)
            interrupted = False
            try:
                _frame_loop(app, window, args.frames, frame_times)
            except KeyboardInterrupt:  # Ctrl-C: stop cleanly, keep what was recorded
                interrupted = True
            if recorder is not None:  # first: a screenshot that cannot be written loses nothing
                rec = recorder.finish(app, interrupted=interrupted)
                rec.save(args.record)
                print(recorded_line(rec, args.record))
            if getattr(args, "screenshot", None) and not interrupted:
                _screenshot(window, args.screenshot)
            print(exit_summary(frame_times[1:]), flush=True)  # the first includes the start
            if interrupted:
                raise KeyboardInterrupt
        finally:
            app.close()
            report_mods(app)  # failures in teardown too
            window.close()
    return 0


def _frame_loop(app: App, window: GlfwWindow, frames: int, frame_times: list[float]) -> int:
    """Draw frames until the window closes or `frames` (> 0) were shown; return the count.

    Each frame's time goes into `frame_times`; fps and frame time show in the window title.
    """
    last = time.perf_counter()
    title_at = last
    shown = 0
    while not window.should_close():
        size = window.poll()
        if size[0] > 0 and size[1] > 0:
            app.resize(size)
        _menu_input(app, window)
        now = time.perf_counter()
        app.frame(now - last)
        report_mods(app)  # a mod dropped this frame: its one line now
        report_reloads(app)
        frame_times.append(now - last)
        last = now
        shown += 1
        if now - title_at > 0.5:
            recent = frame_times[-30:]
            ms = 1e3 * sum(recent) / len(recent)
            window.set_title(f"terra  {1e3 / ms:5.1f} fps  {ms:6.2f} ms")
            title_at = now
        if frames and shown >= frames:
            break
    return shown


def start_line(app: App, gl: moderngl.Context, size: tuple[int, int],
               config: Mapping[str, object], why: str | None = None) -> str:
    """One line: window size, GL renderer, OpenCL device, world, the preset (and `why` it
    was chosen, when the renderer chose it)."""
    try:
        from engine.gpu.cl import create_cl_context

        cl = create_cl_context().name
    except Exception as exc:  # no OpenCL: say so, the demo runs without it
        cl = f"none ({type(exc).__name__})"
    world = config.get("world") or f"generated demo world (seed {app.seed})" \
        if config.get("scene", "world") == "world" else f"{config.get('scene')} scene"
    preset = app.settings.value("graphics.preset")
    return (f"terra play: {size[0]}x{size[1]}, GL {gl.info['GL_RENDERER']}, OpenCL {cl}, "
            f"world {world}, preset {preset}" + (f" ({why}; --preset to choose)" if why else ""))


def exit_summary(frame_times: list[float]) -> str:
    """Frames, mean and p99 frame time."""
    import numpy as np

    if not frame_times:
        return "terra play: 0 frames"
    ms = np.asarray(frame_times) * 1e3
    return (f"terra play: {len(ms) + 1} frames, mean {ms.mean():.2f} ms "
            f"({1e3 / ms.mean():.1f} fps), p99 {np.percentile(ms, 99):.2f} ms")


def _menu_input(app: App, window: GlfwWindow) -> None:
    """Free the cursor while the menu shows and hand the mouse to it."""
    from systems.menu import UiInput

    ui = app.resources.get(UiInput)
    shown = bool(app.settings.value("menu.enabled")) if ui is not None else False
    window.set_ui_mode(shown)
    if ui is not None:
        if shown:
            ui.pos, ui.down = window.mouse()
            ui.wheel, window.wheel = window.wheel, 0.0
        else:
            ui.pos, ui.down = (-1.0, -1.0), (False, False, False)


def _screenshot(window: GlfwWindow, path: Path) -> None:
    """Save what the window's framebuffer shows, atomically: a failed write keeps the old file."""
    import numpy as np
    from PIL import Image

    from engine.atomic import atomic_path

    w, h = window.size
    data = np.frombuffer(window.screen.read(viewport=(0, 0, w, h), components=3), np.uint8)
    existed = path.exists()
    try:
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            Image.fromarray(data.reshape(h, w, 3)[::-1]).save(f, format="PNG")
            f.flush()
            os.fsync(f.fileno())
    except OSError as exc:
        kept = "the file there is unchanged" if existed else "no file written"
        raise TerraError(f"--screenshot {path}: cannot write the PNG "
                         f"({exc.strerror or exc}); {kept}") from None
    print(path)


def run_demo(args: argparse.Namespace) -> int:
    """Play with a display, else render headless frames and print their paths."""
    from engine.gpu.context import has_display

    if has_display():
        args.frames = args.frames or 0
        args.record = args.screenshot = None
        return run_play(args)
    from game.commands.render import check_render_out, render_headless

    args.frames = args.frames or 4
    check_render_out(args.out, args.frames, args.size)
    args.default_preset = HEADLESS_PRESET
    config = scene_config(args)
    print("no display found: rendering the demo headless")
    return render_headless(args, config, ticks_per_frame=60)
