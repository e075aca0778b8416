"""View-frustum culling of clipmap patches by their world-space bounding boxes."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["frustum_planes", "boxes_visible", "matrix_to_numpy"]


def matrix_to_numpy(m: Any) -> np.ndarray:
    """A glm mat4 (column-major) as a row-major (4, 4) NumPy array, M @ v."""
    return np.array([[float(m[c][r]) for c in range(4)] for r in range(4)], np.float64)


def frustum_planes(view_proj: Any) -> np.ndarray:
    """The six planes (a, b, c, d) of a view-projection matrix; inside means ax+by+cz+d >= 0."""
    m = view_proj if isinstance(view_proj, np.ndarray) else matrix_to_numpy(view_proj)
    r0, r1, r2, r3 = m
    return np.stack([r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 + r2, r3 - r2])


def boxes_visible(planes: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """For boxes (B, 3) lo..hi, True where a box is not entirely outside one plane."""
    normals, d = planes[:, :3], planes[:, 3]
    # the corner furthest along each plane's normal
    p = np.where(normals[None, :, :] >= 0, hi[:, None, :], lo[:, None, :])
    dist = np.einsum("bpk,pk->bp", p, normals) + d[None, :]
    return np.all(dist >= 0, axis=1)
