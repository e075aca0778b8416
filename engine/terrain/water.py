"""Still water of a generated world: the level of every lake and of the river, per vertex.

The plan's lake stamps carry their water level (`Lake.level`, LAKE_FILL of the depth above
the bottom), and the generator shapes each lake into a basin that holds water up to it:
every lake-bed vertex lies below its lake's level. The river's stamps carry the level of
the water along the bed (RIVER_FILL of the river's depth above its bed line). `still_water`
assigns each lake-bed vertex its lake's level and each river-bed vertex the level of the
river stamp that weighs most there, and the vertices up to SHORE_CELLS beyond the beds the
highest level next to them (the surface runs under the shore; where the ground stands above
it, the depth test hides it); every other vertex gets NaN (no still water).
"""

from __future__ import annotations

import numpy as np

from .biomes import Lake
from .materials import Material
from .plan import Plan

__all__ = ["still_water", "lake_levels"]


def lake_levels(plan: Plan) -> list[tuple[float, float, float]]:
    """(x, z, level) of every lake of the plan (river stamps excluded), in recipe order."""
    return [(s.cx, s.cz, s.level) for s in plan.stamps
            if isinstance(s, Lake) and not s.carve and s.level is not None]


def still_water(plan: Plan, zs: np.ndarray, xs: np.ndarray, material: np.ndarray) -> np.ndarray:
    """Water level (metres) of the vertices zs x xs (grid indices) whose `material` is lake or
    river bed; NaN elsewhere. float32 [len(zs), len(xs)]."""
    zs, xs = np.asarray(zs), np.asarray(xs)
    level = np.full((len(zs), len(xs)), np.nan, np.float32)
    best = np.zeros(level.shape, np.float32)
    lake_bed = material == Material.LAKE_BED
    river_bed = material == Material.RIVER_BED
    for s in plan.stamps:
        if not isinstance(s, Lake) or s.level is None:
            continue
        z0, z1, x0, x1 = s.bbox()
        rows = np.nonzero((zs >= z0) & (zs <= z1))[0]
        cols = np.nonzero((xs >= x0) & (xs <= x1))[0]
        if not len(rows) or not len(cols):
            continue
        sub = np.ix_(rows, cols)
        w = s.weights(zs[rows], xs[cols])
        bed = river_bed[sub] if s.carve else lake_bed[sub]
        take = bed & (w > best[sub]) & (w > 0)
        if not s.carve:
            take = bed & (w > 0)  # a lake owns its bed outright
            w = np.where(take, 2.0, 0.0).astype(np.float32)  # above any river weight
        lv, bw = level[sub], best[sub]
        lv[take] = s.level
        bw[take] = w[take]
        level[sub], best[sub] = lv, bw
    return spread(level, SHORE_CELLS)


SHORE_CELLS = 3  # vertices beyond the bed the surface reaches (the terrain's depth clips it)


def spread(level: np.ndarray, cells: int) -> np.ndarray:
    """Give dry vertices within `cells` steps of water the highest neighbouring level, so the
    surface runs under the shore instead of stopping at the edge of the bed."""
    out = level.copy()
    h, w = out.shape
    for _ in range(cells):
        finite = np.isfinite(out)
        padded = np.pad(np.where(finite, out, np.nan), 1, constant_values=np.nan)
        best = np.full(out.shape, np.nan, out.dtype)
        for dz in (0, 1, 2):
            for dx in (0, 1, 2):
                np.fmax(best, padded[dz:dz + h, dx:dx + w], out=best)  # fmax skips NaN
        fill = ~finite & ~np.isnan(best)
        out[fill] = best[fill]
    return out
