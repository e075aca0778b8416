"""The plan of a recipe: everything drawn at random or looked up once per world.

Octave parameters, model maps, the diamond-square map of the "diamond-square" method, the
biome stamps (with their diamond-square maps, desert levels, lake bottoms) and the chain of
lakes of each river. A plan is a pure function of the recipe and is cached, so a tile and
the whole world use the very same plan.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field

import numpy as np

from .biomes import (
    Band,
    Desert,
    DSMountain,
    Lake,
    MapMountain,
    Stamp,
    apply_stamps,
    bezier_chain,
    outline_warp,
    river_controls,
)
from .diamond_square import diamond_square
from .maps import desert_maps, gauss17, mountain_maps, noise_map
from .noise import (
    Octave,
    OctaveColumns,
    add_rows,
    fbm_octaves,
    noisemap_grid,
    noisemap_octaves,
    prepare_columns,
)
from .recipe import WorldRecipe

__all__ = ["Plan", "make_plan", "base_heights", "raw_band", "heights_at", "LAKE_FILL",
           "RIVER_FILL"]

LAKE_FILL = 0.6  # a lake's water stands this fraction of its depth above its bottom
RIVER_FILL = 0.6  # a river's water stands this fraction of its depth above its bed line

# The report's `terraform` macro structures: model map name, (frequency, amplitude) passes.
_MACRO = {
    "noise": ("noise", [(0.5, 10.0), (1.0, 5.05)]),
    "desert": ("desert1", [(10.0, 4.0)]),
    "mountain1": ("mountain1", [(8.0, 20.0)]),
    "mountain2": ("mountain2", [(10.0, 4.0)]),
    "mountain3": ("mountain3", [(10.0, 10.0)]),
}
# Report units per height-scale metre for the noise-map method (its amplitudes reach ~15).
_REPORT_UNITS = 50.0


@dataclass(slots=True)
class Plan:
    """Per-world constants derived from a recipe (see module docstring)."""

    recipe: WorldRecipe
    octaves: list[Octave] = field(default_factory=list)
    maps: dict[str, np.ndarray] = field(default_factory=dict)
    passes: list[tuple[str, list[tuple[float, float]]]] = field(default_factory=list)
    ds_map: np.ndarray | None = None
    stamps: list[Stamp] = field(default_factory=list)
    _boxes: np.ndarray | None = None

    def boxes(self) -> np.ndarray:
        """Bounding boxes of all stamps (stamps x 4: z0, z1, x0, x1), built once."""
        if self._boxes is None or len(self._boxes) != len(self.stamps):
            self._boxes = np.array([s.bbox() for s in self.stamps]).reshape(-1, 4)
        return self._boxes


def _rng(seed: int, purpose: int, index: int = 0) -> np.random.Generator:
    """A generator for one purpose of one world (independent streams)."""
    return np.random.default_rng([seed & 0xFFFFFFFF, purpose, index])


@functools.lru_cache(maxsize=4)
def _plan_cached(key: str) -> Plan:
    return _build(WorldRecipe.from_dict(tomllib.loads(key)))


def make_plan(recipe: WorldRecipe) -> Plan:
    """The (cached) plan of `recipe`."""
    return _plan_cached(recipe.to_toml())


def _build(r: WorldRecipe) -> Plan:
    plan = Plan(r)
    m1, m2, m3 = mountain_maps()
    d1, d2 = desert_maps(_rng(r.seed, 2))
    plan.maps = {
        "noise": noise_map(_rng(r.seed, 1)),
        "mountain1": m1,
        "mountain2": m2,
        "mountain3": m3,
        "desert1": d1,
        "desert2": d2,
        "gauss17": gauss17(),
    }
    if r.method == "gradient":
        plan.octaves = fbm_octaves(_rng(r.seed, 3), r.wavelength, 0.55 * r.height_scale, r.octaves, r.jitter)
    elif r.method == "noisemap":
        unit = r.height_scale / _REPORT_UNITS
        name, macro = _MACRO[r.macro]
        plan.passes = [(name, [(f, a * unit) for f, a in macro])]
        rough = noisemap_octaves(_rng(r.seed, 3), r.octaves, 0.9 * unit, r.jitter)
        plan.passes.append(("noise", rough))
    else:
        n = max(1, math.ceil(math.log2(r.size - 1)))
        wrinkle = 8.0 * r.ds_roughness  # the report's surfaceWrink 8 at 4096^2
        ds = diamond_square(n, wrinkle, _rng(r.seed, 4))
        ds = ds[: r.size, : r.size]
        ds *= np.float32(r.height_scale / wrinkle)
        plan.ds_map = ds
    _add_stamps(plan)
    return plan


def _add_stamps(plan: Plan) -> None:
    """Mountains, then deserts, then lakes, then rivers, each in recipe order."""
    r, maps = plan.recipe, plan.maps
    for i, m in enumerate(r.mountains):
        if m.kind == "ds":
            n = max(2, math.ceil(math.log2(max(2.0, 2 * m.range))))
            ds = diamond_square(min(n, 12), 1.0, _rng(r.seed, 10, i), apply_flatland=False)
            ds /= max(float(np.abs(ds).max()), 1e-6)
            plan.stamps.append(DSMountain(m.x, m.z, m.range, m.height, m.roughness, ds, maps["mountain3"]))
        else:
            model = maps["mountain" + m.kind[-1]]
            plan.stamps.append(MapMountain(m.x, m.z, m.range, m.height, model))
    for i, d in enumerate(r.deserts):
        level = d.level
        if level is None:
            here = float(heights_at(plan, np.array([d.z]), np.array([d.x]))[0])
            level = max(here, r.sea_level + 0.03 * r.height_scale)
        plan.stamps.append(
            Desert(
                d.x,
                d.z,
                d.range,
                level,
                d.dune_height,
                d.dunes,
                maps["mountain3"],
                maps[f"desert{d.dune_map}"],
                warp=outline_warp(_rng(r.seed, 31, i), d.range, d.warp),
            )
        )
    for i, lk in enumerate(r.lakes):
        here = float(heights_at(plan, np.array([lk.z]), np.array([lk.x]))[0])
        plan.stamps.append(
            Lake(
                lk.x,
                lk.z,
                lk.radius,
                lk.stretch,
                lk.rotation,
                here - lk.depth,
                maps["gauss17"],
                shore=lk.shore,
                level=here - (1.0 - LAKE_FILL) * lk.depth,
                warp=outline_warp(_rng(r.seed, 30, i), max(lk.radius, lk.radius * lk.stretch), lk.warp),
            )
        )
    river_lakes: list[Stamp] = []
    for i, rv in enumerate(r.rivers):
        if rv.midpoints is not None:
            controls = np.array([rv.start, *rv.midpoints, rv.end], np.float64)
        else:
            controls = river_controls(rv.start, rv.end, rv.wiggle, _rng(r.seed, 20, i))
        pts = bezier_chain(controls, max(0.5, rv.width * 0.5))
        ground = heights_at(plan, pts[:, 1], pts[:, 0])
        bottom = np.minimum.accumulate(ground - rv.depth)  # water only runs downhill
        # the water never stands lower than the lake the river runs into
        floor = max((s.level for s in plan.stamps if isinstance(s, Lake) and s.level is not None
                     and np.hypot(s.cx - rv.end[0], s.cz - rv.end[1]) <= max(s.ax, s.az)),
                    default=-np.inf)
        for (px, pz), b in zip(pts, bottom, strict=True):
            river_lakes.append(Lake(px, pz, rv.width, 1.0, 0.0, float(b), maps["gauss17"], carve=True,
                                    level=max(float(b) + RIVER_FILL * rv.depth, float(floor))))
    plan.stamps.extend(river_lakes)


def base_heights(
    plan: Plan, zs: np.ndarray, xs: np.ndarray, columns: list[OctaveColumns] | None = None
) -> np.ndarray:
    """Heights before biomes on the grid of world rows zs x columns xs (float32, metres)."""
    r = plan.recipe
    if r.method == "gradient":
        zs_m = np.asarray(zs, np.float64) * r.spacing
        xs_m = np.asarray(xs, np.float64) * r.spacing
        if columns is None:
            columns = [prepare_columns(o, xs_m, float(zs_m.min()), float(zs_m.max())) for o in plan.octaves]
        h = np.full((len(zs), len(xs)), np.float32(r.base * r.height_scale), np.float32)
        for c in columns:
            add_rows(c, zs_m, h)
        return h
    if r.method == "noisemap":
        h = np.full((len(zs), len(xs)), np.float32(r.base * r.height_scale), np.float32)
        for name, passes in plan.passes:
            noisemap_grid(plan.maps[name], passes, zs, xs, r.size, out=h)
        return h
    assert plan.ds_map is not None
    return plan.ds_map[np.asarray(zs)][:, np.asarray(xs)]


def raw_band(
    plan: Plan,
    zs: np.ndarray,
    xs: np.ndarray,
    columns: list[OctaveColumns] | None = None,
    stamps: list[Stamp] | None = None,
) -> Band:
    """Heights with biomes applied (and biome material marks) on the grid zs x xs."""
    band = Band.empty(zs, xs)
    band.h[...] = base_heights(plan, band.zs, band.xs, columns)
    if stamps is None:
        apply_stamps(plan.stamps, band, plan.boxes())
    else:
        apply_stamps(stamps, band)
    return band


def heights_at(plan: Plan, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Heights at points (z, x) with the stamps placed so far (nearest vertex, clamped)."""
    n = plan.recipe.size
    zi = np.clip(np.rint(z), 0, n - 1).astype(np.int64)
    xi = np.clip(np.rint(x), 0, n - 1).astype(np.int64)
    uz, iz = np.unique(zi, return_inverse=True)
    ux, ix = np.unique(xi, return_inverse=True)
    out = np.empty(len(zi), np.float32)
    step = max(1, 2_000_000 // max(1, len(ux)))
    for a in range(0, len(uz), step):  # bound the grid's memory for long rivers
        band = raw_band(plan, uz[a : a + step], ux, stamps=list(plan.stamps))
        sel = (iz >= a) & (iz < a + step)
        out[sel] = band.h[iz[sel] - a, ix[sel]]
    return out
