"""`terra worldgen`: generate a world from a recipe, write a relief preview, print figures.

The handler is split so that other options (writing into a world store, a scheduler) can
reuse its parts: `build_recipe(args)` makes the recipe, `generate(recipe, args)` makes the
world and its timings, `report(...)` prints or writes the results.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

__all__ = ["register", "build_recipe", "generate", "report", "ProgressBar", "MAX_STORE_SIZE"]

MAX_STORE_SIZE = (1 << 20) + 1  # vertices per side; a store of 256-blocks then has 16 M rows
BYTES_PER_VERTEX = 64  # peak of in-memory generation, measured about 50 at size 1025


def register(sub: Any) -> None:
    """Add the `worldgen` subcommand."""
    from ._checks import int_in, seed

    p = sub.add_parser("worldgen", help="generate a terrain world (report chapter 1.1)",
                       description="Generate a terrain world from a seeded recipe: in memory "
                                   "(relief picture, timings, statistics) or, with --out, tile "
                                   "by tile into a resumable world store.")
    p.add_argument(
        "--size",
        type=int_in(3, MAX_STORE_SIZE),
        default=None,
        help="vertices per side (default 1025, or the config's size); 2**n+1 suits diamond-square",
    )
    p.add_argument("--seed", type=seed, default=None,
                   help="world seed, 0..2**32-1 (default 1, or the config's)")
    p.add_argument(
        "--config",
        metavar="world.toml",
        default=None,
        help="world recipe (TOML); --seed/--method override it, --size must match",
    )
    p.add_argument(
        "--method",
        choices=("gradient", "noisemap", "diamond-square"),
        default=None,
        help="base terrain method (default: gradient)",
    )
    p.add_argument(
        "--preview",
        metavar="relief.png",
        default=None,
        help="write a shaded relief picture coloured by material (in-memory worlds only, "
             "not with --out)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object with timings and stats")
    p.add_argument(
        "--dump-recipe",
        metavar="world.toml",
        default=None,
        help="write the recipe used (TOML) to this file (with --out too, before generating)",
    )
    p.add_argument("--workers", type=int_in(1, 256), default=None,
                   help="threads (default: up to 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    from ._worldgen_store import add_store_arguments

    add_store_arguments(p)
    p.set_defaults(func=handler)


def build_recipe(args: argparse.Namespace) -> Any:
    """The recipe from --config (if any) with --size/--seed/--method applied."""
    from engine.errors import TerraError
    from engine.terrain.placement import default_recipe
    from engine.terrain.recipe import WorldRecipe

    if args.config:
        from ._checks import input_file

        input_file(args.config, "--config")
        recipe = WorldRecipe.from_toml(args.config)
        if recipe.size > MAX_STORE_SIZE:  # the cap --size has
            raise TerraError(f"{args.config}: key 'size': {recipe.size} is above the largest "
                             f"world, {MAX_STORE_SIZE} vertices per side")
        if args.size is not None and args.size != recipe.size:
            raise TerraError(
                f"{args.config}: --size {args.size} differs from the config's size "
                f"{recipe.size} (biome positions are in cells; edit the config)"
            )
        if args.seed is not None:
            recipe.seed = args.seed
    else:
        size = 1025 if args.size is None else args.size
        if size < 3:
            raise TerraError(f"--size must be >= 3, got {size}")
        recipe = default_recipe(size, 1 if args.seed is None else args.seed)
    if args.method:
        recipe.method = args.method
    recipe.validate(args.config or "command line")
    return recipe


class ProgressBar:
    """The stage-by-stage progress of in-memory generation: `progress(stage, fraction)`."""

    def __init__(self, enabled: bool) -> None:
        from engine.progress import progress_bar

        self._bar = progress_bar(100, "worldgen", "%", enabled)
        self._last = 0

    def __call__(self, stage: str, fraction: float) -> None:
        """Move the bar to `fraction` of the whole, naming the stage."""
        pct = max(0, min(100, int(fraction * 100)))
        if pct != self._last:
            self._bar.set_description(f"worldgen {stage}", refresh=False)
            self._bar.update(pct - self._last)
            self._last = pct

    def close(self) -> None:
        """Remove the bar."""
        self._bar.close()


def generate(recipe: Any, args: argparse.Namespace) -> tuple[Any, dict[str, float], float]:
    """Generate the whole world: (TerrainArrays, timings per stage, total seconds)."""
    from engine.terrain.pipeline import generate_world

    bar = ProgressBar(not args.no_progress)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    try:
        world = generate_world(recipe, bar, workers=args.workers, timings=timings)
    finally:
        bar.close()
    return world, timings, time.perf_counter() - t0


def report(
    recipe: Any, world: Any, timings: dict[str, float], total: float, args: argparse.Namespace
) -> None:
    """Write the preview and recipe (if asked) and print JSON or a short summary."""
    from engine.terrain.preview import save_relief, terrain_stats

    if args.preview:
        t = time.perf_counter()
        save_relief(world, args.preview)
        timings["preview"] = time.perf_counter() - t
    if args.dump_recipe:
        from ._worldgen_store import write_recipe

        write_recipe(recipe, args.dump_recipe)
    t = time.perf_counter()
    stats = terrain_stats(world)
    timings["stats"] = time.perf_counter() - t
    if args.json:
        out = {
            "size": recipe.size,
            "seed": recipe.seed,
            "method": recipe.method,
            "total_s": round(total, 4),
            "timings": {k: round(v, 4) for k, v in timings.items()},
            "stats": stats,
        }
        print(json.dumps(out))
    else:
        print(
            f"world {recipe.size}x{recipe.size} seed {recipe.seed} ({recipe.method}): "
            f"{total:.2f} s, height {stats['min']:.1f}..{stats['max']:.1f} m"
        )


def check_outputs(recipe: Any, args: argparse.Namespace) -> None:
    """Check output paths and, for an in-memory world, the memory it needs, before any work."""
    from engine.errors import TerraError

    from ._checks import output_file, require_memory

    if args.out and args.preview:
        # the store is written tile by tile so that the whole world is never in memory;
        # a relief picture needs exactly that
        raise TerraError(f"--preview draws a world generated in memory; --out {args.out} "
                         "writes it tile by tile (drop --out for a preview, or view the store "
                         "with `terra render --world`)")
    if args.preview:
        output_file(args.preview, "--preview", (".png",))
    if args.dump_recipe:
        output_file(args.dump_recipe, "--dump-recipe")
    if args.out:
        output_file(args.out, "--out")
    else:
        require_memory(recipe.size**2 * BYTES_PER_VERTEX,
                       f"a {recipe.size}x{recipe.size} world in memory (use --out for tiles)")


def handler(args: argparse.Namespace) -> int:
    """Run `terra worldgen`."""
    recipe = build_recipe(args)
    check_outputs(recipe, args)
    if args.out:
        from ._worldgen_store import run_to_store

        return run_to_store(recipe, args)
    world, timings, total = generate(recipe, args)
    report(recipe, world, timings, total, args)
    return 0
