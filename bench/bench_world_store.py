"""World store figures: bytes per vertex on disk, random block reads/s, sequential write MB/s.

Run: python bench/bench_world_store.py [--size 2048] [--smoke]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _world_data import tile_source  # noqa: E402
from common import parse_args  # noqa: E402

from engine.world import WorldStore  # noqa: E402
from engine.world.block import block_nbytes  # noqa: E402
from engine.world.tiled_gen import generate_into_store  # noqa: E402


def main() -> None:
    """Generate a world, then time reads and writes on it."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=2048)
    ap.add_argument("--codec", default="q16")
    ap.add_argument("--reads", type=int, default=400)
    a = parse_args(ap, smoke={"size": 512, "reads": 8})
    fn, recipe, name = tile_source(a.size)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.terra"
        r = generate_into_store(path, a.size, recipe=recipe, tile_fn=fn, codec=a.codec,
                                workers=1, progress=False)
        verts = a.size * a.size
        print(f"world {a.size}^2 ({name}), codec {a.codec}, block 256")
        print(f"  generate+store: {r.seconds:.1f} s")
        print(f"  file size: {r.file_bytes / 1e6:.2f} MB = {r.file_bytes / verts:.2f} bytes/vertex"
              f" (report: 20 bytes/vertex)")
        with WorldStore.open(path) as s:
            ids = sorted(s.block_ids())
            blobs = [len(s.read_blob(*b)) for b in ids]
            print(f"  blob bytes/vertex: median {statistics.median(blobs) / 65536:.2f},"
                  f" max {max(blobs) / 65536:.2f}")
            rng = np.random.default_rng(0)
            picks = [ids[i] for i in rng.integers(0, len(ids), a.reads)]
            t = time.perf_counter()
            for b in picks:
                s.read_blob(*b)
            raw = a.reads / (time.perf_counter() - t)
            t = time.perf_counter()
            blocks = [s.read_block(*b) for b in picks]
            dec = a.reads / (time.perf_counter() - t)
            print(f"  random block reads: {dec:.0f} blocks/s decoded"
                  f" ({dec * block_nbytes(256) / 1e6:.0f} MB/s of arrays), {raw:.0f} blobs/s raw")
        out = Path(tmp) / "write.terra"
        with WorldStore.create(out, max(a.size, 2048), 256, codec=a.codec) as w:
            batch = blocks[:64]
            for i, b in enumerate(batch):
                b.bx, b.bz = i % w.header.blocks_per_side, i // w.header.blocks_per_side
            t = time.perf_counter()
            for i in range(0, len(batch), 8):
                w.write_blocks(batch[i : i + 8])
            dt = time.perf_counter() - t
            mb = len(batch) * block_nbytes(256) / 1e6
            blob_mb = w.file_bytes() / 1e6
            print(f"  sequential write (encode + commit, 8 blocks/transaction):"
                  f" {mb / dt:.0f} MB/s of arrays, {blob_mb / dt:.1f} MB/s to disk,"
                  f" {len(batch) / dt:.0f} blocks/s")


if __name__ == "__main__":
    main()
