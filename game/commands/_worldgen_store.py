"""`terra worldgen --out world.terra`: generate tile by tile into a world store.

Kept apart from `worldgen.py` so that command only dispatches here when --out is given
(and for --dump-recipe, which both paths write).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

__all__ = ["add_store_arguments", "run_to_store", "store_bytes", "check_disk", "write_recipe"]


def add_store_arguments(p: argparse.ArgumentParser) -> None:
    """Options of the store path: --out, --scheduler, --block-size, --tile-blocks, ..."""
    from ._checks import int_in, scheduler_address

    g = p.add_argument_group("world store (with --out)")
    g.add_argument("--out", metavar="world.terra", default=None,
                   help="generate tile by tile into this world store (resumes a partial one);"
                   " --workers then counts processes (default: CPU count)")
    g.add_argument("--scheduler", metavar="ADDRESS", default=None, type=scheduler_address,
                   help="run the tile tasks on this Dask distributed scheduler (tcp://host:8786)")
    g.add_argument("--block-size", type=int_in(8, 8192), default=256,
                   help="vertices per store block side, a power of two (default 256)")
    g.add_argument("--tile-blocks", type=int_in(1, 64), default=4,
                   help="blocks per tile side; one tile is one task (default 4)")
    g.add_argument("--codec", choices=("q16", "f32"), default="q16",
                   help="q16: heights quantized per block (default); f32: exact heights")
    g.add_argument("--overwrite", action="store_true",
                   help="replace an existing store (or empty file; anything else is refused) "
                        "instead of resuming it; the old store is kept until the new one is "
                        "complete")


# bytes per vertex on disk, a margin above the measured 1.28 (q16) and 4.07 (f32) of the
# default 4096 world (docs/world.md): rough terrain compresses less
DISK_BYTES_PER_VERTEX = {"q16": 2.0, "f32": 5.0}
BLOCK_ROW_BYTES = 256  # the row, index and checksum of a block in the SQLite file
STORE_BASE_BYTES = 4 << 20  # header, free pages and the write-ahead log of a small store


def store_bytes(size: int, block_size: int, codec: str) -> float:
    """Estimated bytes on disk of a whole `size`-vertex store of `block_size` blocks."""
    per_side = -(-size // block_size)
    per_block = block_size**2 * DISK_BYTES_PER_VERTEX[codec] + BLOCK_ROW_BYTES
    return STORE_BASE_BYTES + per_side**2 * per_block


def write_recipe(recipe: Any, path: str) -> None:
    """Write `recipe` as TOML to `path` (--dump-recipe, in memory or with --out), atomically."""
    from engine.atomic import atomic_write_bytes
    from engine.errors import TerraError

    try:
        atomic_write_bytes(path, recipe.to_toml().encode())
    except OSError as exc:
        raise TerraError(f"{path}: cannot write recipe: {exc.strerror}") from None


def check_disk(size: int, args: argparse.Namespace) -> None:
    """Refuse a store that would not fit on its disk, before any tile (a resumed store
    already holds part of it)."""
    from pathlib import Path

    from ._checks import require_disk

    out = Path(args.out)
    need = store_bytes(size, args.block_size, args.codec)
    if out.is_file() and not args.overwrite:
        need -= out.stat().st_size
    per_side = -(-size // args.block_size)
    require_disk(need, out, f"--out {out}: a {size}x{size} world ({per_side**2} blocks of "
                            f"{args.block_size}x{args.block_size})")


def run_to_store(recipe: Any, args: argparse.Namespace) -> int:
    """Generate `recipe` into the store at args.out; print figures (JSON with --json)."""
    import resource

    from engine.errors import TerraError
    from engine.world.tiled_gen import generate_into_store

    if args.scheduler and args.workers:
        raise TerraError("--workers and --scheduler exclude each other (the cluster has its own)")
    if args.block_size & (args.block_size - 1):
        raise TerraError(f"--block-size must be a power of two, got {args.block_size}")
    check_disk(recipe.size, args)
    if args.dump_recipe:  # before the tiles: the recipe of a store that is still being made
        write_recipe(recipe, args.dump_recipe)
    r = generate_into_store(
        args.out, recipe.size, recipe=recipe, seed=recipe.seed, block_size=args.block_size,
        tile_blocks=args.tile_blocks, codec=args.codec, workers=args.workers,
        scheduler=args.scheduler, overwrite=args.overwrite, progress=not args.no_progress,
    )
    peak = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
               resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) / 1024
    verts = recipe.size * recipe.size
    out = {
        "out": str(args.out), "size": recipe.size, "seed": recipe.seed,
        "tiles": r.tiles_total, "tiles_resumed": r.tiles_done_before,
        "tiles_generated": r.tiles_generated, "blocks_repaired": r.blocks_repaired,
        "total_s": round(r.seconds, 3),
        "file_bytes": r.file_bytes, "bytes_per_vertex": round(r.file_bytes / verts, 4),
        "peak_rss_mb_one_process": round(peak, 1),
    }
    if args.json:
        print(json.dumps(out))
    else:
        repaired = (f", {r.blocks_repaired} damaged blocks regenerated" if r.blocks_repaired
                    else "")
        print(f"world {recipe.size}x{recipe.size} seed {recipe.seed} -> {args.out}:"
              f" {r.tiles_generated} tiles generated ({r.tiles_done_before} already done"
              f"{repaired}) in"
              f" {r.seconds:.1f} s, {r.file_bytes / 1e6:.1f} MB"
              f" ({out['bytes_per_vertex']} bytes/vertex)")
    return 0
