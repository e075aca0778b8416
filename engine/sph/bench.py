"""Throughput measurement: particle-steps per second and simulated seconds per second."""

from __future__ import annotations

import math
import statistics
import time
from typing import Any

from engine.gpu.cl import ClDevice
from engine.sph.demo import DEMO_WATER, demo_scene
from engine.sph.params import SphParams
from engine.sph.scenes import lattice
from engine.sph.setup import Box
from engine.sph.solver import SphSolver

__all__ = ["bench_block", "measure", "measure_demo"]


def bench_block(n: int, dx: float = 0.01) -> tuple[Any, Box, SphParams]:
    """n particles as a block a x b x a (a a power of two) in one corner of a box 2a wide."""
    a = 2 ** round(math.log2(n) / 3)
    b = math.ceil(n / (a * a))
    pos = lattice((0.0, 0.0, 0.0), (a, b, a), dx)[:n]
    box = Box((0.0, 0.0, 0.0), (2 * a * dx, 1.5 * b * dx, 2 * a * dx))
    return pos, box, SphParams.for_scene(dx, b * dx)


def _rates(solver: SphSolver, batch: int | None, repeats: int) -> dict[str, Any]:
    """Time `repeats` batches (of `batch` substeps, or of one tick when None)."""
    rates, sims = [], []
    for _ in range(repeats):
        steps0, sim0 = solver.stats.steps, solver.stats.sim_time
        t0 = time.perf_counter()
        solver.step(batch)  # ends with a blocking read of the counters
        wall = time.perf_counter() - t0
        steps = solver.stats.steps - steps0
        rates.append(solver.n * steps / wall)
        sims.append((solver.stats.sim_time - sim0) / wall)
    st = solver.stats
    return {"particles": solver.n, "grid": solver.grid, "solver": solver.params.solver,
            "device": solver.dev.name, "particle_steps_per_s": statistics.median(rates),
            "best": max(rates), "substep_ms": 1e3 * solver.n / statistics.median(rates),
            "dt": st.sim_time / max(1, st.steps), "sim_seconds_per_s": statistics.median(sims),
            "overflow": st.overflow}


def measure(dev: ClDevice, n: int, grid: str = "sorted", substeps: int = 5,
            repeats: int = 3, solver: str = "wcsph") -> dict[str, Any]:
    """Median (and best) particle-steps/s over `repeats` batches of `substeps` substeps.

    `dt` is the mean substep of the whole run and `sim_seconds_per_s` the median of the
    batches' simulated seconds per wall-clock second.
    """
    pos, box, params = bench_block(n)
    sph = SphSolver(dev, params.with_(solver=solver), pos, box, walls=box, grid=grid)
    sph.step(substeps)  # compile for these work sizes, settle the first contacts
    return _rates(sph, substeps, repeats)


def measure_demo(dev: ClDevice, solver: str | None = None, grid: str = "sorted",
                 ticks: int = 60, warmup_s: float | None = None) -> dict[str, Any]:
    """Throughput of the demo river's water (`engine.sph.demo.DEMO_WATER`), tick by tick.

    After the demo's warm-up (`DEMO_WATER.warmup` simulated seconds, or `warmup_s`), the
    emitter's stream fills the reach; then `ticks` engine ticks are timed one by one and
    the figures are their medians. `solver` overrides the configuration's.
    """
    cfg = DEMO_WATER if solver is None else DEMO_WATER.with_solver(solver)
    scene = demo_scene(cfg)
    sph = SphSolver(dev, scene.params, scene.positions, scene.domain, walls=scene.walls,
                    terrain=scene.terrain, emitters=scene.emitters, grid=grid)
    sph.run(int(round((cfg.warmup if warmup_s is None else warmup_s) / scene.params.tick)))
    r = _rates(sph, None, ticks)
    r.update(scene="demo", spacing=scene.params.dx, active=int(sph.active_mask().sum()))
    return r
