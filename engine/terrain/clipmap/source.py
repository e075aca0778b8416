"""Height sources the clipmap samples: a small protocol and two implementations.

`sample(x0, z0, w, h, step)` returns the terrain at grid points
(x0 + i step, z0 + j step), i < w, j < h (world grid cells, integers): height
float32 (h, w), unit normal float32 (h, w, 3), material id uint8 (h, w).
Outside the world the grid repeats mirrored (like GL_MIRRORED_REPEAT in the
report), so a small world still fills a large view. The world store's
`TerrainView` can sit behind the same protocol with a thin adapter.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from engine.errors import TerraError

__all__ = ["HeightSource", "ArrayHeightSource", "FunctionHeightSource", "ViewHeightSource",
           "mirror_index",
           "slope_materials", "MATERIALS"]

# Material ids as data (the terrain generator's IntEnum uses the same numbers).
MATERIALS = ("sea_bed", "sand", "grass", "earth", "light_rock", "dark_rock", "snow", "river_bed")

Samples = tuple[np.ndarray, np.ndarray, np.ndarray]


class HeightSource(Protocol):
    """What the clipmap needs from terrain data."""

    world_size: int  # vertices per side of the world grid
    spacing: float  # metres between grid points
    origin: tuple[float, float]  # world position (x, z) of grid point (0, 0)
    height_range: tuple[float, float]  # lowest and highest height, metres (for culling)

    def sample(self, x0: int, z0: int, w: int, h: int, step: int) -> Samples:
        """Height, normal and material at a strided window of grid points."""
        ...


def mirror_index(g: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Map grid indices into [0, size) by mirrored repetition; also the sign of the mirror."""
    period = 2 * (size - 1)
    r = np.mod(g, period)
    flipped = r >= size
    return np.where(flipped, period - r, r), np.where(flipped, -1.0, 1.0).astype(np.float32)


def slope_materials(height: np.ndarray, normal: np.ndarray, snow_line: float = 70.0,
                    sea: float = -12.0) -> np.ndarray:
    """Material ids from height and slope: sea bed, sand, grass, earth, rocks, snow."""
    slope = 1.0 - normal[..., 1]
    mat = np.full(height.shape, 2, np.uint8)
    mat[height < 2.0] = 1
    mat[height < sea] = 0
    mat[(slope > 0.12) & (height >= 2.0)] = 3
    mat[slope > 0.25] = 4
    mat[slope > 0.45] = 5
    mat[(height > snow_line) & (slope < 0.35)] = 6
    return mat


def _normals(height: np.ndarray, spacing: float) -> np.ndarray:
    """Unit normals of a height grid (rows = z) by central differences."""
    dz, dx = np.gradient(height.astype(np.float32), spacing)
    n = np.stack([-dx, np.ones_like(dx), -dz], axis=-1)
    return (n / np.linalg.norm(n, axis=-1, keepdims=True)).astype(np.float32)


class ArrayHeightSource:
    """A world held in NumPy arrays: height (S, S), normal (S, S, 3), material (S, S)."""

    def __init__(self, height: np.ndarray, normal: np.ndarray | None = None,
                 material: np.ndarray | None = None, spacing: float = 1.0,
                 origin: tuple[float, float] = (0.0, 0.0)) -> None:
        self.height = np.ascontiguousarray(height, np.float32)
        if self.height.ndim != 2 or self.height.shape[0] != self.height.shape[1]:
            raise TerraError(f"ArrayHeightSource: height must be square, got {self.height.shape}")
        self.spacing = float(spacing)
        self.normal = _normals(self.height, spacing) if normal is None else \
            np.ascontiguousarray(normal, np.float32)
        self.material = slope_materials(self.height, self.normal) if material is None else \
            np.ascontiguousarray(material, np.uint8)
        self.world_size = self.height.shape[0]
        self.origin = (float(origin[0]), float(origin[1]))
        self.height_range = (float(self.height.min()), float(self.height.max()))

    def sample(self, x0: int, z0: int, w: int, h: int, step: int) -> Samples:
        """Height, normal and material at a strided window (mirrored outside the world)."""
        ix, sx = mirror_index(x0 + step * np.arange(w), self.world_size)
        iz, sz = mirror_index(z0 + step * np.arange(h), self.world_size)
        hgt = self.height[np.ix_(iz, ix)]
        nrm = self.normal[np.ix_(iz, ix)].copy()
        nrm[..., 0] *= sx[None, :]
        nrm[..., 2] *= sz[:, None]
        return hgt, nrm, self.material[np.ix_(iz, ix)]

    def height_at(self, x: float, z: float) -> float:
        """Bilinear height at world position (x, z) metres, mirrored outside the world."""
        gx = (x - self.origin[0]) / self.spacing
        gz = (z - self.origin[1]) / self.spacing
        x0, z0 = int(np.floor(gx)), int(np.floor(gz))
        hs = self.sample(x0, z0, 2, 2, 1)[0]
        tx, tz = gx - x0, gz - z0
        top = hs[0, 0] * (1 - tx) + hs[0, 1] * tx
        bottom = hs[1, 0] * (1 - tx) + hs[1, 1] * tx
        return float(top * (1 - tz) + bottom * tz)


class FunctionHeightSource:
    """A world given by a height function of world metres, evaluated on demand (huge worlds)."""

    def __init__(self, fn: Callable[[np.ndarray, np.ndarray], np.ndarray], world_size: int,
                 spacing: float = 1.0, height_range: tuple[float, float] = (-200.0, 200.0),
                 origin: tuple[float, float] = (0.0, 0.0)) -> None:
        self.fn = fn
        self.world_size = int(world_size)
        self.spacing = float(spacing)
        self.origin = (float(origin[0]), float(origin[1]))
        self.height_range = height_range

    def sample(self, x0: int, z0: int, w: int, h: int, step: int) -> Samples:
        """Evaluate the function on the mirrored grid window; normals by central differences."""
        ix, sx = mirror_index(x0 + step * np.arange(w), self.world_size)
        iz, sz = mirror_index(z0 + step * np.arange(h), self.world_size)
        x = (self.origin[0] + ix * self.spacing)[None, :].astype(np.float64)
        z = (self.origin[1] + iz * self.spacing)[:, None].astype(np.float64)
        e = self.spacing
        hgt = np.broadcast_to(self.fn(x, z), (h, w)).astype(np.float32)
        dx = (self.fn(x + e, z) - self.fn(x - e, z)) / (2 * e)
        dz = (self.fn(x, z + e) - self.fn(x, z - e)) / (2 * e)
        n = np.stack(np.broadcast_arrays(-dx * sx[None, :], np.ones((h, w)), -dz * sz[:, None]), -1)
        n = (n / np.linalg.norm(n, axis=-1, keepdims=True)).astype(np.float32)
        return hgt, n, slope_materials(hgt, n)

    def height_at(self, x: float, z: float) -> float:
        """Height at world position (x, z) metres (grid-sampled, mirrored)."""
        gx = int(round((x - self.origin[0]) / self.spacing))
        gz = int(round((z - self.origin[1]) / self.spacing))
        return float(self.sample(gx, gz, 1, 1, 1)[0][0, 0])


class ViewHeightSource:
    """Adapter: anything with `sample_region(x0, z0, w, h, step)` returning arrays with
    `.height`, `.normal`, `.material` (the world store's TerrainView) as a HeightSource."""

    def __init__(self, view: Any, height_range: tuple[float, float] = (-500.0, 2000.0),
                 origin: tuple[float, float] = (0.0, 0.0)) -> None:
        self.view = view
        self.world_size = int(view.size)
        self.spacing = float(view.spacing)
        self.origin = (float(origin[0]), float(origin[1]))
        self.height_range = height_range

    @property
    def revision(self) -> int:
        """Grows whenever the view serves different data (streamed blocks arrived)."""
        return int(self.view.revision)

    def changed_regions(self, since: int) -> list[tuple[int, int, int, int]] | None:
        """Grid-cell rectangles (x0, z0, x1, z1) whose data changed after revision `since`,
        one per changed block; None when the view no longer remembers that far back."""
        blocks = self.view.changes_since(since)
        if blocks is None:
            return None
        n = self.view.block_size
        return [(bx * n, bz * n, (bx + 1) * n, (bz + 1) * n) for bx, bz in blocks]

    def height_at(self, x: float, z: float) -> float:
        """The view's bilinear height at world position (x, z) metres."""
        return float(self.view.height_at(x - self.origin[0], z - self.origin[1]))

    def sample(self, x0: int, z0: int, w: int, h: int, step: int) -> Samples:
        """The view's served data at the strided window (its dummy outside the world)."""
        out = self.view.sample_region(x0, z0, w, h, step)
        return out.height, out.normal, out.material
