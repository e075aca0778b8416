"""Terrain building blocks: interpolation, noise octaves, diamond-square, smoothing, normals."""

from __future__ import annotations

import numpy as np
import pytest

from engine.terrain.diamond_square import diamond_square, flatland
from engine.terrain.interp import bilin_ipol, bilinear_grid, bilinear_points
from engine.terrain.maps import gauss17, mountain_maps
from engine.terrain.materials import Material, classify
from engine.terrain.noise import fbm_grid, fbm_octaves, noisemap_octaves
from engine.terrain.normals import normals_from_heights
from engine.terrain.smoothing import smooth_by_material


@pytest.mark.parametrize("mode", ["wrap", "clamp"])
def test_bilinear_exact_at_grid_points(mode):
    m = np.random.default_rng(0).random((32, 32)) * 2 - 1
    i = np.arange(32, dtype=float)
    g = bilinear_grid(m, i, i, mode)
    np.testing.assert_allclose(g, m, atol=1e-6)
    p = bilinear_points(m, np.array([3.0, 17.0]), np.array([5.0, 9.0]), mode)
    np.testing.assert_allclose(p, [m[3, 5], m[17, 9]], atol=1e-12)


def test_bilinear_linear_between_grid_points():
    m = np.random.default_rng(1).random((32, 32))
    # The report's example: [17.4][9.9] = 60/40 of rows 17/18 of 10/90 of columns 9/10.
    want = 0.6 * (0.1 * m[17, 9] + 0.9 * m[17, 10]) + 0.4 * (0.1 * m[18, 9] + 0.9 * m[18, 10])
    assert bilinear_points(m, np.array([17.4]), np.array([9.9]))[0] == pytest.approx(want, abs=1e-12)
    t = np.linspace(0, 1, 11)
    line = bilinear_grid(m, np.array([4.0]), 7 + t, "clamp")[0]
    np.testing.assert_allclose(line, m[4, 7] + t * (m[4, 8] - m[4, 7]), atol=1e-6)


def test_bilinear_wrap_and_clamp_at_the_border():
    m = np.arange(16.0).reshape(4, 4)
    assert bilinear_points(m, np.array([0.0]), np.array([3.5]), "wrap")[0] == pytest.approx(1.5)
    assert bilinear_points(m, np.array([0.0]), np.array([3.5]), "clamp")[0] == pytest.approx(3.0)
    assert bilinear_points(m, np.array([-2.0]), np.array([-1.0]), "clamp")[0] == pytest.approx(0.0)


def test_bilin_ipol_frequency_spreads_the_map_over_the_world():
    m = np.random.default_rng(2).random((32, 32))
    t = np.zeros((129, 129), np.float32)
    bilin_ipol(t, m, freq=0.5, amp=2.0, world_size=128)  # 16 map cells over 128 vertices
    np.testing.assert_allclose(t[::8, ::8][:16, :16], 2.0 * m[:16, :16], atol=1e-5)
    sub = np.zeros((10, 20), np.float32)
    bilin_ipol(sub, m, freq=0.5, amp=2.0, z0=30, x0=50, world_size=128)
    np.testing.assert_array_equal(sub, t[30:40, 50:70])


def test_noise_octaves_double_frequency_and_halve_amplitude_with_jitter():
    oc = fbm_octaves(np.random.default_rng(3), 400.0, 100.0, 8)
    for a, b in zip(oc, oc[1:], strict=False):
        assert 1.8 <= b.freq / a.freq < 2.0
        assert 1.8 <= a.amp / b.amp < 2.0
    ratios = {round(b.freq / a.freq, 6) for a, b in zip(oc, oc[1:], strict=False)}
    assert len(ratios) > 1  # jitter: not the same factor every time
    passes = noisemap_octaves(np.random.default_rng(3), 8, 0.9)
    assert passes[0] == (1.0, 0.9)
    assert all(1.8 <= q[0] / p[0] < 2.0 for p, q in zip(passes, passes[1:], strict=False))


def test_gradient_noise_is_smooth_and_zero_mean():
    oc = fbm_octaves(np.random.default_rng(4), 64.0, 1.0, 1, jitter=False)
    g = fbm_grid(oc, np.arange(256.0), np.arange(256.0))
    assert abs(float(g.mean())) < 0.1 and 0.1 < float(g.std()) < 0.6
    assert float(np.abs(np.diff(g, axis=1)).max()) < 0.1  # coherent: small steps per vertex


def _ds_levels(m: np.ndarray):
    """Per level: (step, residual of each new point from the mean of its parents)."""
    size = m.shape[0]
    step = size - 1
    while step > 1:
        h = step // 2
        c = m[h::step, h::step]
        mean_c = (
            m[:-1:step, :-1:step]
            + m[:-1:step, step::step]
            + m[step::step, :-1:step]
            + m[step::step, step::step]
        ) / 4
        res = [(c - mean_c).ravel()]
        pad = np.full((size + 2 * h, size + 2 * h), np.nan)
        pad[h:-h, h:-h] = m
        for r0, c0 in ((0, h), (h, 0)):
            pts = m[r0::step, c0::step]
            rr, cc = np.meshgrid(np.arange(r0, size, step), np.arange(c0, size, step), indexing="ij")
            nb = np.stack(
                [
                    pad[rr + h - h, cc + h],
                    pad[rr + h + h, cc + h],
                    pad[rr + h, cc + h - h],
                    pad[rr + h, cc + h + h],
                ]
            )
            res.append((pts - np.nanmean(nb, axis=0)).ravel())
        yield step, np.concatenate(res)
        step = h


def test_diamond_square_fills_every_point_and_follows_the_rule():
    n, rough = 7, 2.0
    m = diamond_square(n, rough, 11, apply_flatland=False).astype(np.float64)
    assert m.shape == (129, 129) and np.all(m != 0) and np.all(np.isfinite(m))
    corners = m[::128, ::128]
    assert np.all(np.abs(corners) <= rough)  # the corners are at the last index, not size-1
    spreads, r, covered = [], rough, 4
    for _step, res in _ds_levels(m):
        assert np.all(np.abs(res) <= r * (1 + 1e-5)), _step
        spreads.append(res.std())
        covered += res.size
        r /= 2
    assert covered == m.size  # every point set by exactly one level
    ratios = np.array(spreads[1:]) / np.array(spreads[:-1])
    big = ratios[2:]  # from the third level on there are enough points for a spread
    assert np.all((big > 0.45) & (big < 0.55)), ratios


def test_diamond_square_seeded():
    a = diamond_square(5, 1.0, 3)
    assert np.array_equal(a, diamond_square(5, 1.0, 3))
    assert not np.array_equal(a, diamond_square(5, 1.0, 4))


def test_flatland_rule():
    h = np.array([-4.0, -0.25, 0.0, 0.5, 2.0], np.float32)
    np.testing.assert_allclose(flatland(h), [-2.0, -0.5, 0.0, 0.5, 2.0])
    m = diamond_square(5, 4.0, 1)
    raw = diamond_square(5, 4.0, 1, apply_flatland=False)
    np.testing.assert_allclose(m, np.where(raw <= 0, -np.sqrt(np.abs(raw)), raw), rtol=1e-6)


def test_smoothing_only_on_selected_materials():
    rng = np.random.default_rng(5)
    h = rng.random((64, 64)).astype(np.float32) * 10
    mat = np.full((64, 64), Material.DARK_ROCK, np.uint8)
    mat[:, :32] = Material.SAND
    out = smooth_by_material(h, mat, {Material.SAND: 7, Material.LIGHT_ROCK: 3})

    def rough(a):
        return float(np.abs(np.diff(a, axis=1)).mean())

    assert rough(out[:, 2:30]) < 0.3 * rough(h[:, 2:30])
    np.testing.assert_array_equal(out[:, 32:], h[:, 32:])  # dark rock kept rough
    mat[:, :32] = Material.LIGHT_ROCK
    out3 = smooth_by_material(h, mat, {Material.SAND: 7, Material.LIGHT_ROCK: 3})
    assert rough(out[:, 2:30]) < rough(out3[:, 2:30]) < rough(h[:, 2:30])


def test_normals_of_a_plane_and_a_known_slope_including_the_edges():
    z, x = np.mgrid[0:20, 0:30].astype(np.float32)
    n = normals_from_heights(0.5 * x - 0.25 * z, spacing=2.0)  # dh/dx = 0.25, dh/dz = -0.125
    want = np.array([-0.25, 1.0, 0.125]) / np.linalg.norm([-0.25, 1.0, 0.125])
    np.testing.assert_allclose(n, np.broadcast_to(want, n.shape), atol=1e-6)
    flat = normals_from_heights(np.full((5, 5), 3.0, np.float32))
    np.testing.assert_array_equal(flat[..., 1], 1.0)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-6)


def test_model_maps_are_zero_at_the_rim_and_one_in_the_centre():
    for m in (*mountain_maps(), gauss17()):
        c = m.shape[0] // 2
        assert m[c, c] == pytest.approx(1.0)
        assert np.all(np.abs(m[0]) < 1e-9) and np.all(np.abs(m[-1]) < 1e-9)
        assert np.all(np.abs(m[:, 0]) < 1e-9) and np.all(np.abs(m[:, -1]) < 1e-9)


def test_materials_from_height_and_slope():
    h = np.array([-5.0, 0.5, 10.0, 45.0, 45.0, 90.0, 90.0], np.float32)
    s = np.array([0.0, 0.0, 0.0, 0.0, 0.4, 0.0, 5.0], np.float32)
    m = classify(h, s, sea_level=0.0, height_scale=100.0)
    assert list(m) == [
        Material.SEA_BED,
        Material.SAND,
        Material.GRASS,
        Material.EARTH,  # the rock band's flat ground: scree and soil, not bare rock
        Material.LIGHT_ROCK,
        Material.SNOW,
        Material.DARK_ROCK,
    ]
    from engine.terrain.materials import MaterialRule

    by_height = classify(h, s, 0.0, 100.0, MaterialRule(slope_rock=0.0))  # height alone
    assert by_height[3] == Material.LIGHT_ROCK


def test_rock_is_where_the_demo_world_is_steep():
    """Rock on steep slopes, not on flat high ground: over the demo world's land, the share
    of rock among vertices under 15 degrees and over 40 degrees."""
    from engine.terrain import default_recipe, generate_world

    r = default_recipe(1025, 0)
    r.spacing = 2.0  # the demo's (game.scene.DEFAULT_CONFIG)
    w = generate_world(r)
    gz, gx = np.gradient(w.height.astype(np.float64), r.spacing)
    slope = np.degrees(np.arctan(np.hypot(gx, gz)))
    rock = np.isin(w.material, [Material.LIGHT_ROCK, Material.DARK_ROCK])
    land = w.material != Material.SEA_BED
    flat, steep = land & (slope < 15), land & (slope > 40)
    print(f"rock on slopes under 15 deg: {rock[flat].mean():.1%}, over 40 deg: {rock[steep].mean():.1%}")
    assert rock[flat].mean() < 0.05 and rock[steep].mean() > 0.6


def test_material_table_matches_the_mask_rule():
    from engine.terrain.materials import MaterialRule, _classify_masks

    rng = np.random.default_rng(8)
    h = (rng.random(200_000) * 1.4 - 0.3).astype(np.float32) * 100
    s = (rng.random(200_000) * 2).astype(np.float32)
    r = MaterialRule()
    for i, th in enumerate((r.beach, r.earth, r.rock, r.snow, 0.0)):  # on the thresholds too
        h[i * 50 : (i + 1) * 50] = np.float32(th) * np.float32(100)
    want = _classify_masks((h - np.float32(0)) * np.float32(1 / 100), s, r)
    np.testing.assert_array_equal(classify(h, s, 0.0, 100.0), want)
