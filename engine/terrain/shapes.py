"""Plan-view shape measures of a biome's outline: area, perimeter and the isoperimetric
ratio 4 pi A / P^2 (1 for a circle, smaller for any other shape), from a field sampled on
a grid and the level that bounds the region."""

from __future__ import annotations

import numpy as np

__all__ = ["contour_length", "isoperimetric_ratio"]


def contour_length(f: np.ndarray, level: float, spacing: float) -> float:
    """Length of the level set f = `level` of grid samples `f` (rows x columns, `spacing`
    apart), by marching squares: in each cell the crossings of its four edges, found by
    linear interpolation, joined in pairs (a saddle's two pairs the shorter way)."""
    a = np.asarray(f, np.float64) - level
    c00, c01, c10, c11 = a[:-1, :-1], a[:-1, 1:], a[1:, :-1], a[1:, 1:]

    def cross(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        hit = (p >= 0) != (q >= 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(hit, p / (p - q), np.nan)
        return hit, t

    # crossing points in cell units: top (row 0, x = t), bottom (row 1), left (col 0), right
    ht, tt = cross(c00, c01)
    hb, tb = cross(c10, c11)
    hl, tl = cross(c00, c10)
    hr, tr = cross(c01, c11)
    pts = [(np.zeros_like(tt), tt), (np.ones_like(tb), tb), (tl, np.zeros_like(tl)),
           (tr, np.ones_like(tr))]
    hits = np.stack([ht, hb, hl, hr])
    n = hits.sum(axis=0)

    def dist(i: int, j: int) -> np.ndarray:
        return np.hypot(pts[i][0] - pts[j][0], pts[i][1] - pts[j][1])

    total = 0.0
    two = n == 2
    for i in range(4):
        for j in range(i + 1, 4):
            both = two & hits[i] & hits[j]
            total += float(dist(i, j)[both].sum())
    four = n == 4
    if four.any():
        pair_a = dist(0, 2) + dist(1, 3)  # top-left with bottom-right
        pair_b = dist(0, 3) + dist(1, 2)
        total += float(np.minimum(pair_a, pair_b)[four].sum())
    return total * spacing


def isoperimetric_ratio(f: np.ndarray, level: float, spacing: float) -> tuple[float, float, float]:
    """(4 pi A / P^2, area A, perimeter P) of the region f >= `level` (the grid's border
    must lie outside it)."""
    area = float((np.asarray(f) >= level).sum()) * spacing * spacing
    per = contour_length(f, level, spacing)
    return (4.0 * np.pi * area / (per * per) if per > 0 else 0.0), area, per
