"""Solid planes as a boundary volume map for the cubic spline kernel (dfsph).

A wall (box face, or the terrain's tangent plane under a particle) is the half-space
beyond a plane at distance y < h. Its contribution to a particle depends on y alone, as
in a density map (Koschier & Bender 2017) of a plane:

* ``B(y)``, the density ratio the wall adds, and
* ``P(y) = -dB/dy``, so that the wall's share of ``sum_j V_j grad W_ij`` is ``-P(y) n``
  with n the normal into the fluid.

B is the kernel sum of a lattice of spacing dx continuing the fluid's lattice beyond the
plane (layers at y + dx/2, y + 3 dx/2, ...; V_j the fluid's volume), not the continuum
integral: with h = 2 dx the integral is 3.8 % too large next to a wall (the midpoint rule
across the layers is coarse), and an incompressible solver turns any such excess into a
kick. Where two perpendicular box faces are both within h, the region beyond both would
count twice; ``Q(y1, y2)`` (the lattice beyond both) is subtracted, with its gradient.
"""

from __future__ import annotations

import math

import numpy as np

from engine.sph.params import cubic_w

__all__ = ["wall_table", "edge_table", "wall_terms", "edge_terms", "WALL_SAMPLES",
           "EDGE_SAMPLES"]

WALL_SAMPLES = 256  # table intervals over [0, h]
EDGE_SAMPLES = 32  # table intervals per axis over [0, h]^2


def _layers(dx: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Offsets of the ghost layers (k + 1/2) dx and the in-plane lattice coordinates."""
    n = int(math.ceil(h / dx)) + 1
    return (np.arange(n) + 0.5) * dx, np.arange(-n, n + 1) * dx


def wall_terms(dx: float, h: float, volume: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """B(y) and P(y) (float64) at distances y, clamped to [0, h]."""
    ys = np.linspace(0.0, h, 4 * WALL_SAMPLES + 1)
    k, a = _layers(dx, h)
    d = ys[:, None, None, None] + k[None, :, None, None]
    r = np.sqrt(d**2 + a[None, None, :, None] ** 2 + a[None, None, None, :] ** 2)
    b = volume * cubic_w(r, h).sum(axis=(1, 2, 3))
    p = -np.gradient(b, ys)
    yy = np.clip(np.asarray(y, np.float64), 0.0, h)
    return np.interp(yy, ys, b), np.interp(yy, ys, p)


def _edge_grid(dx: float, h: float, volume: float, m: int) -> tuple[np.ndarray, np.ndarray]:
    ys = np.linspace(0.0, h, m + 1)
    k, a = _layers(dx, h)
    d1 = ys[:, None, None, None, None] + k[None, None, :, None, None]
    d2 = ys[None, :, None, None, None] + k[None, None, None, :, None]
    r = np.sqrt(d1**2 + d2**2 + a[None, None, None, None, :] ** 2)
    q = volume * cubic_w(r, h).sum(axis=(2, 3, 4))
    return ys, q


def edge_terms(dx: float, h: float, volume: float, y1: np.ndarray,
               y2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Q(y1, y2) and its partial derivatives, bilinear in the kernels' table."""
    t = edge_table(dx, h, volume).astype(np.float64)
    m = EDGE_SAMPLES
    u = np.clip(np.asarray(y1, np.float64), 0.0, h) * (m / h)
    v = np.clip(np.asarray(y2, np.float64), 0.0, h) * (m / h)
    i = np.minimum(u.astype(np.int64), m - 1)
    j = np.minimum(v.astype(np.int64), m - 1)
    fu, fv = u - i, v - j

    def bil(c: int, a: np.ndarray, b: np.ndarray, fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
        return ((t[a, b, c] * (1 - fb) + t[a, b + 1, c] * fb) * (1 - fa)
                + (t[a + 1, b, c] * (1 - fb) + t[a + 1, b + 1, c] * fb) * fa)

    return bil(0, i, j, fu, fv), bil(1, i, j, fu, fv), bil(1, j, i, fv, fu)


def wall_table(dx: float, h: float, volume: float) -> np.ndarray:
    """Float32 table (WALL_SAMPLES + 1, 2) of (B, P) at y = k h / WALL_SAMPLES."""
    b, p = wall_terms(dx, h, volume, np.linspace(0.0, h, WALL_SAMPLES + 1))
    return np.column_stack([b, p]).astype(np.float32)


def edge_table(dx: float, h: float, volume: float) -> np.ndarray:
    """Float32 table (m + 1, m + 1, 2), m = EDGE_SAMPLES: Q(y1, y2) and dQ/dy1."""
    ys, q = _edge_grid(dx, h, volume, EDGE_SAMPLES)
    dq = np.gradient(q, ys, axis=0)
    return np.stack([q, dq], axis=-1).astype(np.float32)
