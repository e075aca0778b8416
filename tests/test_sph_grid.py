"""Grids: sorted-grid determinism, atomic-grid overflow, and a randomized stress test."""

from __future__ import annotations

import numpy as np
import pytest

from engine.sph.params import SphParams
from engine.sph.scenes import lattice
from engine.sph.setup import Box, EmitterSpec
from engine.sph.solver import SOLVERS, SphSolver

pytestmark = pytest.mark.opencl

BOX = Box((0.0, 0.0, 0.0), (0.12, 0.12, 0.12))


def _splash(dev, grid: str, cap: int = 48, solver: str = "wcsph", **kw: object) -> SphSolver:
    """A block with random velocities plus an emitter stream: a busy, irregular scene."""
    rng = np.random.default_rng(7)
    x = lattice((0.01, 0.0, 0.01), (8, 6, 8), 0.01)
    v = rng.normal(0.0, 0.5, x.shape).astype(np.float32)
    em = EmitterSpec(position=(0.06, 0.1, 0.06), direction=(0.3, -1.0, 0.0), speed=1.0,
                     rate=300.0, lifetime=0.3, side=2)
    p = SphParams.for_scene(0.01, 0.12, solver=solver, **kw)
    return SphSolver(dev, p, x, BOX, velocities=v, walls=BOX, emitters=[em], grid=grid, cap=cap)


@pytest.mark.parametrize("solver", SOLVERS)
def test_sorted_grid_is_bit_identical_across_runs(cl_device, solver):
    """Two runs from the same state give the same particle bytes, tick after tick."""
    a, b = _splash(cl_device, "sorted", solver=solver), _splash(cl_device, "sorted", solver=solver)
    for _ in range(4):
        a.step()
        b.step()
        assert a.state_bytes() == b.state_bytes()
        assert a.stats.steps == b.stats.steps  # dfsph: the same CFL steps and iterations
    assert a.state_hash() == b.state_hash()
    if solver == "dfsph":
        assert a.dfsph.counters.pressure_iterations == b.dfsph.counters.pressure_iterations
    pos, _ = a.read()
    assert np.count_nonzero(pos[:, 3] >= 0) > 384  # the emitter has added particles


class _WidthDevice:
    """An OpenCL device that reports another native vector width (SSE, AVX2, AVX-512)."""

    def __init__(self, device, width: int) -> None:
        self._device, self.native_vector_width_float = device, width

    def __getattr__(self, name: str):
        return getattr(self._device, name)


@pytest.mark.parametrize("solver", SOLVERS)
def test_the_step_does_not_depend_on_the_devices_vector_width(cl_device, solver):
    """The same bits whatever SIMD width the device reports: the vector width was taken from
    the device, which gave AVX2 and AVX-512 machines different sums (and PoCL's compiler
    aborted on AVX-512's 16 lanes)."""
    hashes = set()
    for width in (4, 16):
        dev = type(cl_device)(context=cl_device.context, queue=cl_device.queue,
                              device=_WidthDevice(cl_device.device, width))
        s = _splash(dev, "sorted", solver=solver)
        s.step(6)
        hashes.add(s.state_hash())
    assert len(hashes) == 1


@pytest.mark.parametrize("lanes", [0, 96])
def test_dfsph_cached_kernel_gradients_change_no_bit(cl_device, monkeypatch, lanes):
    """The passes' cached kernel values give the bytes of recomputing them.

    0 lanes recompute every value; 96 (6 chunks of 16) keep them for some particles of the
    splash and recompute them for the crowded ones (more candidate chunks than that).
    """
    import pyopencl as cl

    import engine.sph.dfsph as dfsph

    ref = _splash(cl_device, "sorted", solver="dfsph")
    monkeypatch.setattr(dfsph, "CACHE_LANES", lanes)
    other = _splash(cl_device, "sorted", solver="dfsph")
    assert other.gcap == lanes // other.vw and ref.gcap > other.gcap
    for _ in range(3):
        ref.step()
        other.step()
    assert ref.state_bytes() == other.state_bytes()
    assert ref.dfsph.counters.pressure_iterations == other.dfsph.counters.pressure_iterations
    chunks = np.empty(ref.n + ref.vw, np.int32)
    cl.enqueue_copy(cl_device.queue, chunks, ref.dfsph.snc).wait()
    live = chunks[: ref.n][chunks[: ref.n] > 0]
    assert live.max() <= ref.gcap  # the default keeps every particle of this scene
    if other.gcap:  # and 6 chunks split it: some cached, some recomputed
        assert live.min() <= other.gcap < live.max()


def test_atomic_and_sorted_grids_agree(cl_device):
    """Both grids find the same neighbours: densities match to float rounding."""
    a, s = _splash(cl_device, "atomic"), _splash(cl_device, "sorted")
    a.step(1)
    s.step(1)
    ra, _, aa = a.fields()
    rs, _, as_ = s.fields()
    assert np.allclose(ra, rs, rtol=1e-5)
    assert np.allclose(aa, as_, atol=1e-4 * np.abs(aa).max())


def test_atomic_grid_overflow_is_counted(cl_device):
    """Particles beyond the per-cell cap are counted, never silently dropped."""
    x = lattice((0.0, 0.0, 0.0), (10, 10, 10), 0.004)  # 8 ... 125 particles per 2 cm cell
    p = SphParams(dx=0.01)
    s = SphSolver(cl_device, p, x, BOX, walls=BOX, grid="atomic", cap=8)
    s.step(1)
    per_cell = np.unique(np.floor(x / p.h).astype(int), axis=0, return_counts=True)[1]
    assert s.stats.overflow == int(np.maximum(per_cell - 8, 0).sum())
    roomy = SphSolver(cl_device, p, x, BOX, walls=BOX, grid="atomic", cap=128)
    roomy.step(1)
    assert roomy.stats.overflow == 0


@pytest.mark.parametrize("grid,solver", [("sorted", "wcsph"), ("atomic", "wcsph"),
                                         ("sorted", "dfsph")])
def test_randomized_stress_never_leaves_domain_or_goes_nan(cl_device, grid, solver):
    """Overlapping spawns, huge velocities, points outside: all finite, all inside, damped."""
    rng = np.random.default_rng(11)
    n = 1500
    x = rng.uniform(-0.05, 0.17, (n, 3)).astype(np.float32)  # some start outside the domain
    x[:300] = x[0]  # 300 particles on one spot
    v = rng.normal(0.0, 200.0, (n, 3)).astype(np.float32)  # far past v_max
    domain = Box((0.0, 0.0, 0.0), (0.12, 0.12, 0.12))
    walls = Box((0.0, 0.0, 0.0), (0.12, 0.2, 0.06))  # open on the +z side and above
    p = SphParams.for_scene(0.01, 0.12, solver=solver)
    s = SphSolver(cl_device, p, x, domain, velocities=v, walls=walls, grid=grid)
    energies = []
    for _ in range(3):
        s.step()
        pos, vel = s.read()
        assert np.isfinite(pos).all() and np.isfinite(vel).all()
        act = s.active_mask()
        assert (pos[act, :3] >= 0).all() and (pos[act, :3] < 0.12 + p.h).all()
        assert np.linalg.norm(vel[act, :3], axis=1).max() <= p.v_max * (1 + 1e-5)
        energies.append(float((vel[act, :3].astype(np.float64) ** 2).sum()))
    assert energies[-1] < energies[0]  # damped, not blown up
    assert s.stats.killed > 0 and s.stats.vel_clamped > 0
    assert s.stats.nonfinite == 0


@pytest.mark.parametrize("solver", SOLVERS)
def test_nan_input_is_detected_reported_and_cleaned(cl_device, solver):
    """A NaN written into the state is caught: counted, named, and gone from the buffers."""
    x = lattice((0.02, 0.0, 0.02), (6, 6, 6), 0.01)
    s = SphSolver(cl_device, SphParams(dx=0.01, solver=solver), x, BOX, walls=BOX)
    s.step()
    first_tick = s.stats.steps
    pos, vel = s.read()
    vel[17, 0] = np.nan
    pos[40, 1] = np.inf
    s.write(pos, vel)
    s.step()
    pos, vel = s.read()
    assert np.isfinite(pos).all() and np.isfinite(vel).all()
    assert s.stats.nonfinite >= 2
    step, particle, kind = s.stats.events[0]
    assert (particle, kind) == (17, "state") and step == first_tick


def test_sorted_rows_cut_to_the_chord_keep_every_neighbour(cl_device):
    """The per-row ranges the force pass reads hold every particle within h, and fewer."""
    import pyopencl as cl

    rng = np.random.default_rng(5)
    x = rng.uniform(0.0, 0.12, (1200, 3)).astype(np.float32)
    x[:200] = rng.normal(0.06, 0.004, (200, 3))  # a dense clump: long rows
    x[200:260, 0] = x[200, 0]  # equal x: ties in the sort by x
    p = SphParams.for_scene(0.01, 0.12)
    s = SphSolver(cl_device, p, x, BOX, walls=BOX, grid="sorted")
    s.step(1)  # ranges and sorted copies of the state before that substep
    n, q = s.n, cl_device.queue
    pos = np.empty((3, n + s.vw), np.float32)
    for k in range(3):
        cl.enqueue_copy(q, pos[k], s.soa[k])
    ranges = np.empty((n, 9, 2), np.int32)
    cl.enqueue_copy(q, ranges, s.ranges).wait()
    sp = pos[:, :n].T.astype(np.float64)
    d2 = ((sp[:, None, :] - sp[None, :, :]) ** 2).sum(-1)
    inside = np.zeros((n, n), bool)
    for k in range(9):
        lo, hi = ranges[:, k, 0], ranges[:, k, 1]
        j = np.arange(n)
        inside |= (j[None, :] >= lo[:, None]) & (j[None, :] < hi[:, None])
    active = sp[:, 0] < 1.0  # inactive particles sit at 1e15 in the copies, past the cells
    assert active.sum() >= 1100
    need = (d2 < p.h**2 * (1 - 1e-6)) & active[:, None] & active[None, :]
    inside &= active[:, None]
    assert not (need & ~inside).any()
    assert inside.sum() < 3.5 * need.sum()  # about 3 candidates per neighbour, not 7


def test_dfsph_first_divergence_prediction_in_df_density_is_df_predicts(cl_device,
                                                                       monkeypatch):
    """df_density's first prediction of the divergence solve: the bytes of df_predict's.

    The divergence solve iterates every substep here (tolerance 0, 2 iterations at most), so
    the first prediction's pressures move the particles.
    """
    kw = {"divergence_tol": 0.0, "max_iterations": 2}
    ref = _splash(cl_device, "sorted", solver="dfsph", **kw)
    other = _splash(cl_device, "sorted", solver="dfsph", **kw)
    solve = other.dfsph._solve

    def without_it(mode, dt, limit, min_it, read=True, predicted=False):
        return solve(mode, dt, limit, min_it, read=read, predicted=False)

    monkeypatch.setattr(other.dfsph, "_solve", without_it)  # this solver only
    for _ in range(3):
        ref.step()
        other.step()
    assert ref.state_bytes() == other.state_bytes()
    assert ref.dfsph.counters.divergence_iterations == other.dfsph.counters.divergence_iterations
    assert ref.dfsph.counters.divergence_iterations > 0


def test_dfsph_cache_size_is_bounded():
    """The kernel-value caches keep 192 lanes per particle, fewer for huge scenes."""
    from engine.sph.dfsph import CACHE_BUDGET, cache_chunks, dfsph_cache_bytes

    assert cache_chunks(2048, 16, 1 << 40) == 12
    assert cache_chunks(2048, 4, 1 << 40) == 48
    assert cache_chunks(4_000_000, 16, 1 << 40) == CACHE_BUDGET // (4 * 16 * 4_000_000)
    assert cache_chunks(4_000_000, 16, 1 << 20) == 0  # a small device allocation: none
    assert dfsph_cache_bytes(2048) == 2 * 4 * 192 * 2048
    assert dfsph_cache_bytes(16_000_000) == 2 * CACHE_BUDGET
