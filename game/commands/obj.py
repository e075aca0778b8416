"""`terra obj info FILE`: import an OBJ and print its parts, materials and warnings."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from engine.assets.model import Model

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `obj` command with its `info` subcommand."""
    p = sub.add_parser("obj", help="inspect Wavefront OBJ/MTL models",
                       description="Inspect Wavefront OBJ/MTL models as the engine imports them.")
    osub = p.add_subparsers(dest="obj_command", metavar="SUBCOMMAND")
    info = osub.add_parser("info", help="import FILE and summarize parts, materials, warnings",
                           description="Import each FILE and print its parts, materials and "
                                       "warnings (warnings on stderr).")
    info.add_argument("file", nargs="+", help="the .obj file(s)")
    info.add_argument("--root", default=None,
                      help="asset root that referenced files must stay under (default: the "
                           "file's folder)")
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")
    info.set_defaults(func=_info)
    p.set_defaults(func=lambda args: _missing())


def _missing() -> int:
    from engine.errors import TerraError

    raise TerraError("give a subcommand: info")


def _info(args: argparse.Namespace) -> int:
    from engine.assets.obj import load_obj
    from engine.progress import progress_bar

    models = []
    for f in args.file:  # a bar over the faces triangulated, on a terminal after 2 s
        with progress_bar(None, f"obj {Path(f).name}", "face") as bar:
            def show(done: int, total: int, bar: object = bar) -> None:
                bar.total = total  # type: ignore[attr-defined]
                bar.update(done - bar.n)  # type: ignore[attr-defined]

            models.append(load_obj(f, root=args.root, progress=show))
    if args.json:
        out = [m.to_json() for m in models]
        print(json.dumps(out[0] if len(out) == 1 else out, indent=2))
        return 0
    for model in models:
        _print_model(model)
    return 0


def _print_model(model: Model) -> None:
    """The text summary of one model; warnings on stderr."""
    print(f"{model.source}: {len(model.parts)} parts, {model.triangle_count} triangles")
    for part in model.parts:
        print(f"  {part.name:<20} {part.material.name:<16} {part.vertex_count:>8} vertices "
              f"{part.triangle_count:>8} triangles")
    for w in model.warnings:
        print(f"warning: {w}", file=sys.stderr)
