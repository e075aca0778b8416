"""Deterministic vegetation scatter for one terrain chunk (the report's "model map").

Per chunk a generator seeded from (world seed, chunk id) draws candidate points;
each point takes the material of the terrain under it, is kept with that
material's density, and then picks a model by weighted choice where "nothing"
has a weight too. Points in water or on slopes too steep are dropped; the
survivors get a random yaw and scale and sit on the bilinearly interpolated
surface height. Pure NumPy, no ECS and no GPU.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["ScatterRule", "ScatterTable", "Instances", "scatter_chunk", "chunk_seed",
           "bilinear"]


@dataclass(slots=True)
class ScatterRule:
    """What grows on one material: candidates per m², model weights, weight of nothing."""

    density: float
    models: dict[int, float]
    nothing: float = 0.0
    max_slope_deg: float = 30.0


@dataclass(slots=True)
class ScatterTable:
    """Rules per material id, scale range per model id, and what counts as water."""

    rules: dict[int, ScatterRule]
    scale: dict[int, tuple[float, float]] = field(default_factory=dict)
    water_materials: frozenset[int] = frozenset()
    water_level: float | None = None


@dataclass(slots=True)
class Instances:
    """Instance arrays of one chunk: model id, position, yaw (radians), uniform scale."""

    model: np.ndarray  # uint16 [n]
    position: np.ndarray  # float32 [n, 3]
    yaw: np.ndarray  # float32 [n]
    scale: np.ndarray  # float32 [n]

    def __len__(self) -> int:
        return int(self.model.size)


def chunk_seed(seed: int, chunk_id: tuple[int, ...] | int) -> np.random.SeedSequence:
    """The seed sequence of one chunk: the same seed and id always give the same draws."""
    ids = chunk_id if isinstance(chunk_id, tuple) else (chunk_id,)
    words = [int(seed) & 0xFFFFFFFF, (int(seed) >> 32) & 0xFFFFFFFF, 0x5CA77E12]
    words += [int(i) & 0xFFFFFFFF for i in ids]
    return np.random.SeedSequence(words)


def bilinear(grid: np.ndarray, fx: np.ndarray, fz: np.ndarray) -> np.ndarray:
    """Sample `grid` [rows(z), cols(x), ...] at fractional cell coordinates (fx, fz)."""
    rows, cols = grid.shape[:2]
    j = np.clip(np.floor(fx).astype(np.int64), 0, cols - 2)
    i = np.clip(np.floor(fz).astype(np.int64), 0, rows - 2)
    tx = (fx - j).reshape(fx.shape + (1,) * (grid.ndim - 2))
    tz = (fz - i).reshape(fz.shape + (1,) * (grid.ndim - 2))
    top = grid[i, j] * (1 - tx) + grid[i, j + 1] * tx
    bottom = grid[i + 1, j] * (1 - tx) + grid[i + 1, j + 1] * tx
    return top * (1 - tz) + bottom * tz


def scatter_chunk(seed: int, chunk_id: tuple[int, ...] | int, origin: tuple[float, float],
                  spacing: float, height: np.ndarray, normal: np.ndarray,
                  material: np.ndarray, table: ScatterTable) -> Instances:
    """Instances for one chunk whose vertex grid starts at `origin` (x, z).

    `height` [rows, cols] (rows run along z), `normal` [rows, cols, 3] (unit,
    y up), `material` [rows, cols] integer ids. Points fall in the half-open
    chunk area, so neighbouring chunks that share an edge row never overlap.
    """
    rng = np.random.default_rng(chunk_seed(seed, chunk_id))
    rows, cols = height.shape
    width, depth = (cols - 1) * spacing, (rows - 1) * spacing
    ids = sorted(table.rules)
    max_density = max((table.rules[m].density for m in ids), default=0.0)
    empty = Instances(np.empty(0, np.uint16), np.empty((0, 3), np.float32),
                      np.empty(0, np.float32), np.empty(0, np.float32))
    if max_density <= 0 or width <= 0 or depth <= 0:
        return empty
    n = int(rng.poisson(max_density * width * depth))
    fx = rng.random(n) * (cols - 1)
    fz = rng.random(n) * (rows - 1)
    keep_u, pick_u, yaw_u, scale_u = rng.random(n), rng.random(n), rng.random(n), rng.random(n)

    near = material[np.clip(np.rint(fz).astype(np.int64), 0, rows - 1),
                    np.clip(np.rint(fx).astype(np.int64), 0, cols - 1)].astype(np.int64)
    model = np.full(n, -1, np.int64)
    max_slope = np.zeros(n)
    for m in ids:
        rule = table.rules[m]
        here = np.flatnonzero((near == m) & (keep_u < rule.density / max_density))
        if here.size == 0 or not rule.models:
            continue
        names = list(rule.models)
        weights = np.array([rule.models[k] for k in names] + [rule.nothing], float)
        cdf = np.cumsum(weights) / weights.sum()
        choice = np.searchsorted(cdf, pick_u[here], side="right")
        choice = np.minimum(choice, len(names))
        lut = np.array(names + [-1], np.int64)
        model[here] = lut[choice]
        max_slope[here] = rule.max_slope_deg

    i0 = np.clip(np.floor(fz).astype(np.int64), 0, rows - 2)
    j0 = np.clip(np.floor(fx).astype(np.int64), 0, cols - 2)
    if table.water_materials:
        water = np.isin(material, np.array(sorted(table.water_materials)))
        wet = water[i0, j0] | water[i0 + 1, j0] | water[i0, j0 + 1] | water[i0 + 1, j0 + 1]
        model[wet] = -1
    h = bilinear(height.astype(np.float64), fx, fz)
    if table.water_level is not None:
        model[h <= table.water_level] = -1
    ny = bilinear(normal.astype(np.float64), fx, fz)
    ny = ny[:, 1] / np.maximum(np.linalg.norm(ny, axis=1), 1e-12)
    model[ny < np.cos(np.radians(max_slope))] = -1

    sel = np.flatnonzero(model >= 0)
    if sel.size == 0:
        return empty
    chosen = model[sel]
    lo = np.array([table.scale.get(int(m), (1.0, 1.0))[0] for m in chosen])
    hi = np.array([table.scale.get(int(m), (1.0, 1.0))[1] for m in chosen])
    pos = np.stack([origin[0] + fx[sel] * spacing, h[sel], origin[1] + fz[sel] * spacing], 1)
    return Instances(
        model=chosen.astype(np.uint16),
        position=pos.astype(np.float32),
        yaw=(yaw_u[sel] * 2 * np.pi).astype(np.float32),
        scale=(lo + (hi - lo) * scale_u[sel]).astype(np.float32),
    )
