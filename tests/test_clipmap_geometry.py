"""Clipmap geometry and placement on the CPU: counts, coverage, watertightness, snapping."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from engine.errors import TerraError
from engine.terrain.clipmap import (
    ClipmapConfig,
    build_patches,
    expected_counts,
    level_counts,
    place_levels,
    world_triangles,
)


@pytest.mark.parametrize("n,levels", [(15, 3), (31, 4), (63, 5), (255, 6)])
def test_level_vertex_and_triangle_counts_match_formulas(n: int, levels: int) -> None:
    cfg = ClipmapConfig(n, levels)
    patches = build_patches(cfg)
    for lvl in range(levels):
        for trim in ((0, 0), (0, 1), (1, 0), (1, 1)):
            assert level_counts(cfg, lvl, patches, trim) == expected_counts(cfg, lvl)
    m = cfg.m
    assert len(patches["block"].vertices) == m * m
    assert len(patches["block"].indices) == 2 * (m - 1) ** 2
    assert len(patches["degenerate"].indices) == 2 * (n - 1)


def test_triangles_per_frame_do_not_depend_on_camera() -> None:
    cfg = ClipmapConfig(31, 4)
    totals = {sum(level_counts(cfg, lvl, trim=tuple(p.trims[lvl]))[1] for lvl in range(4))
              for p in (place_levels(cfg, c) for c in [(0, 0), (7.3, -91.2), (1e5, 3.5)])}
    assert len(totals) == 1


def test_config_rejects_bad_sizes() -> None:
    for n in (16, 30, 7, 100):
        with pytest.raises(TerraError, match="2\\^k - 1"):
            ClipmapConfig(n, 3)
    with pytest.raises(TerraError, match="levels"):
        ClipmapConfig(31, 0)


def _coverage(cfg: ClipmapConfig, placement) -> tuple[np.ndarray, np.ndarray]:
    """Count how many non-degenerate level triangles cover each fine sample point."""
    outer = placement.origins[-1]
    ext = cfg.extent_cells()
    counts = np.zeros((ext, ext), np.int32)
    per_level = np.zeros((cfg.levels, ext, ext), np.int32)
    off = np.array([0.3, 0.6])  # on no grid line or diagonal, so the owner is unambiguous
    patches = build_patches(cfg)
    for lvl in range(cfg.levels):
        tris, degenerate = world_triangles(cfg, lvl, tuple(placement.origins[lvl]),
                                           tuple(placement.trims[lvl]), patches)
        tris = tris[~degenerate].astype(np.float64)
        k = 1 << lvl
        lo = tris.min(axis=1)  # each triangle lies in one k x k cell
        gz, gx = np.mgrid[0:k, 0:k]
        pts = lo[:, None, None, :] + np.stack([gx, gz], -1)[None] + off  # (T, k, k, 2)
        a, b, c = (tris[:, i][:, None, None, :] for i in range(3))

        def cross(u, v, p):
            return (v[..., 0] - u[..., 0]) * (p[..., 1] - u[..., 1]) - \
                   (v[..., 1] - u[..., 1]) * (p[..., 0] - u[..., 0])

        d1, d2, d3 = cross(a, b, pts), cross(b, c, pts), cross(c, a, pts)
        inside = ((d1 > 0) & (d2 > 0) & (d3 > 0)) | ((d1 < 0) & (d2 < 0) & (d3 < 0))
        cells = np.floor(pts[inside] - outer).astype(np.int64)
        assert cells.min() >= 0 and cells.max() < ext, f"level {lvl} leaves the view square"
        np.add.at(per_level[lvl], (cells[:, 1], cells[:, 0]), 1)
    counts = per_level.sum(axis=0)
    return counts, per_level


@pytest.mark.parametrize("camera", [(0.0, 0.0), (13.7, -5.2), (-100.5, 77.9), (63.99, 64.01)])
def test_levels_cover_the_view_square_exactly_once(camera: tuple[float, float]) -> None:
    cfg = ClipmapConfig(31, 4)
    placement = place_levels(cfg, camera)
    counts, per_level = _coverage(cfg, placement)
    assert counts.min() == 1 and counts.max() == 1  # no gap, no overlap
    # each level is a ring around the finer one: level 0 holds the camera
    ext = cfg.extent_cells()
    cam = np.floor(np.array(camera) - placement.origins[-1]).astype(int)
    assert 0 <= cam[0] < ext and per_level[0, cam[1], cam[0]] == 1


def test_mesh_is_watertight_with_degenerate_triangles() -> None:
    """Every edge is shared by two triangles except the outer border of the coarsest level."""
    cfg = ClipmapConfig(31, 4)
    placement = place_levels(cfg, (21.4, -9.6))
    edges: Counter = Counter()
    for lvl in range(cfg.levels):
        tris, _ = world_triangles(cfg, lvl, tuple(placement.origins[lvl]),
                                  tuple(placement.trims[lvl]))
        for i, j in ((0, 1), (1, 2), (2, 0)):
            a, b = tris[:, i], tris[:, j]
            key = np.where((a[:, :1] < b[:, :1]) | ((a[:, :1] == b[:, :1]) & (a[:, 1:] < b[:, 1:])),
                           np.concatenate([a, b], 1), np.concatenate([b, a], 1))
            edges.update(map(tuple, key.tolist()))
    once = [e for e, c in edges.items() if c == 1]
    assert all(c <= 2 for c in edges.values())
    lo, hi = placement.origins[-1], placement.origins[-1] + cfg.extent_cells()
    border = [e for e in once if (e[0] == e[2] and e[0] in (lo[0], hi[0]))
              or (e[1] == e[3] and e[1] in (lo[1], hi[1]))]
    assert len(border) == len(once) == 4 * (cfg.n - 1)


def test_without_degenerate_triangles_t_junctions_stay_open() -> None:
    cfg = ClipmapConfig(31, 3)
    placement = place_levels(cfg, (0.0, 0.0))
    tris, degenerate = world_triangles(cfg, 0, tuple(placement.origins[0]))
    u, v = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    area = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    assert np.all(area[degenerate] == 0) and np.all(area[~degenerate] != 0)
    assert degenerate.sum() == 2 * (cfg.n - 1)


def test_each_level_snaps_to_twice_its_spacing_and_nests() -> None:
    cfg = ClipmapConfig(31, 5)
    rng = np.random.default_rng(1)
    for cam in rng.uniform(-5000, 5000, size=(200, 2)):
        p = place_levels(cfg, tuple(cam))
        for lvl in range(cfg.levels):
            assert np.all(p.origins[lvl] % (2 << lvl) == 0)
        # the finest level stays centred under the camera within one grid step
        assert np.all(np.abs(p.centre(cfg, 0) - cam) <= 1.0)
        for lvl in range(1, cfg.levels):
            s = 1 << lvl
            hole = p.origins[lvl] + (cfg.m - 1) * s
            d = (p.origins[lvl - 1] - hole) // s
            assert np.all((p.origins[lvl - 1] - hole) % s == 0)
            assert np.array_equal(d, p.trims[lvl]) and set(d.tolist()) <= {0, 1}


def test_rings_shift_recursively_like_the_report() -> None:
    """A level moves only when the finer level has run out of room (and by one snap step)."""
    cfg = ClipmapConfig(31, 5)
    rng = np.random.default_rng(2)
    cam = np.array([3.0, -7.0])
    prev = place_levels(cfg, tuple(cam))
    for _ in range(2000):
        cam = cam + rng.choice([-1.0, 1.0], size=2) * rng.uniform(0.1, 1.0)
        cur = place_levels(cfg, tuple(cam))
        moved = cur.origins != prev.origins  # (levels, axis)
        for lvl in range(1, cfg.levels):
            assert np.all(~moved[lvl] | moved[lvl - 1])  # no room: the finer one pushed it
            # the report's alignment flags: moving the finer level flips the trim side
            flipped = cur.trims[lvl] != prev.trims[lvl]
            assert np.array_equal(flipped, moved[lvl - 1])
        step = np.abs(cur.origins - prev.origins)
        assert np.all((step == 0) | (step == (2 << np.arange(cfg.levels))[:, None]))
        prev = cur
