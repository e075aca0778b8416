"""`terra record` and `terra replay`: deterministic input recordings with state hashes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from game.commands._checks import input_file, int_in, output_file
from game.commands._common import add_app_arguments, add_strict_mods, report_mods, scene_config

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from engine.app import App
    from engine.replay import Recording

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
    p.add_argument("--hash-every", type=int_in(1, 10_000_000), default=1,
                   help="ticks between state hashes (default 1)")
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
    add_strict_mods(p)
    p.set_defaults(func=run_replay)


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
    try:
        with progress_bar(args.ticks, "record", "tick") as bar:
            app.tick_hooks.append(lambda _app: bar.update())
            rec = record(app, ScriptedInput(script, args.input_script), args.ticks,
                         args.hash_every)
    except RecordingInterrupted as exc:  # Ctrl-C: keep what was recorded
        rec, interrupted = exc.recording, True
    finally:
        app.close()
        report_mods(app)
    rec.save(args.out)
    if interrupted:
        print(f"recorded {rec.ticks} ticks before the interruption -> {args.out}")
        raise KeyboardInterrupt
    print(f"recorded {rec.ticks} ticks, {len(rec.hashes)} hash lines -> {args.out}")
    return 0


def run_replay(args: argparse.Namespace) -> int:
    """Replay (and verify) a file."""
    from engine.machine import engine_version, machine_difference, this_machine
    from engine.progress import progress_bar
    from engine.replay import Recording, verify
    from engine.replay_checks import resolve_mods

    input_file(args.file, "replay")
    for mod in args.mod:
        input_file(mod, "--mod")
    rec = Recording.load(args.file)
    mods = resolve_mods(rec.config.get("mods", []), args.allow_mods, args.mod)
    recorded, running = rec.machine.engine, engine_version()
    if args.verify and recorded is not None and recorded != running:
        print(f"terra replay: {args.file}: recorded on terra {recorded}, verified on terra "
              f"{running}: the hashes may differ", file=sys.stderr)
    with progress_bar(rec.ticks, "replay", "tick") as bar:
        factory = _app_factory(mods, bar.update, args.strict_mods)
        try:
            divergence, checks = verify(rec, factory)
        finally:
            for app in factory.apps:
                report_mods(app)
    if not args.verify:
        print(f"replayed {rec.ticks} ticks")
        return 0
    if divergence is not None:
        print(f"terra replay: {args.file}: {divergence}", file=sys.stderr)
        return 1
    machines = machine_difference(rec.machine, this_machine(factory.apps[-1]))
    where = f" ({machines})" if machines else ""
    print(f"replay verified: {rec.ticks} ticks, {checks} hash checks match{where}")
    return 0
