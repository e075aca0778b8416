"""`terra assets build`: generate the plant models (OBJ + MTL + PNG) into assets/models/."""

from __future__ import annotations

import argparse
import sys

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `assets` command with its `build` subcommand."""
    from ._checks import seed
    from ._common import parse_size

    p = sub.add_parser("assets", help="generate the procedural assets",
                       description="Generate the plant models (OBJ + MTL + PNG) or render them "
                                   "side by side.")
    asub = p.add_subparsers(dest="assets_command", metavar="SUBCOMMAND")
    build = asub.add_parser("build", help="write every plant model to assets/models/<name>/",
                            description="Write every plant model (or --only some) to "
                                        "<out>/<name>/ and print its triangle count.")
    build.add_argument("--out", default=None, help="output folder (default: assets/models)")
    build.add_argument("--seed", type=seed, default=7, help="generator seed (default 7)")
    build.add_argument("--only", nargs="+", default=None, metavar="NAME",
                       help="plant names to build (default: all)")
    build.set_defaults(func=_build)
    prev = asub.add_parser("preview", help="render every plant side by side to a PNG (headless)",
                           description="Render every plant model side by side into one PNG "
                                       "(headless EGL).")
    prev.add_argument("--out", default="out/plants.png", help="PNG path (default out/plants.png)")
    prev.add_argument("--size", type=parse_size, default="1200x400",
                      help="WIDTHxHEIGHT (default 1200x400)")
    prev.set_defaults(func=_preview)
    p.set_defaults(func=lambda args: _missing())


def _missing() -> int:
    from engine.errors import TerraError

    raise TerraError("give a subcommand: build, preview")


def _build(args: argparse.Namespace) -> int:
    from pathlib import Path

    from engine.assets.obj import load_obj
    from engine.errors import TerraError
    from engine.paths import ASSETS
    from game.plants import PLANTS, budget, build_plant

    from ._checks import output_dir

    out = Path(args.out) if args.out else ASSETS / "models"
    names = args.only or list(PLANTS)
    unknown = [n for n in names if n not in PLANTS]
    if unknown:
        raise TerraError(f"unknown plant(s) {', '.join(unknown)}; known: {', '.join(PLANTS)}")
    output_dir(out, "--out")
    from engine.progress import progress_bar

    with progress_bar(len(names), "assets", "model") as bar:
        for name in names:
            obj = build_plant(name, out, args.seed)
            model = load_obj(obj, root=out)
            tris = model.triangle_count
            flag = "" if tris <= budget(name) else f"  OVER BUDGET ({budget(name)})"
            bar.write(f"{name:<10} {tris:>5} triangles  {len(model.parts)} parts  -> {obj}{flag}",
                      file=sys.stdout)
            for w in model.warnings:
                bar.write(f"  warning: {w}", file=sys.stdout)
            bar.update()
    return 0


def _preview(args: argparse.Namespace) -> int:

    from game.plant_preview import render_gallery

    from ._checks import output_file

    out = output_file(args.out, "--out", (".png",))
    print(render_gallery(out, args.size))
    return 0
