"""The demo's world file: generated once into a store, then streamed from disk."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from platformdirs import user_cache_dir

from engine.terrain import GENERATOR_REVISION, default_recipe
from engine.world.lock import StoreLockedError, WriterLock
from engine.world.store import WorldStore
from engine.world.tiled_gen import generate_into_store

__all__ = ["demo_world_path", "default_cache_dir"]


def default_cache_dir() -> Path:
    """Where demo worlds are cached: $TERRA_CACHE_DIR, else the user's cache folder."""
    env = os.environ.get("TERRA_CACHE_DIR")
    if env:
        return Path(env) / "worlds"
    return Path(user_cache_dir("terra")) / "worlds"


def demo_world_path(size: int, seed: int, spacing: float,
                    cache_dir: str | Path | None = None) -> Path:
    """The store file of the default world for (size, seed, spacing), generated if missing.

    `cache_dir` None means `default_cache_dir()`, so every working folder shares one cache.
    An interrupted generation resumes on the next call (finished tiles are kept).
    """
    if cache_dir is None:
        cache_dir = default_cache_dir()

    # the revision in the name: a world cached by an older generator is not reused
    path = Path(cache_dir) / f"demo-{size}-{seed}-{spacing:g}-r{GENERATOR_REVISION}.terra"
    while True:
        if path.exists():
            with WorldStore.open(path, readonly=True) as store:
                if store.complete and store.completeness()[0] == store.completeness()[1]:
                    return path
        path.parent.mkdir(parents=True, exist_ok=True)
        recipe = default_recipe(size, seed)
        recipe.spacing = spacing
        print(f"terra: generating the {size}x{size} demo world into {path} (once)",
              file=sys.stderr)
        try:
            generate_into_store(path, size, recipe=recipe, seed=seed, workers=1, progress=False)
            return path
        except StoreLockedError:  # another terra is generating it: wait, then use its result
            print("terra: waiting for another process generating it", file=sys.stderr)
            WriterLock(path, wait=True).release()
