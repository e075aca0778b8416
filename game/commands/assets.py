"""`terra assets build`: generate the plant models (OBJ + MTL + PNG) into assets/models/."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `assets` command with its `build` subcommand."""
    p = sub.add_parser("assets", help="generate the procedural assets")
    asub = p.add_subparsers(dest="assets_command", metavar="SUBCOMMAND")
    build = asub.add_parser("build", help="write every plant model to assets/models/<name>/")
    build.add_argument("--out", default=None, help="output folder (default: assets/models)")
    build.add_argument("--seed", type=int, default=7, help="generator seed (default 7)")
    build.add_argument("--only", nargs="*", default=None, help="plant names to build")
    build.set_defaults(func=_build)
    prev = asub.add_parser("preview", help="render every plant side by side to a PNG (headless)")
    prev.add_argument("--out", default="out/plants.png", help="PNG path (default out/plants.png)")
    prev.add_argument("--size", default="1200x400", help="WIDTHxHEIGHT (default 1200x400)")
    prev.set_defaults(func=_preview)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _build(args: argparse.Namespace) -> int:
    from pathlib import Path

    from engine.assets.obj import load_obj
    from engine.errors import TerraError
    from engine.paths import ASSETS
    from game.plants import PLANTS, budget, build_plant

    out = Path(args.out) if args.out else ASSETS / "models"
    names = args.only or list(PLANTS)
    unknown = [n for n in names if n not in PLANTS]
    if unknown:
        raise TerraError(f"unknown plant(s) {', '.join(unknown)}; known: {', '.join(PLANTS)}")
    for name in names:
        obj = build_plant(name, out, args.seed)
        model = load_obj(obj, root=out)
        tris = model.triangle_count
        flag = "" if tris <= budget(name) else f"  OVER BUDGET ({budget(name)})"
        print(f"{name:<10} {tris:>5} triangles  {len(model.parts)} parts  -> {obj}{flag}")
        for w in model.warnings:
            print(f"  warning: {w}")
    return 0


def _preview(args: argparse.Namespace) -> int:
    from pathlib import Path

    from engine.errors import TerraError
    from game.plant_preview import render_gallery

    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        raise TerraError(f"--size {args.size!r}: expected WIDTHxHEIGHT, e.g. 1200x400") from None
    print(render_gallery(Path(args.out), (w, h)))
    return 0
