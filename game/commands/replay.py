"""`terra record` and `terra replay`: deterministic input recordings with state hashes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from game.commands._common import add_app_arguments, require_positive, scene_config

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `record` and `replay` subcommands."""
    p = sub.add_parser("record", help="record scripted input headless into a replay file",
                       description="Run the simulation headless on an input script and write "
                                   "a versioned text replay with per-tick state hashes.")
    p.add_argument("--ticks", type=int, default=600, help="ticks to record (default 600)")
    p.add_argument("--input-script", default="flyover", help="input script (flyover, idle)")
    p.add_argument("--out", type=Path, required=True, help="replay file to write")
    add_app_arguments(p)
    p.add_argument("--hash-every", type=int, default=1, help="ticks between state hashes")
    p.set_defaults(func=run_record)

    p = sub.add_parser("replay", help="re-run a replay file headless and check its hashes",
                       description="Replay recorded input; with --verify exit 1 naming the "
                                   "first diverging tick and component.")
    p.add_argument("file", type=Path, help="replay file")
    p.add_argument("--verify", action="store_true", help="compare state hashes (exit 1 on a "
                                                         "divergence)")
    p.set_defaults(func=run_replay)


def _make_app(rec):  # type: ignore[no-untyped-def]
    """A sim-only demo app for a recording's seed and config."""
    from game.scene import build_app

    return build_app(rec.seed, rec.config, gl=None, script=None,
                     mods=rec.config.get("mods", []), use_entry_points=False)


def run_record(args: argparse.Namespace) -> int:
    """Record and write the file."""
    from engine.input import ScriptedInput
    from engine.replay import record
    from game.input_scripts import get_script
    from game.scene import build_app

    require_positive(args.ticks, "--ticks")
    require_positive(args.hash_every, "--hash-every")
    script = get_script(args.input_script)
    config = {**scene_config(args), "input_script": args.input_script, "stream_sync": True,
              "mods": [str(m) for m in args.mod]}
    app = build_app(args.seed, config, gl=None, script=None, mods=args.mod,
                    use_entry_points=False)
    try:
        rec = record(app, ScriptedInput(script, args.input_script), args.ticks, args.hash_every)
    finally:
        app.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rec.save(args.out)
    print(f"recorded {rec.ticks} ticks, {len(rec.hashes)} hash lines -> {args.out}")
    return 0


def run_replay(args: argparse.Namespace) -> int:
    """Replay (and verify) a file."""
    from engine.replay import Recording, verify

    rec = Recording.load(args.file)
    divergence, checks = verify(rec, _make_app)
    if not args.verify:
        print(f"replayed {rec.ticks} ticks")
        return 0
    if divergence is not None:
        print(f"terra replay: {args.file}: {divergence}", file=sys.stderr)
        return 1
    print(f"replay verified: {rec.ticks} ticks, {checks} hash checks match")
    return 0
