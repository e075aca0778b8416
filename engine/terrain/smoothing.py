"""Gaussian smoothing by material (report 1.1.5): 3x3 and 7x7 filters, separable.

Filters are binomial (1 2 1)/4 and (1 6 15 20 15 6 1)/64 per axis, summed in a fixed order
with elementwise NumPy operations, so a value depends only on its own neighbourhood.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["KERNELS", "gauss_valid", "smooth_by_material", "smooth_core"]

KERNELS: dict[int, tuple[float, ...]] = {
    3: (0.25, 0.5, 0.25),
    7: tuple(w / 64.0 for w in (1, 6, 15, 20, 15, 6, 1)),
}


def gauss_valid(h: np.ndarray, size: int) -> np.ndarray:
    """Gaussian of `h` over its valid part (shape shrinks by size-1 per axis), float32."""
    k = [np.float32(w) for w in KERNELS[size]]
    r = size - 1
    rows, cols = h.shape[0] - r, h.shape[1] - r
    tmp = h[:, 0:cols] * k[0]
    for i in range(1, size):
        tmp += h[:, i : i + cols] * k[i]
    out = tmp[0:rows] * k[0]
    for i in range(1, size):
        out += tmp[i : i + rows] * k[i]
    return out


def smooth_core(h_pad: np.ndarray, material: np.ndarray, sizes: Mapping[int, int], pad: int) -> np.ndarray:
    """Smooth the centre of `h_pad` (halo `pad` >= 3) where `material` asks for a filter size."""
    rows, cols = material.shape
    centre = h_pad[pad : pad + rows, pad : pad + cols]
    out = centre.copy()
    for size in (3, 7):
        mats = [m for m, s in sizes.items() if s == size]
        if not mats:
            continue
        mask = np.isin(material, mats)
        if not mask.any():
            continue
        o = pad - size // 2
        g = gauss_valid(h_pad[o : o + rows + size - 1, o : o + cols + size - 1], size)
        np.copyto(out, g, where=mask)
    return out


def smooth_by_material(height: np.ndarray, material: np.ndarray, sizes: Mapping[int, int]) -> np.ndarray:
    """Smoothed copy of a whole height field: `sizes` maps material id -> 3, 7 (or 0: keep)."""
    h_pad = np.pad(np.asarray(height, np.float32), 3, mode="edge")
    return smooth_core(h_pad, np.asarray(material), sizes, 3)
