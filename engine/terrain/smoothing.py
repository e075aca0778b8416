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


def _taps(h: np.ndarray, size: int, n: int, axis: int) -> np.ndarray:
    """Symmetric binomial filter along `axis` over its valid part (n outputs)."""
    k = [np.float32(w) for w in KERNELS[size]]
    r = size - 1

    def sl(i: int) -> np.ndarray:
        return h[i : i + n] if axis == 0 else h[:, i : i + n]

    out = sl(r // 2) * k[r // 2]
    for i in range(r // 2):  # pair the equal weights: k_i * (h_i + h_{r-i})
        pair = sl(i) + sl(r - i)
        pair *= k[i]
        out += pair
    return out


def gauss_valid(h: np.ndarray, size: int) -> np.ndarray:
    """Gaussian of `h` over its valid part (shape shrinks by size-1 per axis), float32."""
    r = size - 1
    tmp = _taps(h, size, h.shape[1] - r, axis=1)
    return _taps(tmp, size, h.shape[0] - r, axis=0)


def smooth_core(h_pad: np.ndarray, material: np.ndarray, sizes: Mapping[int, int], pad: int) -> np.ndarray:
    """Smooth the centre of `h_pad` (halo `pad` >= 3) where `material` asks for a filter size."""
    rows, cols = material.shape
    centre = h_pad[pad : pad + rows, pad : pad + cols]
    out = centre.copy()
    lut = np.zeros(256, np.uint8)
    for m, s in sizes.items():
        lut[m] = s
    per_vertex = lut[material]
    for size in (3, 7):
        if size not in sizes.values():
            continue
        mask = per_vertex == size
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
