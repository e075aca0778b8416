"""Lakes and the desert in plan view: outlines bent by noise, not the report's circles and
ellipses (which `warp = 0` keeps), measured by the isoperimetric ratio 4 pi A / P^2."""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from engine.terrain import default_recipe
from engine.terrain.biomes import LAKE_BED_W, Desert, Lake, warp_offsets
from engine.terrain.interp import bilinear_grid, bilinear_points
from engine.terrain.maps import MAP_SIZE
from engine.terrain.plan import make_plan
from engine.terrain.recipe import RecipeKeyError, WorldRecipe
from engine.terrain.shapes import contour_length, isoperimetric_ratio


def test_the_measure_is_right_for_a_circle_and_a_rectangle():
    y, x = np.mgrid[-60:60:0.5, -60:60:0.5]
    q, area, per = isoperimetric_ratio(50.0 - np.hypot(x, y), 0.0, 0.5)
    assert per == pytest.approx(2 * np.pi * 50, rel=1e-3) and q == pytest.approx(1.0, abs=0.01)
    assert contour_length(np.minimum(40 - np.abs(x), 20 - np.abs(y)), 0.0, 0.5) == \
        pytest.approx(240.0, rel=1e-3)


def _desert_weight(d: Desert, zs: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """The desert's weight as Desert._apply computes it (sand where it exceeds 0.15)."""
    scale = MAP_SIZE / (2 * d.r)
    u = ((zs - d.cz) * scale + MAP_SIZE / 2)[:, None]
    v = ((xs - d.cx) * scale + MAP_SIZE / 2)[None, :]
    off = warp_offsets(d.warp, zs, xs)
    if off is None:
        return bilinear_grid(d.weight, u[:, 0], v[0], "clamp", 2.5)
    return bilinear_points(d.weight, u + off[0] * MAP_SIZE / 2, v + off[1] * MAP_SIZE / 2,
                           "clamp") * 2.5


def _ratios(warp: float | None) -> dict[str, float]:
    recipe = default_recipe(1025, 0)
    if warp is not None:
        recipe.lakes = [dataclasses.replace(lk, warp=warp) for lk in recipe.lakes]
        recipe.deserts = [dataclasses.replace(d, warp=warp) for d in recipe.deserts]
    out = {}
    for s in make_plan(recipe).stamps:
        if isinstance(s, Lake) and not s.carve:
            z0, z1, x0, x1 = s.bbox()
            zs, xs = np.arange(z0, z1, 0.5), np.arange(x0, x1, 0.5)
            name = f"lake {sum(k.startswith('lake') for k in out) + 1}"
            out[name] = isoperimetric_ratio(s.weights(zs, xs), LAKE_BED_W, 0.5)[0]
        elif isinstance(s, Desert):
            z0, z1, x0, x1 = s.bbox()
            zs, xs = np.arange(z0, z1, 1.0), np.arange(x0, x1, 1.0)
            out["desert"] = isoperimetric_ratio(_desert_weight(s, zs, xs), 0.15, 1.0)[0]
    return out


def test_every_lake_and_the_desert_of_the_demo_have_natural_outlines():
    now, report = _ratios(None), _ratios(0.0)
    print("isoperimetric ratios:", {k: round(v, 3) for k, v in now.items()},
          "the report's:", {k: round(v, 3) for k, v in report.items()})
    assert len(now) == 3 and set(now) == set(report)  # two lakes and a desert
    assert all(q <= 0.7 for q in now.values()), now
    assert all(q >= 0.9 for q in report.values()), report  # circles and an ellipse


def test_the_warp_is_the_same_in_every_band():
    """The world is generated in bands of rows: a lake's bent outline must not depend on
    where a band starts."""
    lake = next(s for s in make_plan(default_recipe(1025, 0)).stamps
                if isinstance(s, Lake) and not s.carve)
    z0, z1, x0, x1 = (int(v) for v in lake.bbox())
    zs, xs = np.arange(z0, z1, dtype=np.float64), np.arange(x0, x1, dtype=np.float64)
    whole = lake.weights(zs, xs)
    k = len(zs) // 3
    parts = np.concatenate([lake.weights(zs[:k], xs), lake.weights(zs[k:], xs)])
    assert np.array_equal(whole, parts) and (whole >= LAKE_BED_W).any()


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_a_warp_out_of_range_names_its_key(value):
    data = tomllib.loads(default_recipe(65, 0).to_toml())
    data["lakes"][0]["warp"] = value
    with pytest.raises(RecipeKeyError, match=r"lakes\[0\]\.warp"):
        WorldRecipe.from_dict(data)
