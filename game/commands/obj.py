"""`terra obj info FILE`: import an OBJ and print its parts, materials and warnings."""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `obj` command with its `info` subcommand."""
    p = sub.add_parser("obj", help="inspect Wavefront OBJ/MTL models")
    osub = p.add_subparsers(dest="obj_command", metavar="SUBCOMMAND")
    info = osub.add_parser("info", help="import FILE and summarize parts, materials, warnings")
    info.add_argument("file", help="the .obj file")
    info.add_argument("--root", default=None,
                      help="asset root that referenced files must stay under (default: the "
                           "file's folder)")
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")
    info.set_defaults(func=_info)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _info(args: argparse.Namespace) -> int:
    from engine.assets.obj import load_obj
    from engine.errors import TerraError

    try:
        model = load_obj(args.file, root=args.root)
    except TerraError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(model.to_json(), indent=2))
        return 0
    print(f"{model.source}: {len(model.parts)} parts, {model.triangle_count} triangles")
    for part in model.parts:
        print(f"  {part.name:<20} {part.material.name:<16} {part.vertex_count:>8} vertices "
              f"{part.triangle_count:>8} triangles")
    for w in model.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return 0
