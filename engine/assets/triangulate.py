"""Polygon triangulation: a vectorized fan for convex polygons, ear clipping for concave ones.

Ear clipping costs O(k^3) in the corner count k, so concave polygons of more than
`MAX_EAR_CLIP` corners keep the fan (drawn with some overlap, but in bounded time):
such faces come from broken exporters, not from modelled geometry.
"""

from __future__ import annotations

import numpy as np

__all__ = ["newell_normals", "triangulate", "ear_clip", "MAX_EAR_CLIP"]

MAX_EAR_CLIP = 256


def newell_normals(p: np.ndarray) -> np.ndarray:
    """Newell normal (twice the area vector) of each polygon, p float [F, k, 3]."""
    q = np.roll(p, -1, axis=1)
    return np.cross(p, q).sum(axis=1)


def _cross2(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def ear_clip(pts: np.ndarray) -> list[tuple[int, int, int]] | None:
    """Triangulate one counter-clockwise simple 2D polygon; None when no ear is found."""
    idx = list(range(len(pts)))
    tris: list[tuple[int, int, int]] = []
    guard = 0
    while len(idx) > 3:
        n = len(idx)
        for j in range(n):
            i0, i1, i2 = idx[j - 1], idx[j], idx[(j + 1) % n]
            a, b, c = pts[i0], pts[i1], pts[i2]
            if _cross2(a, b, c) <= 0.0:
                continue  # reflex or degenerate corner
            inside = False
            for other in idx:
                if other in (i0, i1, i2):
                    continue
                p = pts[other]
                if _cross2(a, b, p) >= 0 and _cross2(b, c, p) >= 0 and _cross2(c, a, p) >= 0:
                    inside = True
                    break
            if not inside:
                tris.append((i0, i1, i2))
                del idx[j]
                break
        else:
            guard += 1
            if guard > 1:
                return None
            # only degenerate corners left: drop a collinear one
            for j in range(len(idx)):
                if abs(_cross2(pts[idx[j - 1]], pts[idx[j]], pts[idx[(j + 1) % len(idx)]])) < 1e-12:
                    tris.append((idx[j - 1], idx[j], idx[(j + 1) % len(idx)]))
                    del idx[j]
                    guard = 0
                    break
            else:
                return None
    tris.append((idx[0], idx[1], idx[2]))
    return tris


def _project(p: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """2D coordinates of polygon p [k, 3] in its plane, counter-clockwise about `normal`."""
    axis = int(np.argmax(np.abs(normal)))
    u, v = [(1, 2), (2, 0), (0, 1)][axis]
    pts = p[:, [u, v]]
    if normal[axis] < 0:
        pts = pts[:, ::-1]
    return pts


def triangulate(p: np.ndarray) -> np.ndarray:
    """Local corner indices int64 [F, k-2, 3] triangulating each polygon of p [F, k, 3]."""
    f, k, _ = p.shape
    fan = np.stack([np.zeros(k - 2, np.int64), np.arange(1, k - 1), np.arange(2, k)], axis=1)
    out = np.broadcast_to(fan, (f, k - 2, 3)).copy()
    if k == 3 or f == 0 or k > MAX_EAR_CLIP:
        return out
    normal = newell_normals(p)
    edge = np.roll(p, -1, axis=1) - p
    turn = np.einsum("fkc,fc->fk", np.cross(np.roll(edge, 1, axis=1), edge), normal)
    scale = np.einsum("fc,fc->f", normal, normal)[:, None]
    concave = np.flatnonzero((turn < -1e-9 * scale).any(axis=1))
    for i in concave:
        tris = ear_clip(_project(p[i], normal[i]))
        if tris is not None and len(tris) == k - 2:
            out[i] = np.array(tris, dtype=np.int64)
    return out
