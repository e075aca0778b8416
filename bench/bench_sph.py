"""SPH throughput on this machine's OpenCL device: particle-steps per second.

A block of water breaks in a box (bench_block in engine/sph/bench.py); each figure is the
median (and best) of five batches of substeps after a warm-up batch. Run:
    python bench/bench_sph.py [--sizes 16384,65536,262144] [--grids atomic,sorted]
"""

from __future__ import annotations

import argparse
import json
import os

from engine.gpu.cl import create_cl_context
from engine.sph.bench import measure


def main() -> None:
    """Print one line per (size, grid) and a JSON summary."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="16384,65536,262144")
    ap.add_argument("--grids", default="atomic,sorted")
    ap.add_argument("--substeps", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    dev = create_cl_context()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"device: {dev.name} ({dev.device.max_compute_units} compute units), "
          f"load average {load:.2f}")
    rows = []
    for n in (int(s) for s in args.sizes.split(",")):
        for grid in args.grids.split(","):
            r = measure(dev, n, grid, args.substeps, args.repeats)
            rows.append(r)
            print(f"{n:>8} particles  {grid:>6}  median {r['particle_steps_per_s'] / 1e6:6.3f} M "
                  f"particle-steps/s (best {r['best'] / 1e6:6.3f} M)  "
                  f"{r['substep_ms']:8.2f} ms/substep  overflow {r['overflow']}", flush=True)
    print(json.dumps([{k: r[k] for k in ("particles", "grid", "particle_steps_per_s")}
                      for r in rows]))


if __name__ == "__main__":
    main()
