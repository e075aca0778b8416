"""Scatter: deterministic per (seed, chunk), weights hold (chi-square), on the surface, dry."""

from __future__ import annotations

import numpy as np
import pytest

from engine.scatter import ScatterRule, ScatterTable, bilinear, scatter_chunk

WATER = 0


def terrain(rows: int = 33, seed: int = 1, water: bool = True):
    """A bumpy height grid with normals and a material map (water in one corner)."""
    rng = np.random.default_rng(seed)
    z, x = np.mgrid[0:rows, 0:rows].astype(float)
    h = 6 * np.sin(x / 5.0) * np.cos(z / 7.0) + rng.normal(0, 0.2, x.shape)
    dz, dx = np.gradient(h, 2.0)
    n = np.stack([-dx, np.ones_like(dx), -dz], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    mat = np.where(x + z < 20, WATER, np.where(x > 16, 2, 1)).astype(np.uint8)
    if not water:
        mat[:] = 1
    return h.astype(np.float32), n.astype(np.float32), mat


TABLE = ScatterTable(
    rules={1: ScatterRule(0.2, {0: 1.0, 1: 2.0, 2: 3.0}, nothing=4.0, max_slope_deg=60),
           2: ScatterRule(0.05, {3: 1.0}, nothing=1.0, max_slope_deg=25)},
    scale={0: (0.5, 1.0), 3: (2.0, 3.0)},
    water_materials=frozenset({WATER}),
)


def run(chunk=(3, 4), seed=99, table=TABLE, **kw):
    h, n, m = terrain(**kw)
    return scatter_chunk(seed, chunk, (100.0, -50.0), 2.0, h, n, m, table), (h, n, m)


def test_same_seed_and_chunk_give_identical_instances():
    a, _ = run()
    b, _ = run()
    assert len(a) > 50
    for f in ("model", "position", "yaw", "scale"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    c, _ = run(chunk=(3, 5))
    d, _ = run(seed=100)
    assert not np.array_equal(a.position[:10], c.position[:10])
    assert not np.array_equal(a.position[:10], d.position[:10])


def test_instances_sit_on_the_surface_inside_the_chunk():
    inst, (h, n, m) = run()
    fx = (inst.position[:, 0] - 100.0) / 2.0
    fz = (inst.position[:, 2] + 50.0) / 2.0
    assert (fx >= 0).all() and (fx < 32).all() and (fz >= 0).all() and (fz < 32).all()
    surface = bilinear(h.astype(np.float64), fx, fz)
    np.testing.assert_allclose(inst.position[:, 1], surface, atol=1e-3)
    # between the grid's lowest and highest corner of the cell (a property, not a re-run)
    i, j = np.floor(fz).astype(int), np.floor(fx).astype(int)
    corners = np.stack([h[i, j], h[i + 1, j], h[i, j + 1], h[i + 1, j + 1]])
    assert (inst.position[:, 1] >= corners.min(0) - 1e-3).all()
    assert (inst.position[:, 1] <= corners.max(0) + 1e-3).all()


def test_never_in_water_never_too_steep():
    inst, (h, n, m) = run()
    fx = (inst.position[:, 0] - 100.0) / 2.0
    fz = (inst.position[:, 2] + 50.0) / 2.0
    i, j = np.floor(fz).astype(int), np.floor(fx).astype(int)
    for di in (0, 1):
        for dj in (0, 1):
            assert (m[i + di, j + dj] != WATER).all()
    ny = bilinear(n.astype(np.float64), fx, fz)
    ny = ny[:, 1] / np.linalg.norm(ny, axis=1)
    limit = np.where(inst.model == 3, 25, 60)
    assert (ny >= np.cos(np.radians(limit)) - 1e-6).all()
    assert (inst.model[(m[np.rint(fz).astype(int), np.rint(fx).astype(int)] == 2)] == 3).all()


def test_water_level_and_scale_and_yaw_ranges():
    table = ScatterTable(rules=TABLE.rules, scale=TABLE.scale, water_level=0.0)
    inst, _ = run(table=table, water=False)
    assert (inst.position[:, 1] > 0.0).all()
    s0 = inst.scale[inst.model == 0]
    assert s0.size and s0.min() >= 0.5 and s0.max() <= 1.0
    assert (inst.scale[inst.model == 1] == 1.0).all()  # no range: scale 1
    assert inst.yaw.min() >= 0 and inst.yaw.max() < 2 * np.pi
    assert inst.model.dtype == np.uint16 and inst.position.dtype == np.float32


def test_weights_follow_the_table_chi_square():
    # flat ground, one material: counts of (model 0, 1, 2, nothing) over many chunks
    rows = 17
    h = np.zeros((rows, rows), np.float32)
    n = np.zeros((rows, rows, 3), np.float32)
    n[..., 1] = 1
    mat = np.ones((rows, rows), np.uint8)
    density = 0.5
    table = ScatterTable(rules={1: ScatterRule(density, {0: 1.0, 1: 2.0, 2: 3.0}, nothing=4.0)})
    counts = np.zeros(3)
    for c in range(120):
        inst = scatter_chunk(5, (c, -c), (0.0, 0.0), 1.0, h, n, mat, table)
        counts += np.bincount(inst.model, minlength=3)[:3]
    # models among themselves: multinomial with p = (1, 2, 3) / 6, chi-square with 2 dof
    expected = counts.sum() * np.array([1, 2, 3]) / 6
    chi2 = ((counts - expected) ** 2 / expected).sum()
    assert chi2 < 13.82  # p = 0.001
    # the weight of "nothing": 6 of 10 candidates carry a model (Poisson mean, 5 sigma)
    mean = density * 16 * 16 * 120 * 0.6
    assert abs(counts.sum() - mean) < 5 * np.sqrt(mean)


def test_chi_square_detects_wrong_weights():
    """The test above can fail: the same statistic rejects a table with other weights."""
    rows = 17
    h = np.zeros((rows, rows), np.float32)
    n = np.zeros((rows, rows, 3), np.float32)
    n[..., 1] = 1
    mat = np.ones((rows, rows), np.uint8)
    table = ScatterTable(rules={1: ScatterRule(0.5, {0: 1.2, 1: 2.0, 2: 2.8}, nothing=4.0)})
    counts = np.zeros(3)
    for c in range(120):
        counts += np.bincount(scatter_chunk(5, (c, -c), (0.0, 0.0), 1.0, h, n, mat, table).model,
                              minlength=3)[:3]
    expected = counts.sum() * np.array([1, 2, 3]) / 6
    assert ((counts - expected) ** 2 / expected).sum() > 13.82


@pytest.mark.parametrize("density", [0.0])
def test_no_density_no_instances(density):
    table = ScatterTable(rules={1: ScatterRule(density, {0: 1.0})})
    inst, _ = run(table=table, water=False)
    assert len(inst) == 0
