"""The demo's world file: generated once into a store, then streamed from disk."""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["demo_world_path"]


def demo_world_path(size: int, seed: int, spacing: float, cache_dir: str | Path) -> Path:
    """The store file of the default world for (size, seed, spacing), generated if missing.

    An interrupted generation resumes on the next call (finished tiles are kept).
    """
    from engine.terrain import GENERATOR_REVISION, WorldRecipe
    from engine.world.store import WorldStore
    from engine.world.tiled_gen import generate_into_store

    # the revision in the name: a world cached by an older generator is not reused
    path = Path(cache_dir) / f"demo-{size}-{seed}-{spacing:g}-r{GENERATOR_REVISION}.terra"
    if path.exists():
        with WorldStore.open(path, readonly=True) as store:
            if store.get_meta("worldgen_complete") == "1":
                return path
    path.parent.mkdir(parents=True, exist_ok=True)
    recipe = WorldRecipe.default(size, seed)
    recipe.spacing = spacing
    print(f"terra: generating the {size}x{size} demo world into {path} (once)", file=sys.stderr)
    generate_into_store(path, size, recipe=recipe, seed=seed, workers=1, progress=False)
    return path
