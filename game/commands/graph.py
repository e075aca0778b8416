"""`terra graph`: print the demo's compiled frame graph (or its DOT)."""

from __future__ import annotations

import argparse

from game.commands._checks import int_in
from game.commands._common import add_app_arguments, report_mods, scene_config

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `graph` subcommand."""
    p = sub.add_parser("graph", help="print the compiled frame graph",
                       description="Compile the demo's frame graph without a GPU and print "
                                   "stages with their passes and the resource versions they read and "
                                   "write, resources with formats and lifetimes, "
                                   "aliasing and texture units.")
    add_app_arguments(p, size="1280x720")
    p.add_argument("--dot", action="store_true", help="print Graphviz DOT instead")
    p.add_argument("--json", action="store_true",
                   help="print passes (stage, versions read and written), resources and texture "
                        "units as JSON")
    p.add_argument("--max-units", type=int_in(1, 1024), default=16,
                   help="texture units to plan for (default 16, GL 3.3's minimum)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compile and print."""
    from game.scene import build_app

    app = build_app(args.seed, scene_config(args), gl=None, size=args.size, mods=args.mod, script=None,
                    use_entry_points=not args.no_entry_point_mods, strict_mods=args.strict_mods)
    try:
        # No app.start(): the graph needs no system set up, and setting up would run the
        # river's SPH warm-up (seconds) for nothing. This compile drops mods that break it.
        app.check_settings()  # an unknown --set key is an error, as at start
        compiled = app.compile_graph(args.size, args.max_units)
        print(compiled.to_json() if args.json else compiled.to_dot() if args.dot
              else compiled.describe())
        report_mods(app)
    finally:
        app.close()
    return 0
