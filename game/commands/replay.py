"""`terra record` and `terra replay`: deterministic input recordings with state hashes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from engine.errors import TerraError
from engine.replay_checks import MAX_HASH_EVERY
from game.commands._checks import input_file, int_in, output_dir, output_file
from game.commands._common import (
    add_app_arguments,
    add_strict_mods,
    add_view_arguments,
    parse_size,
    report_mods,
    scene_config,
)

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    import numpy as np

    from engine.app import App
    from engine.replay import Divergence, Recording
    from engine.replay_seek import SnapshotFile
    from game.cameras import CameraPose

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `record` and `replay` subcommands."""
    p = sub.add_parser("record", help="record scripted input headless into a replay file",
                       description="Run the simulation headless on an input script and write "
                                   "a versioned text replay with per-tick state hashes.")
    p.add_argument("--ticks", type=int_in(1, 10_000_000), default=600,
                   help="ticks to record (default 600)")
    p.add_argument("--input-script", default="flyover", help="input script (flyover, idle)")
    p.add_argument("--out", type=Path, required=True, help="replay file to write")
    add_app_arguments(p)
    add_view_arguments(p)
    p.add_argument("--hash-every", type=int_in(1, MAX_HASH_EVERY), default=1,
                   help="ticks between state hashes (default 1)")
    add_snapshot_argument(p, "OUT")
    p.set_defaults(func=run_record)

    p = sub.add_parser("replay", help="re-run a replay file headless and check its hashes",
                       description="Replay recorded input; with --verify exit 1 naming the "
                                   "first diverging tick and component.")
    p.add_argument("file", type=Path, help="replay file")
    p.add_argument("--verify", action="store_true", help="compare state hashes (exit 1 on a "
                                                         "divergence)")
    p.add_argument("--allow-mods", action="store_true",
                   help="load the mods the recording names (only files whose SHA-256 matches "
                        "the recording); without it a replay with mods is refused")
    p.add_argument("--mod", action="append", default=[], metavar="FILE",
                   help="where to find a recorded mod (matched by file name and SHA-256)")
    p.add_argument("--to", type=int_in(0, 10_000_000), default=None, metavar="TICK",
                   help="seek: restore the last snapshot before TICK and run on to the "
                        "state after TICK, printing its state hashes")
    p.add_argument("--dump", type=Path, default=None, metavar="DIR",
                   help="with --verify: on a divergence write the recorded and replayed "
                        "states (npz) and diff.json naming the fields that differ into DIR")
    p.add_argument("--out", type=Path, default=None,
                   help="render the recording headless: a directory (PNG per frame), a .png "
                        "(the last frame) or an .mp4 playing at the recording's speed")
    p.add_argument("--every", type=int_in(1, 3600), default=2, metavar="TICKS",
                   help="with --out: ticks between frames (default 2: 30 frames a second of "
                        "a 60 Hz recording)")
    p.add_argument("--camera", default=None, metavar="NAME",
                   help="with --out: draw from a named camera (`terra cameras`) instead of the "
                        "recorded one; the terrain still streams around the recorded camera")
    p.add_argument("--size", type=parse_size, default=parse_size("640x360"),
                   help="with --out: frame size WxH (default 640x360)")
    add_strict_mods(p)
    p.set_defaults(func=run_replay)


def add_snapshot_argument(p: argparse.ArgumentParser, out: str) -> None:
    """`--snapshot-every N`, for the commands that record (`record`, `play --record`)."""
    p.add_argument("--snapshot-every", type=int_in(0, 10_000_000), default=600,
                   help=f"ticks between state snapshots, kept in {out}.snapshots, that `terra "
                        "replay --to` seeks from (default 600; 0: none)")


def _make_app(rec: Recording, mods: Sequence[Path] = (), strict_mods: bool = False) -> App:
    """A sim-only demo app for a recording's seed and config, with `mods` (already checked:
    the recording's own mod list is never loaded from here)."""
    from game.scene import build_app

    # where the demo world is cached is this machine's choice, not the recording's
    config = {k: v for k, v in rec.config.items() if k not in ("mods", "world_cache")}
    return build_app(rec.seed, config, gl=None, script=None, mods=list(mods),
                     use_entry_points=False, strict_mods=strict_mods)


class _AppFactory:
    """Makes `_make_app` apps with `mods`, remembers them (to print mod reports) and calls
    `on_tick` (a progress bar's update) once per tick."""

    def __init__(self, mods: Sequence[Path], on_tick: Callable[[], object] | None,
                 strict_mods: bool = False) -> None:
        self.mods, self.on_tick, self.strict_mods = mods, on_tick, strict_mods
        self.apps: list[App] = []

    def __call__(self, rec: Recording) -> App:
        app = _make_app(rec, self.mods, self.strict_mods)
        on_tick = self.on_tick
        if on_tick is not None:
            def tick(_app: App) -> None:
                on_tick()
            app.tick_hooks.append(tick)
        self.apps.append(app)
        return app


def _app_factory(mods: Sequence[Path], on_tick: Callable[[], object] | None = None,
                 strict_mods: bool = False) -> _AppFactory:
    """A factory of `_make_app` apps with `mods` that calls `on_tick` once per tick."""
    return _AppFactory(mods, on_tick, strict_mods)


def run_record(args: argparse.Namespace) -> int:
    """Record and write the file."""
    from engine.input import ScriptedInput
    from engine.interrupts import first_interrupt_only
    from engine.progress import progress_bar
    from engine.replay import RecordingInterrupted, record
    from engine.replay_checks import describe_mods
    from game.input_scripts import get_script
    from game.scene import build_app

    script = get_script(args.input_script)
    output_file(args.out, "--out")
    config = {**scene_config(args), "input_script": args.input_script, "stream_sync": True,
              "mods": describe_mods(args.mod)}
    app = build_app(args.seed, config, gl=None, script=None, mods=args.mod,
                    use_entry_points=False, strict_mods=args.strict_mods)
    interrupted = False
    with first_interrupt_only():  # a second Ctrl-C must not stop the saving of the first
        try:
            try:
                with progress_bar(args.ticks, "record", "tick") as bar:
                    app.tick_hooks.append(lambda _app: bar.update())
                    rec = record(app, ScriptedInput(script, args.input_script), args.ticks,
                                 args.hash_every, args.snapshot_every)
            except RecordingInterrupted as exc:  # Ctrl-C: keep what was recorded
                rec, interrupted = exc.recording, True
            rec.save(args.out)  # before closing: nothing a teardown does can lose it
        finally:
            app.close()
            report_mods(app)
    if interrupted:
        print(f"recorded {rec.ticks} ticks before the interruption -> {args.out}")
        raise KeyboardInterrupt
    print(recorded_line(rec, args.out))
    return 0


def recorded_line(rec: Recording, path: Path) -> str:
    """What a saved recording holds: ticks, hash lines and snapshots, and where it went."""
    snaps = ""
    if rec.snapshots:
        size = sum(r.length for r in rec.snapshots.values()) / len(rec.snapshots)
        snaps = f", {len(rec.snapshots)} snapshots of {size / 1024:.1f} KiB on average"
    return f"recorded {rec.ticks} ticks, {len(rec.hashes)} hash lines{snaps} -> {path}"


def run_replay(args: argparse.Namespace) -> int:
    """Replay (and verify) a file."""
    from engine.machine import engine_version, machine_difference, this_machine
    from engine.progress import progress_bar
    from engine.replay import Recording, verify
    from engine.replay_checks import mod_digest, resolve_mods

    input_file(args.file, "replay")
    for mod in args.mod:
        input_file(mod, "--mod")
    if args.dump is not None and not args.verify:
        raise TerraError("--dump DIR needs --verify (it writes the states of a divergence)")
    if args.dump is not None and args.to is not None:
        raise TerraError("--dump and --to cannot be combined")
    if args.dump is not None:
        output_dir(args.dump, "--dump")
    if args.out is None and args.camera is not None:
        raise TerraError("--camera NAME needs --out (it chooses the view of the rendered frames)")
    if args.out is not None:
        if args.dump is not None:
            raise TerraError("--dump and --out cannot be combined")
        from game.commands.render import check_render_out

        check_render_out(args.out, 1, args.size)
    rec = Recording.load(args.file)
    for key in rec.ignored_settings:
        print(f"terra replay: note: {args.file}: the recorded setting {key} is ignored (the "
              "mod watchdog's settings are never taken from a recording)", file=sys.stderr)
    mods = resolve_mods(rec.config.get("mods", []), args.allow_mods, args.mod)
    for path in mods:  # the user allowed code to run: say exactly which files
        print(f"terra replay: note: loading mod {path.stem} from {path} (SHA-256 "
              f"{mod_digest(path)[:12]}... matches the recording)", file=sys.stderr)
    if args.out is not None or args.to is not None:
        status = _render(args, rec, mods) if args.out is not None else _seek(args, rec, mods)
        if rec.modified:  # after the run: an error stays the one line it prints
            print(f"terra replay: {args.file} was modified after recording (checksum "
                  "mismatch); its snapshots are still checked by their digests",
                  file=sys.stderr)
        return status
    recorded, running = rec.machine.engine, engine_version()
    if args.verify and recorded is not None and recorded != running:
        print(f"terra replay: {args.file}: recorded on terra {recorded}, verified on terra "
              f"{running}: the hashes may differ", file=sys.stderr)
    dumped: dict[str, Any] = {}

    def dump(app: App, div: Divergence) -> None:
        from engine.replay_seek import dump_divergence

        dumped.update(dump_divergence(app, div, rec, _snapshots(args.file, rec), args.dump))

    with progress_bar(rec.ticks, "replay", "tick") as bar:
        factory = _app_factory(mods, bar.update, args.strict_mods)
        try:
            divergence, checks = verify(rec, factory, dump if args.dump is not None else None)
        finally:
            for app in factory.apps:
                report_mods(app)
    if not args.verify:
        print(f"replayed {rec.ticks} ticks")
        return 0
    if divergence is not None:
        print(f"terra replay: {args.file}: {divergence}", file=sys.stderr)
        if dumped:
            print(f"terra replay: {_dump_summary(dumped)} -> {args.dump}", file=sys.stderr)
        return 1
    machines = machine_difference(rec.machine, this_machine(factory.apps[-1]))
    where = f" ({machines})" if machines else ""
    print(f"replay verified: {rec.ticks} ticks, {checks} hash checks match{where}")
    return 0


def _snapshots(path: Path, rec: Recording) -> SnapshotFile | None:
    """The recording's snapshots file, or None (with a note) when it has none or it is gone."""
    from engine.replay import snapshot_path
    from engine.replay_seek import SnapshotFile

    if not rec.snapshots:
        return None
    side = snapshot_path(path)
    if not side.exists() and not side.is_symlink():
        print(f"terra replay: {side} is missing: running from the first tick",
              file=sys.stderr)
        return None
    return SnapshotFile(rec, side)


def _seek(args: argparse.Namespace, rec: Recording, mods: list[Path]) -> int:
    """`--to TICK`: restore the nearest snapshot, run to the tick, print its state hashes."""
    import time

    from engine.replay_seek import seek

    if not 0 <= args.to < rec.ticks:
        raise TerraError(f"--to {args.to}: {args.file} has ticks 0..{rec.ticks - 1}")
    snaps = _snapshots(args.file, rec)
    factory = _app_factory(mods, None, args.strict_mods)
    began = time.perf_counter()
    try:
        result = seek(rec, factory, args.to, snaps)
        try:
            hashes = result.app.state_hashes()
        finally:
            result.app.close()
    finally:
        for app in factory.apps:
            report_mods(app)
    took = time.perf_counter() - began
    start = ("the first tick" if result.start is None
             else f"the snapshot of tick {result.start}")
    print(f"seek to tick {args.to} from {start}: {result.ran} ticks run, "
          f"{result.checks} hash checks, {took:.2f} s")
    print("state " + " ".join(f"{k}={v}" for k, v in hashes.items()))
    if result.divergence is not None:
        print(f"terra replay: {args.file}: {result.divergence}", file=sys.stderr)
        return 1
    return 0


def _dump_summary(dumped: dict[str, Any]) -> str:
    """One line: which fields differ at which tick (or why no recorded state was dumped)."""
    if dumped.get("recorded") is None:
        return f"dumped the replayed state of tick {dumped['tick']} ({dumped['note']})"
    fields = [d["key"] for d in dumped["differences"]]
    what = ", ".join(fields[:6]) + (f" and {len(fields) - 6} more" if len(fields) > 6 else "")
    return (f"states at tick {dumped['tick']} (first divergence at {dumped['diverged_at']}): "
            f"{len(fields)} field(s) differ: {what or 'none (only the hash line differs)'}")


def _render(args: argparse.Namespace, rec: Recording, mods: list[Path]) -> int:
    """`--out`: replay headless with rendering, a frame every `--every` ticks, checking the
    recorded hashes on the way (a divergence is reported, exit 1, after the frames)."""
    from engine.gpu.context import create_headless_context
    from engine.input import InputSource, RecordedInput
    from engine.progress import progress_bar
    from engine.replay import hash_mismatch
    from game.cameras import NamedCameras
    from game.commands.render import video_rate
    from game.headless import FrameWriter
    from game.scene import build_app

    last = rec.ticks - 1 if args.to is None else args.to
    if not 0 <= last < rec.ticks:
        raise TerraError(f"--to {args.to}: {args.file} has ticks 0..{rec.ticks - 1}")
    config = {k: v for k, v in rec.config.items() if k not in ("mods", "world_cache")}
    app = build_app(rec.seed, config, create_headless_context(), args.size, mods=mods,
                    script=None, use_entry_points=False, strict_mods=args.strict_mods)
    divergence: Divergence | None = None
    try:
        pose = None
        if args.camera is not None:
            cameras = app.resources.get(NamedCameras)
            if cameras is None:
                raise TerraError(f"--camera {args.camera}: the recording's "
                                 f"{config.get('scene', 'world')} scene has no named cameras")
            pose = cameras.get(args.camera)
        app.resources[InputSource] = RecordedInput(rec.events)
        app.start()
        fps = video_rate(app.clock.rate_hz, args.every)
        frames = (last + 1) // args.every + (1 if (last + 1) % args.every else 0)
        with FrameWriter(args.out, fps) as writer, \
                progress_bar(frames, "replay", "frame") as bar:
            for t in range(last + 1):
                app.tick()
                if divergence is None:
                    divergence = hash_mismatch(rec, t, app)
                if (t + 1) % args.every == 0 or t == last:
                    writer.add(_frame(app, pose))
                    report_mods(app)
                    bar.update()
    finally:
        app.close()
        report_mods(app)
    where = writer.paths[0] if len(writer.paths) == 1 else args.out
    print(f"rendered {writer.count} frames of ticks 0..{last} ({fps:g} frames a second) "
          f"-> {where}")
    if divergence is not None:
        print(f"terra replay: {args.file}: {divergence}", file=sys.stderr)
        return 1
    return 0


def _frame(app: App, pose: CameraPose | None) -> np.ndarray:
    """Render one frame (from `pose` if given, the simulation's camera put back after)."""
    import esper
    import numpy as np

    from engine.components import Camera

    camera_type = Camera
    if app.runtime is None:
        raise TerraError("rendering frames needs an app with a GL context")

    app.activate()
    saved = [(c.position, c.yaw, c.pitch) for _, c in esper.get_component(camera_type)]
    if pose is not None:
        for _, cam in esper.get_component(camera_type):
            pose.apply(cam)
    try:
        app.frame(0.0)
        return np.ascontiguousarray(app.runtime.read_output()[..., :3])
    finally:
        app.activate()
        for (_, cam), (position, yaw, pitch) in zip(esper.get_component(camera_type), saved,
                                                     strict=True):
            cam.position, cam.yaw, cam.pitch = position, yaw, pitch
