"""Vertex normals and slopes from a height field by central differences.

Convention (y up): normal = normalize(-dh/dx, 1, -dh/dz), x = column, z = row. At the world
edge the difference is one-sided (h[1] - h[0] over one grid step), so a plane is exact.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "edge_inv_dist",
    "gradients",
    "normals_core",
    "normals_from_heights",
    "slope_from_heights",
]


def edge_inv_dist(idx: np.ndarray, n: int, spacing: float) -> np.ndarray:
    """1 / (distance between the two neighbours) for world indices idx along an axis of n."""
    i = np.asarray(idx, dtype=np.int64)
    d = (np.minimum(i + 1, n - 1) - np.maximum(i - 1, 0)).astype(np.float64)
    d[d == 0] = 1.0
    return (1.0 / (d * spacing)).astype(np.float32)


def gradients(h_pad: np.ndarray, inv_dz: np.ndarray, inv_dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """dh/dx and dh/dz of the centre of `h_pad` (halo 1, edge-replicated beyond the world)."""
    dhdx = h_pad[1:-1, 2:] - h_pad[1:-1, :-2]
    dhdx *= inv_dx[None, :]
    dhdz = h_pad[2:, 1:-1] - h_pad[:-2, 1:-1]
    dhdz *= inv_dz[:, None]
    return dhdx, dhdz


def normals_core(
    h_pad: np.ndarray, inv_dz: np.ndarray, inv_dx: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """Unit normals (rows x cols x 3, float32) of the centre of `h_pad` (halo 1)."""
    dhdx, dhdz = gradients(h_pad, inv_dz, inv_dx)
    inv = dhdx * dhdx
    inv += dhdz * dhdz
    inv += np.float32(1)
    np.sqrt(inv, out=inv)
    np.divide(np.float32(1), inv, out=inv)
    if out is None:
        out = np.empty(dhdx.shape + (3,), np.float32)
    np.multiply(dhdx, inv, out=out[..., 0])
    np.negative(out[..., 0], out=out[..., 0])
    out[..., 1] = inv
    np.multiply(dhdz, inv, out=out[..., 2])
    np.negative(out[..., 2], out=out[..., 2])
    return out


def normals_from_heights(height: np.ndarray, spacing: float = 1.0) -> np.ndarray:
    """Unit normals of a whole height field (one grid step = `spacing` metres)."""
    h = np.asarray(height, np.float32)
    inv_dz = edge_inv_dist(np.arange(h.shape[0]), h.shape[0], spacing)
    inv_dx = edge_inv_dist(np.arange(h.shape[1]), h.shape[1], spacing)
    return normals_core(np.pad(h, 1, mode="edge"), inv_dz, inv_dx)


def slope_from_heights(h_pad: np.ndarray, inv_dz: np.ndarray, inv_dx: np.ndarray) -> np.ndarray:
    """Slope |grad h| (rise over run) of the centre of `h_pad` (halo 1)."""
    dhdx, dhdz = gradients(h_pad, inv_dz, inv_dx)
    dhdx *= dhdx
    dhdz *= dhdz
    dhdx += dhdz
    return np.sqrt(dhdx, out=dhdx)
