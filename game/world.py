"""The demo's world file: generated once into a store, then streamed from disk.

The cache is built under `<name>.partial` and renamed when complete, so the cached name only
ever holds a finished world; an interrupted or failed build resumes from the partial file on
the next call, and a partial file too damaged to resume (a full disk while its tables were
made) is started again. A cached world is checked before use: a file whose header does not
say the demo's size, seed, recipe and generator revision, or that is incomplete or not a
store at all, is rebuilt.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from platformdirs import user_cache_dir

from engine.errors import TerraError
from engine.terrain import GENERATOR_REVISION, WorldRecipe, default_recipe
from engine.world.block import StoreFormatError
from engine.world.lock import StoreLockedError, WriterLock
from engine.world.store import WorldStore
from engine.world.tiled_gen import generate_into_store, recipe_dict

__all__ = ["demo_world_path", "default_cache_dir", "cache_problem"]


def default_cache_dir() -> Path:
    """Where demo worlds are cached: $TERRA_CACHE_DIR, else the user's cache folder."""
    env = os.environ.get("TERRA_CACHE_DIR")
    if env:
        return Path(env) / "worlds"
    return Path(user_cache_dir("terra")) / "worlds"


def cache_problem(path: Path, recipe: WorldRecipe) -> str | None:
    """Why the cached store at `path` is not the finished demo world of `recipe` (None: it is)."""
    try:
        with WorldStore.open(path, readonly=True) as store:
            h = store.header
            have, total = store.completeness()
            revision = store.get_meta("generator_revision")
            complete = store.complete
    except StoreFormatError as exc:
        return str(exc)
    want = {"size": recipe.size, "seed": recipe.seed}
    for name, value in want.items():
        if getattr(h, name) != value:
            return f"its header says {name} {getattr(h, name)}, the demo's is {value}"
    if h.recipe != recipe_dict(recipe):
        return "its recipe is not the demo's"
    # caches written before the revision was recorded carry it in their name only
    if revision is not None and revision != str(GENERATOR_REVISION):
        return f"made by generator revision {revision}, this is {GENERATOR_REVISION}"
    if not complete or have != total:
        return f"incomplete ({have} of {total} blocks)"
    return None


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
    staging = path.with_name(path.name + ".partial")
    recipe = default_recipe(size, seed)
    recipe.spacing = spacing
    restarted = False
    while True:
        if path.exists():
            why = cache_problem(path, recipe)
            if why is None:
                return path
            print(f"terra: the cached demo world {path} is unusable ({why}); rebuilding it",
                  file=sys.stderr)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise TerraError(f"demo world cache {path.parent}: cannot create it "
                             f"({exc.strerror or exc})") from None
        print(f"terra: generating the {size}x{size} demo world into {path} (once)",
              file=sys.stderr)
        try:
            generate_into_store(path, size, recipe=recipe, seed=seed, workers=1, progress=False,
                                staging=staging)
            return path
        except StoreLockedError:  # another terra is generating it: wait, then use its result
            print("terra: waiting for another process generating it", file=sys.stderr)
            WriterLock(path, wait=True).release()
        except StoreFormatError as exc:  # a partial file that cannot be resumed: start again
            if restarted or not staging.exists():
                raise
            restarted = True
            print(f"terra: cannot resume {staging} ({exc}); starting it again", file=sys.stderr)
            try:
                with WriterLock(path):
                    _remove(staging)
            except StoreLockedError:
                continue
        except OSError as exc:  # the lock file or the rename on a full or read-only disk
            raise TerraError(f"demo world cache {path}: cannot write it "
                             f"({exc.strerror or exc})") from None


def _remove(path: Path) -> None:
    for suffix in ("", "-wal", "-shm"):
        Path(str(path) + suffix).unlink(missing_ok=True)
