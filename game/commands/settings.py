"""`terra settings`: every feature setting with its type, default, range and help."""

from __future__ import annotations

import argparse
import json

from game.commands._common import add_strict_mods
from game.presets import PRESETS

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `settings` subcommand."""
    p = sub.add_parser("settings", help="list every feature setting (for --set KEY=VALUE)",
                       description="List the settings of every render feature (and of the mods "
                                   "given with --mod): key, type, default, range or choices, "
                                   "and a line of help. Any engine command takes "
                                   "--set KEY=VALUE to change one.")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of a table")
    p.add_argument("--mod", action="append", default=[], metavar="FILE",
                   help="also list the settings of this mod; repeatable")
    add_strict_mods(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the demo without a GPU (a small mesh scene) and list its settings."""
    from game.commands._checks import input_file
    from game.commands._common import report_mods
    from game.scene import build_app

    for mod in args.mod:
        input_file(mod, "--mod")
    app = build_app(0, {"scene": "mesh", "mesh_size": 33}, gl=None, script=None, mods=args.mod,
                    use_entry_points=False, strict_mods=args.strict_mods)
    try:
        report_mods(app)
        infos = app.settings.describe()
    finally:
        app.close()
    if args.json:  # the preset setting's entry also says what each preset sets
        print(json.dumps([{**i.to_dict(), **({"presets": PRESETS} if i.key == "graphics.preset"
                                             else {})} for i in infos], indent=2))
        return 0
    width = max(len(i.key) for i in infos)
    for i in infos:
        limits = (f"[{i.range[0]:g}, {i.range[1]:g}]" if i.range else
                  "|".join(i.choices) if i.choices else "")
        print(f"{i.key:{width}}  {i.type:5}  default {i.default!s:8} {limits:16} {i.help}")
    print("\npresets (--preset NAME; --set changes apply on top):")
    for name, values in PRESETS.items():
        what = ", ".join(f"{k}={v}" for k, v in values.items()) or "every setting at its default"
        print(f"  {name:7} {what}")
    return 0
