"""Whole-world and tile generation: heights, biomes, materials, smoothing, normals.

Every vertex region is computed from an extended region (halo of HALO vertices, indices
clamped to the world, i.e. edge-replicated) with elementwise NumPy operations, so the
values of a vertex do not depend on which region it was computed in. `generate_world` is
`generate_tile` over the whole world, done in row bands (bounded memory, two threads).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from engine.errors import TerraError

from .biomes import NO_BIOME
from .materials import Material, classify, material_by_name
from .noise import OctaveColumns, prepare_columns
from .normals import edge_inv_dist, normals_core, slope_from_heights
from .plan import Plan, make_plan, raw_band
from .recipe import WorldRecipe
from .smoothing import smooth_core

__all__ = ["HALO", "TerrainArrays", "generate_world", "generate_tile", "TILE_EXACT"]

HALO = 4  # 1 (slope for materials) + 3 (7x7 filter) ... the normals' +1 reuses the filter halo
TILE_EXACT = {"gradient": "exact", "noisemap": "exact", "diamond-square": "global (cached)"}
Progress = Callable[[str, float], None]


@dataclass(slots=True)
class TerrainArrays:
    """Per-vertex terrain data (structure of arrays); index [row, col] = [z, x]."""

    height: np.ndarray  # float32 [h, w], metres
    normal: np.ndarray  # float32 [h, w, 3], unit, y up: normalize(-dh/dx, 1, -dh/dz)
    material: np.ndarray  # uint8 [h, w], Material ids

    @classmethod
    def empty(cls, rows: int, cols: int) -> TerrainArrays:
        """Uninitialised arrays of the given size."""
        return cls(
            np.empty((rows, cols), np.float32),
            np.empty((rows, cols, 3), np.float32),
            np.empty((rows, cols), np.uint8),
        )

    @property
    def nbytes(self) -> int:
        """Bytes held by the three arrays."""
        return self.height.nbytes + self.normal.nbytes + self.material.nbytes


def _smoothing_ids(recipe: WorldRecipe) -> dict[int, int]:
    return {int(material_by_name(k)): v for k, v in recipe.smoothing.items() if v}


def _combine(derived: np.ndarray, bio: np.ndarray, bank: np.ndarray) -> np.ndarray:
    """Height/slope materials overridden by biome marks; banks earth except on bed or sea."""
    out = derived
    sea = derived == Material.SEA_BED
    mark = (bio != NO_BIOME) & (~sea | (bio == Material.LAKE_BED))
    np.copyto(out, bio, where=mark)
    bank_here = bank & (out != Material.SEA_BED) & (out != Material.LAKE_BED) & (out != Material.RIVER_BED)
    out[bank_here] = Material.EARTH
    return out


def _region(
    plan: Plan,
    z0: int,
    z1: int,
    x0: int,
    x1: int,
    out: TerrainArrays,
    oz: int,
    ox: int,
    columns: list[OctaveColumns] | None,
    times: dict[str, float],
) -> None:
    """Generate world rows z0:z1, columns x0:x1 into `out` at offset (oz, ox)."""
    r = plan.recipe
    n = r.size
    t0 = time.perf_counter()
    zs = np.clip(np.arange(z0 - HALO, z1 + HALO), 0, n - 1)
    xs = np.clip(np.arange(x0 - HALO, x1 + HALO), 0, n - 1)
    band = raw_band(plan, zs, xs, columns)
    t1 = time.perf_counter()
    h = band.h
    slope = slope_from_heights(
        h, edge_inv_dist(zs[1:-1], n, r.spacing), edge_inv_dist(xs[1:-1], n, r.spacing)
    )
    derived = classify(h[1:-1, 1:-1], slope, r.sea_level, r.height_scale)
    mat = _combine(derived, band.bio[1:-1, 1:-1], band.bank[1:-1, 1:-1])
    t2 = time.perf_counter()
    sh = smooth_core(h, mat[2:-2, 2:-2], _smoothing_ids(r), 3)  # region + 1
    if z0 == 0:
        sh[0] = sh[1]
    if z1 == n:
        sh[-1] = sh[-2]
    if x0 == 0:
        sh[:, 0] = sh[:, 1]
    if x1 == n:
        sh[:, -1] = sh[:, -2]
    t3 = time.perf_counter()
    rows, cols = z1 - z0, x1 - x0
    normals_core(
        sh,
        edge_inv_dist(zs[HALO:-HALO], n, r.spacing),
        edge_inv_dist(xs[HALO:-HALO], n, r.spacing),
        out=out.normal[oz : oz + rows, ox : ox + cols],
    )
    out.height[oz : oz + rows, ox : ox + cols] = sh[1:-1, 1:-1]
    out.material[oz : oz + rows, ox : ox + cols] = mat[3:-3, 3:-3]
    t4 = time.perf_counter()
    for k, dt in (
        ("height", t1 - t0),
        ("materials", t2 - t1),
        ("smooth", t3 - t2),
        ("normals", t4 - t3),
    ):
        times[k] = times.get(k, 0.0) + dt


def _columns(plan: Plan, x0: int, x1: int, z0: int, z1: int) -> list[OctaveColumns] | None:
    """Gradient-noise column tables for the extended columns of x0:x1 and rows of z0:z1."""
    r = plan.recipe
    if r.method != "gradient":
        return None
    xs = np.clip(np.arange(x0 - HALO, x1 + HALO), 0, r.size - 1) * r.spacing
    zlo = max(0, z0 - HALO) * r.spacing
    zhi = min(r.size - 1, z1 - 1 + HALO) * r.spacing
    return [prepare_columns(o, xs.astype(np.float64), zlo, zhi) for o in plan.octaves]


def generate_tile(
    recipe: WorldRecipe, x0: int, z0: int, w: int, h: int, timings: dict[str, float] | None = None
) -> TerrainArrays:
    """Exactly the region [z0:z0+h, x0:x0+w] of the world, bit-identical to generate_world's.

    Gradient and noise-map recipes are computed locally (plus a small halo); the
    diamond-square method is global: its whole height map is made once per recipe and cached.
    """
    n = recipe.size
    if w <= 0 or h <= 0 or x0 < 0 or z0 < 0 or x0 + w > n or z0 + h > n:
        raise TerraError(f"tile x0={x0} z0={z0} w={w} h={h} is not inside the {n}x{n} world")
    times = timings if timings is not None else {}
    t = time.perf_counter()
    plan = make_plan(recipe)
    cols = _columns(plan, x0, x0 + w, z0, z0 + h)
    times["plan"] = times.get("plan", 0.0) + time.perf_counter() - t
    out = TerrainArrays.empty(h, w)
    _region(plan, z0, z0 + h, x0, x0 + w, out, 0, 0, cols, times)
    return out


def generate_world(
    recipe: WorldRecipe,
    progress: Progress | None = None,
    *,
    band_rows: int = 64,
    chunk_cols: int = 4608,
    workers: int | None = None,
    timings: dict[str, float] | None = None,
) -> TerrainArrays:
    """The whole world, generated in blocks of `band_rows` rows by at most `chunk_cols`
    columns (wide worlds are split into equal chunks to stay in cache); `progress(stage,
    fraction)` after each block.

    `timings` (if given) receives seconds per stage; block stages are summed over workers.
    """
    recipe.validate()
    n = recipe.size
    times = timings if timings is not None else {}
    t = time.perf_counter()
    if progress:
        progress("plan", 0.0)
    plan = make_plan(recipe)
    cols = _columns(plan, 0, n, 0, n)
    times["plan"] = times.get("plan", 0.0) + time.perf_counter() - t
    out = TerrainArrays.empty(n, n)
    nchunks = -(-n // chunk_cols)
    width = -(-n // nchunks)  # equal chunks: 8193 -> 2 x 4097, never a sliver
    starts = [(z0, x0) for z0 in range(0, n, band_rows) for x0 in range(0, n, width)]
    nworkers = workers or min(2, os.cpu_count() or 1)
    band_times: list[dict[str, float]] = [{} for _ in starts]

    def job(i: int) -> None:
        z0, x0 = starts[i]
        z1, x1 = min(n, z0 + band_rows), min(n, x0 + width)
        sub = None if cols is None else [c.columns(x0, x1 + 2 * HALO) for c in cols]
        _region(plan, z0, z1, x0, x1, out, z0, x0, sub, band_times[i])

    done = 0
    if nworkers <= 1:
        for i in range(len(starts)):
            job(i)
            done += 1
            if progress:
                progress("terrain", done / len(starts))
    else:
        with ThreadPoolExecutor(nworkers) as pool:
            for _ in pool.map(job, range(len(starts))):
                done += 1
                if progress:
                    progress("terrain", done / len(starts))
    for bt in band_times:
        for k, v in bt.items():
            times[k] = times.get(k, 0.0) + v
    return out
