"""Full terrain pipeline (default recipe): seconds and peak memory per world size.

Each size runs in a fresh subprocess (peak RSS from getrusage, so sizes do not share a
peak); prints the median of the repeats, the CPU seconds of the process and the machine's
1-minute load average before the size (the machine is shared; compare with care).
Usage: python bench/bench_terrain.py [SIZES...] [--repeats N] [--smoke]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

from common import parse_args

CHILD = r"""
import json, resource, sys, time
import numpy as np
from engine.terrain import default_recipe, generate_world
size, seed, repeats = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
recipe = default_recipe(size, seed)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
times, stages, cpus = [], [], []
for _ in range(repeats):
    t = {}
    t0 = time.perf_counter()
    c0 = time.process_time()
    w = generate_world(recipe, timings=t)
    times.append(time.perf_counter() - t0)
    cpus.append(time.process_time() - c0)
    stages.append(t)
    out_bytes = w.nbytes
    del w
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"times": times, "cpus": cpus, "stages": stages, "out_bytes": out_bytes,
                  "peak_kib": peak, "base_kib": base}))
"""


def run(size: int, repeats: int) -> dict:
    """Run one size in a subprocess and return its figures."""
    res = subprocess.run(
        [sys.executable, "-c", CHILD, str(size), "1", str(repeats)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> None:
    """Print one line per size: median seconds, ns per vertex, peak memory / output arrays."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sizes", nargs="*", type=int, default=[1025, 4097, 8193])
    ap.add_argument("--repeats", type=int, default=None, help="default: 5 up to 2049, else 3")
    args = parse_args(ap, smoke={"sizes": [129], "repeats": 1})
    print(
        f"{'size':>6} {'median s':>9} {'min s':>7} {'ns/vertex':>9} {'out MB':>8} "
        f"{'peak MB':>8} {'peak/out':>8} {'cpu s':>6} {'load':>5}  stages (median, summed over threads)"
    )
    for size in args.sizes:
        repeats = args.repeats or (5 if size <= 2049 else 3)
        load = os.getloadavg()[0]  # the machine is shared: say how busy it was
        r = run(size, repeats)
        med = statistics.median(r["times"])
        out_mb = r["out_bytes"] / 2**20
        peak_mb = (r["peak_kib"] - r["base_kib"]) / 1024
        keys = r["stages"][0].keys()
        st = {k: round(statistics.median(s[k] for s in r["stages"]), 2) for k in keys}
        print(
            f"{size:>6} {med:>9.2f} {min(r['times']):>7.2f} {med / size**2 * 1e9:>9.1f} "
            f"{out_mb:>8.0f} {peak_mb:>8.0f} {peak_mb / out_mb:>8.2f} "
            f"{statistics.median(r['cpus']):>6.2f} {load:>5.1f}  {st}",
            flush=True,
        )


if __name__ == "__main__":
    main()
