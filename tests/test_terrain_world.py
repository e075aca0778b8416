"""Biomes, recipes and whole-world generation: lakes, rivers, seeds, tiles, the CLI."""

from __future__ import annotations

import json
from collections import deque

import numpy as np
import pytest

from engine.errors import TerraError
from engine.terrain import (
    LakeSpec,
    Material,
    RiverSpec,
    WorldRecipe,
    default_recipe,
    generate_tile,
    generate_world,
)
from engine.terrain.biomes import Band, Lake, bezier_chain
from engine.terrain.maps import gauss17
from engine.terrain.plan import make_plan


def test_lake_lowers_the_centre_to_its_depth_and_leaves_the_outside_untouched():
    zs = np.arange(100)
    band = Band.empty(zs, zs)
    band.h[...] = 10.0
    lake = Lake(40, 50, radius=12, stretch=0.5, rotation_deg=30, bottom=2.0, gauss=gauss17())
    lake.apply(band)
    assert band.h[50, 40] == np.float32(2.0)
    z0, z1, x0, x1 = lake.bbox()
    outside = np.ones((100, 100), bool)
    outside[int(np.ceil(z0)) : int(z1) + 1, int(np.ceil(x0)) : int(x1) + 1] = False
    assert np.all(band.h[outside] == 10.0)
    assert np.all((band.h >= 2.0) & (band.h <= 10.0))
    w = lake.weights(zs, zs)
    assert np.all(band.h[w == 0] == 10.0)  # beyond the rim nothing changes
    assert band.bio[50, 40] == Material.LAKE_BED
    # Stretch 0.5 rotated by 30 degrees: the long axis has more lowered cells than the short.
    along = np.array([band.h[int(round(50 + t * 0.5)), int(round(40 + t * 0.866))] for t in (9,)])
    across = np.array([band.h[int(round(50 + t * 0.866)), int(round(40 - t * 0.5))] for t in (9,)])
    assert along[0] < across[0]


def _land_recipe(size=193, seed=5, **kw):
    r = WorldRecipe(seed=seed, size=size, wavelength=150.0, height_scale=20.0, base=2.0, **kw)
    return r


def _connected(mask: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    seen = np.zeros_like(mask)
    q = deque([a])
    seen[a] = True
    while q:
        z, x = q.popleft()
        if (z, x) == b:
            return True
        for dz, dx in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            nz, nx = z + dz, x + dx
            if 0 <= nz < mask.shape[0] and 0 <= nx < mask.shape[1] and mask[nz, nx] and not seen[nz, nx]:
                seen[nz, nx] = True
                q.append((nz, nx))
    return False


def test_river_connects_start_and_end_with_earth_banks_but_not_over_a_lake():
    lake = LakeSpec(150, 140, radius=18, depth=6.0)
    base = _land_recipe(lakes=[lake])
    river = _land_recipe(lakes=[lake], rivers=[RiverSpec((30, 40), (150, 140), width=4.0, depth=3.0)])
    w0, w1 = generate_world(base), generate_world(river)
    bed = w1.material == Material.RIVER_BED
    lakebed = w1.material == Material.LAKE_BED
    assert bed[40, 30]
    assert _connected(bed | lakebed, (40, 30), (140, 150))
    assert float(w1.height[bed].mean()) < float(w0.height[bed].mean()) - 1.0  # carved
    assert np.all(w1.height[bed] < w0.height[bed])  # every river-bed vertex was lowered
    was_wet = np.isin(w0.material, [Material.LAKE_BED, Material.SEA_BED])
    assert np.all(np.isin(w1.material[was_wet], [Material.LAKE_BED, Material.SEA_BED]))
    nb = np.zeros_like(bed)
    nb[1:] |= bed[:-1]
    nb[:-1] |= bed[1:]
    nb[:, 1:] |= bed[:, :-1]
    nb[:, :-1] |= bed[:, 1:]
    ring = nb & ~bed
    allowed = [Material.RIVER_BED, Material.EARTH, Material.LAKE_BED, Material.SEA_BED]
    assert np.all(np.isin(w1.material[ring], allowed))
    assert (w1.material[ring] == Material.EARTH).mean() > 0.5


def test_river_with_given_midpoints_follows_them():
    mids = [(60.0, 150.0), (140.0, 150.0)]
    r = _land_recipe(rivers=[RiverSpec((30, 40), (170, 40), width=4.0, midpoints=mids)])
    w = generate_world(r)
    bed = w.material == Material.RIVER_BED
    assert bed[40, 30] and bed[40, 170]
    assert bed[100:, :].any() and _connected(bed, (40, 30), (40, 170))
    pts = bezier_chain(np.array([(30, 40), *mids, (170, 40)]), 1.0)
    np.testing.assert_allclose(pts[0], (30, 40))
    np.testing.assert_allclose(pts[-1], (170, 40))


def test_same_seed_same_bits_other_seed_different():
    a = generate_world(default_recipe(129, 1))
    b = generate_world(default_recipe(129, 1), workers=1, band_rows=17, chunk_cols=50)
    c = generate_world(default_recipe(129, 2))
    for f in ("height", "normal", "material"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    assert not np.array_equal(a.height, c.height)


@pytest.mark.parametrize("method", ["gradient", "noisemap", "diamond-square"])
def test_whole_and_tiled_generation_are_identical(method):
    r = default_recipe(161, 3)
    r.method = method
    whole = generate_world(r)
    assert whole.height.dtype == np.float32 and whole.normal.shape == (161, 161, 3)
    assert whole.material.dtype == np.uint8
    for f in ("height", "normal", "material"):
        got = np.empty_like(getattr(whole, f))
        for z0, z1 in ((0, 37), (37, 100), (100, 161)):
            for x0, x1 in ((0, 1), (1, 64), (64, 160), (160, 161)):
                tile = generate_tile(r, x0, z0, x1 - x0, z1 - z0)
                got[z0:z1, x0:x1] = getattr(tile, f)
        assert np.array_equal(got, getattr(whole, f)), f


def test_default_world_has_its_biomes_and_unit_normals():
    r = default_recipe(257, 4)
    assert r.mountains and r.deserts and r.lakes and r.rivers
    w = generate_world(r)
    counts = np.bincount(w.material.ravel(), minlength=9)
    for m in (Material.SAND, Material.GRASS, Material.RIVER_BED, Material.LAKE_BED):
        assert counts[m] > 0, m.name
    np.testing.assert_allclose(np.linalg.norm(w.normal, axis=-1), 1.0, atol=1e-5)
    assert np.all(w.normal[..., 1] > 0)
    stamps = make_plan(r).stamps
    assert len(stamps) > 10


def test_recipe_round_trips_through_toml(tmp_path):
    r = default_recipe(513, 9)
    r.rivers.append(RiverSpec((1, 2), (300, 400), midpoints=[(10.5, 20.0)]))
    p = tmp_path / "world.toml"
    p.write_text(r.to_toml())
    back = WorldRecipe.from_toml(p)
    assert back == r and back.to_dict() == r.to_dict()


@pytest.mark.parametrize(
    "text, key",
    [
        ('seed = 1\nsize = 65\nmethod = "fractal"\n', "method"),
        (
            "seed = 1\nsize = 65\n[[lakes]]\nx = 1\nz = 2\nradius = 'big'\ndepth = 3\n",
            "lakes[0].radius",
        ),
        ("seed = 1\nsize = 65\ncolour = 3\n", "colour"),
        ("size = 65\n", "seed"),
        ("seed = 1\nsize = 65\n[smoothing]\nsand = 5\n", "smoothing.sand"),
    ],
)
def test_recipe_errors_name_the_file_and_key(tmp_path, text, key):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(TerraError) as e:
        WorldRecipe.from_toml(p)
    assert str(p) in str(e.value) and key in str(e.value)


def test_tile_outside_the_world_is_an_error():
    with pytest.raises(TerraError, match="not inside"):
        generate_tile(default_recipe(65, 1), 60, 0, 10, 10)


def test_worldgen_cli_json_and_preview(tmp_path, capsys):
    from game.cli import main

    png = tmp_path / "relief.png"
    rc = main(
        [
            "worldgen",
            "--size",
            "129",
            "--seed",
            "3",
            "--preview",
            str(png),
            "--json",
            "--no-progress",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["size"] == 129 and out["seed"] == 3 and out["total_s"] > 0
    assert {"height", "materials", "smooth", "normals"} <= set(out["timings"])
    fr = out["stats"]["materials"]
    assert abs(sum(fr.values()) - 1.0) < 1e-4 and out["stats"]["min"] < out["stats"]["max"]
    from PIL import Image

    assert Image.open(png).size == (129, 129)
    assert main(["worldgen", "--config", str(tmp_path / "missing.toml")]) == 2


def test_progress_reports_rising_fractions_up_to_one():
    calls = []
    generate_world(default_recipe(129, 1), lambda s, f: calls.append((s, f)), band_rows=16)
    fr = [f for s, f in calls if s == "terrain"]
    assert fr == sorted(fr) and fr[-1] == 1.0 and len(fr) == 9  # 9 bands of one block each


@pytest.mark.parametrize("macro", ["noise", "desert", "mountain1", "mountain2", "mountain3"])
def test_noisemap_macro_structures_differ(macro):
    r = WorldRecipe(seed=2, size=129, method="noisemap", macro=macro, height_scale=50.0)
    w = generate_world(r)
    assert np.all(np.isfinite(w.height)) and float(w.height.std()) > 0.5
    other = WorldRecipe(seed=2, size=129, method="noisemap", macro="noise", height_scale=50.0)
    if macro != "noise":
        assert not np.array_equal(w.height, generate_world(other).height)


def test_diamond_square_world_uses_the_flatland_map():
    r = WorldRecipe(seed=4, size=129, method="diamond-square", height_scale=40.0)
    r.smoothing = {k: 0 for k in r.smoothing}
    w = generate_world(r)
    ds = make_plan(r).ds_map
    np.testing.assert_array_equal(w.height, ds)  # no stamps, no smoothing: the map itself
    assert float(w.height.min()) < 0 < float(w.height.max())


def test_lake_in_a_world_reaches_its_depth_and_leaves_the_rest_alone():
    lake = LakeSpec(96, 90, radius=20, depth=5.0, rotation=35.0, stretch=0.6, warp=0.0)  # the report's
    dry = _land_recipe()
    wet = _land_recipe(lakes=[lake])
    for r in (dry, wet):
        r.smoothing = {k: 0 for k in r.smoothing}
    w0, w1 = generate_world(dry), generate_world(wet)
    assert w1.height[90, 96] == pytest.approx(w0.height[90, 96] - 5.0, abs=1e-3)
    ext = float(np.hypot(20, 12))
    z, x = np.mgrid[0:193, 0:193]
    far = (np.abs(z - 90) > ext + 1) | (np.abs(x - 96) > ext + 1)
    assert np.array_equal(w1.height[far], w0.height[far])
    assert w1.material[90, 96] == Material.LAKE_BED


def test_desert_flattens_adds_dunes_and_marks_sand_inside_its_radius():
    from engine.terrain.biomes import Desert
    from engine.terrain.maps import desert_maps, mountain_maps

    rng = np.random.default_rng(1)
    zs = np.arange(120)
    band = Band.empty(zs, zs)
    rough = (rng.random((120, 120)) * 20).astype(np.float32)
    band.h[...] = rough
    _, d2 = desert_maps(rng)
    Desert(60, 60, 40, level=5.0, dune_height=2.0, dunes=3.0, weight=mountain_maps()[2], dune_map=d2).apply(
        band
    )
    inner = band.h[45:75, 45:75]
    assert float(inner.std()) < 0.2 * float(rough[45:75, 45:75].std())
    assert 5.0 <= float(inner.mean()) <= 7.0  # the level plus dunes of up to 2 m
    assert np.all(band.bio[50:70, 50:70] == Material.SAND)
    assert np.array_equal(band.h[:19], rough[:19]) and np.all(band.bio[:19] != Material.SAND)


def test_ds_mountain_rises_in_its_centre_and_stays_in_its_range():
    from engine.terrain.biomes import DSMountain
    from engine.terrain.diamond_square import diamond_square
    from engine.terrain.maps import mountain_maps

    zs = np.arange(100)
    band = Band.empty(zs, zs)
    ds = diamond_square(6, 1.0, 2, apply_flatland=False)
    ds /= np.abs(ds).max()
    DSMountain(50, 40, 30, height=80.0, roughness=0.35, ds=ds, weight=mountain_maps()[2]).apply(band)
    assert band.h[40, 50] > 40.0 and np.all(band.h >= 0)
    z, x = np.mgrid[0:100, 0:100]
    outside = (np.abs(z - 40) > 30) | (np.abs(x - 50) > 30)
    assert np.all(band.h[outside] == 0)


def test_tiles_are_exact_with_other_spacing_sea_level_and_blocks():
    r = default_recipe(200, 5)
    r.spacing, r.sea_level = 2.5, 3.0
    w = generate_world(r, band_rows=23, chunk_cols=77)
    t = generate_tile(r, 13, 150, 187, 50)
    for f in ("height", "normal", "material"):
        assert np.array_equal(getattr(t, f), getattr(w, f)[150:200, 13:200]), f
