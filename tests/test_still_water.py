"""Still water of the default world: every lake and the river hold water at their levels;
the water material draws it; named cameras and their command-line errors."""

import json

import numpy as np
import pytest

from engine.terrain import Material, default_recipe, generate_world
from engine.terrain.biomes import Lake
from engine.terrain.plan import make_plan
from engine.terrain.water import SHORE_CELLS, lake_levels, spread, still_water
from game.cli import main
from systems.still_water import still_water_mesh


def grow(mask, k):
    """The mask grown by k steps to the 8 neighbours."""
    for _ in range(k):
        m = mask.copy()
        for s in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            m |= np.roll(mask, s, (0, 1))
        mask = m
    return mask


@pytest.fixture(scope="module")
def default_world():
    recipe = default_recipe(1025, 0)
    recipe.spacing = 2.0
    world = generate_world(recipe)
    plan = make_plan(recipe)
    n = recipe.size
    return recipe, world, plan, still_water(plan, np.arange(n), np.arange(n), world.material)


def test_every_lake_vertex_lies_under_its_lakes_level(default_world):
    recipe, world, plan, level = default_world
    lakes = lake_levels(plan)
    assert len(lakes) == len(recipe.lakes) == 2
    bed = world.material == Material.LAKE_BED
    assert bed.sum() > 2000
    zs, xs = np.nonzero(bed)
    # each lake-bed vertex belongs to the nearest lake and carries exactly that lake's level
    centres = np.array([(x, z) for x, z, _ in lakes])
    nearest = np.argmin((xs[:, None] - centres[None, :, 0]) ** 2
                        + (zs[:, None] - centres[None, :, 1]) ** 2, axis=1)
    expected = np.array([lv for _, _, lv in lakes], np.float32)[nearest]
    assert np.array_equal(level[bed], expected)
    # and nowhere else than on the beds and the few vertices of shore the surface runs under
    beds = np.isin(world.material, [Material.LAKE_BED, Material.RIVER_BED])
    assert not (np.isfinite(level) & ~grow(beds, SHORE_CELLS)).any()
    # and the ground there is under the water: no dry lake pits
    depth = level[bed] - world.height[bed]
    print("lake water depth min/median/max", depth.min(), np.median(depth), depth.max())
    assert depth.min() > 0.1
    # the basin holds the water: past the surface's reach (SHORE_CELLS) the ground is higher
    ring = grow(bed, SHORE_CELLS) & ~grow(bed, SHORE_CELLS - 1)
    ring &= ~grow(world.material == Material.RIVER_BED, 3)  # where the river runs in
    rz, rx = np.nonzero(ring)
    near = np.argmin((rx[:, None] - centres[None, :, 0]) ** 2
                     + (rz[:, None] - centres[None, :, 1]) ** 2, axis=1)
    rim = world.height[ring] - np.array([lv for _, _, lv in lakes], np.float32)[near]
    print("ground above the level where the surface ends: min", rim.min(), "fraction",
          (rim > 0).mean())
    assert (rim > 0).all()


def test_the_river_holds_water_along_its_whole_course(default_world):
    recipe, world, plan, level = default_world
    river = [s for s in plan.stamps if isinstance(s, Lake) and s.carve]
    assert len(river) > 50
    z = np.clip(np.round([s.cz for s in river]).astype(int), 0, recipe.size - 1)
    x = np.clip(np.round([s.cx for s in river]).astype(int), 0, recipe.size - 1)
    assert np.isin(world.material[z, x], [Material.RIVER_BED, Material.LAKE_BED]).all()
    assert (level[z, x] > world.height[z, x]).all()  # wet at every point of its course
    bed = world.material == Material.RIVER_BED
    print("river-bed vertices under water", (level[bed] > world.height[bed]).mean())
    # the surface follows the bed: it falls from the spring to the mouth, never rises
    levels = level[z, x]
    assert levels[0] > levels[-1] + 5 and (np.diff(levels) <= 1e-4).all()
    lake = min(lake_levels(plan), key=lambda c: (c[0] - x[-1]) ** 2 + (c[1] - z[-1]) ** 2)
    assert levels[-1] == pytest.approx(lake[2]) and levels.min() >= lake[2] - 1e-4


def test_the_mesh_puts_every_lake_vertex_at_its_level(default_world):
    recipe, world, plan, level = default_world
    mesh = still_water_mesh(level, recipe.spacing)
    bed = world.material == Material.LAKE_BED
    zs, xs = np.nonzero(bed)
    key = {(int(round(v[0] / 2.0)), int(round(v[2] / 2.0))): v[1] for v in mesh.vertices}
    heights = np.array([key[(x, z)] for z, x in zip(zs, xs, strict=True)])
    assert np.array_equal(heights, level[bed])


def test_unknown_camera_and_bad_water_settings_are_one_error_line(capsys, tmp_path):
    assert main(["render", "--camera", "nosuch", "--size", "64x48", "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["terra render: error: unknown camera 'nosuch' (known: spring, river, lake, "
                   "overview, sea, desert, forest, sunset)"]
    assert main(["render", "--set", "water.particle_radius=-1", "--scene", "mesh",
                 "--size", "64x48", "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("terra render: error: water.particle_radius")
    assert main(["render", "--set", "water.filter=box", "--scene", "mesh",
                 "--size", "64x48", "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "narrow-range" in err[0]


def test_cameras_lists_every_viewpoint(capsys):
    assert main(["cameras", "--json"]) == 0
    poses = json.loads(capsys.readouterr().out)
    assert [p["name"] for p in poses] == ["spring", "river", "lake", "overview", "sea",
                                          "desert", "forest", "sunset"]
    assert poses[3]["position"][1] > poses[0]["position"][1] + 100  # overview from high up
    assert [p["time_of_day"] for p in poses].count(None) == 7  # only the sunset has an hour
    assert poses[-1]["time_of_day"] == 0.735


def test_render_takes_the_tour_script(capsys, tmp_path):
    """`--script tour` reaches the tour (the mesh scene has no named cameras to fly through)."""
    from game.input_scripts import get_script

    assert get_script("tour")(0) == []
    assert main(["render", "--script", "tour", "--scene", "mesh", "--size", "64x48",
                 "--out", str(tmp_path / "t.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["terra render: error: the tour needs named cameras; the mesh scene has none"]


def test_spread_gives_dry_vertices_the_highest_wet_neighbour():
    """Checked against a vertex-by-vertex loop on a small grid with NaN and inf cells."""
    rng = np.random.default_rng(3)
    level = np.where(rng.random((24, 31)) < 0.08, rng.random((24, 31)) * 50, np.nan)
    level = level.astype(np.float32)
    level[5, 5] = np.inf  # not water: filled like a dry vertex, never spread
    expect = level.copy()
    for _ in range(2):
        prev = expect.copy()
        for z, x in np.ndindex(prev.shape):
            if np.isfinite(prev[z, x]):
                continue
            near = prev[max(z - 1, 0):z + 2, max(x - 1, 0):x + 2]
            near = near[np.isfinite(near)]
            if near.size:
                expect[z, x] = near.max()
    assert np.array_equal(spread(level, 2), expect, equal_nan=True)
