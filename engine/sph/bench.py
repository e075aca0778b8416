"""Throughput measurement: particle-steps per second of a breaking block of water."""

from __future__ import annotations

import math
import statistics
import time
from typing import Any

from engine.gpu.cl import ClDevice
from engine.sph.params import SphParams
from engine.sph.scenes import lattice
from engine.sph.setup import Box
from engine.sph.solver import SphSolver

__all__ = ["bench_block", "measure"]


def bench_block(n: int, dx: float = 0.01) -> tuple[Any, Box, SphParams]:
    """n particles as a block a x b x a (a a power of two) in one corner of a box 2a wide."""
    a = 2 ** round(math.log2(n) / 3)
    b = math.ceil(n / (a * a))
    pos = lattice((0.0, 0.0, 0.0), (a, b, a), dx)[:n]
    box = Box((0.0, 0.0, 0.0), (2 * a * dx, 1.5 * b * dx, 2 * a * dx))
    return pos, box, SphParams.for_scene(dx, b * dx)


def measure(dev: ClDevice, n: int, grid: str = "sorted", substeps: int = 5,
            repeats: int = 3) -> dict[str, Any]:
    """Median (and best) particle-steps/s over `repeats` batches of `substeps` substeps."""
    pos, box, params = bench_block(n)
    solver = SphSolver(dev, params, pos, box, walls=box, grid=grid)
    solver.step(substeps)  # compile for these work sizes, settle the first contacts
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solver.step(substeps)  # ends with a blocking read of the counters
        rates.append(n * substeps / (time.perf_counter() - t0))
    return {"particles": n, "grid": grid, "device": dev.name,
            "particle_steps_per_s": statistics.median(rates), "best": max(rates),
            "substep_ms": 1e3 * n / statistics.median(rates), "overflow": solver.stats.overflow}
