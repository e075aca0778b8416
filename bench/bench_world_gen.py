"""Huge-world generation figures: `terra worldgen --size N --out` time, file size, peak memory.

Peak memory is sampled every 0.1 s over the whole process tree (parent + pool workers).
Run: python bench/bench_world_gen.py [--size 16385] [--workers 2] [--smoke]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
from common import parse_args

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    """Run worldgen into a store in a subprocess and watch its memory."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=16385)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tile-blocks", type=int, default=4)
    ap.add_argument("--out", default=None, help="store path (default: a temporary file)")
    a = parse_args(ap, smoke={"size": 513, "tile_blocks": 1})
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(a.out or Path(tmp) / "huge.terra")
        cmd = [sys.executable, "-m", "game.cli", "worldgen", "--size", str(a.size), "--out",
               str(out), "--workers", str(a.workers), "--tile-blocks", str(a.tile_blocks),
               "--overwrite", "--json", "--no-progress"]
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True)
        root = psutil.Process(proc.pid)
        peak_total = peak_one = 0
        while proc.poll() is None:
            try:
                procs = [root] + root.children(recursive=True)
                rss = []
                for p in procs:
                    try:
                        rss.append(p.memory_info().rss)
                    except psutil.NoSuchProcess:
                        pass
                peak_total = max(peak_total, sum(rss))
                peak_one = max(peak_one, max(rss, default=0))
            except psutil.NoSuchProcess:
                pass
            time.sleep(0.1)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"bench_world_gen: terra worldgen failed (exit {proc.returncode})")
        info = json.loads(proc.stdout.read().strip().splitlines()[-1])
        verts = a.size * a.size
        print(f"worldgen {a.size}^2 = {verts / 1e6:.0f} M vertices into one store,"
              f" {a.workers} worker processes, {info['tiles']} tiles of"
              f" {a.tile_blocks * 256}^2")
        print(f"  time: {wall:.1f} s wall ({verts / wall / 1e6:.2f} M vertices/s)")
        print(f"  file: {info['file_bytes'] / 1e6:.1f} MB ="
              f" {info['bytes_per_vertex']:.3f} bytes/vertex (report layout: 20 bytes/vertex ="
              f" {verts * 20 / 1e9:.1f} GB)")
        print(f"  peak memory: {peak_total / 2**20:.0f} MiB all processes together,"
              f" {peak_one / 2**20:.0f} MiB largest single process (target: under 2 GB)")


if __name__ == "__main__":
    main()
