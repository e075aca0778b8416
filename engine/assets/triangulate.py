"""Polygon triangulation: a vectorized fan for convex polygons, ear clipping for concave ones.

Ear clipping runs in lockstep over all concave faces of one corner count: each face's
ears are found once (O(k^2)), and clipping an ear re-tests only its two neighbours
against the remaining corners (O(k) each), so a face costs O(k^2) in its corner
count k, done as numpy work over every face at once. Concave faces of more than
`MAX_EAR_CLIP` corners keep the fan (drawn with some overlap, but in bounded time)
and are reported: such faces come from broken exporters, not modelled geometry.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["newell_normals", "triangulate", "triangulate_faces", "ear_clip", "ear_clip_batch",
           "MAX_EAR_CLIP"]

MAX_EAR_CLIP = 256
_CHUNK = 1 << 20  # corner-pair tests per numpy pass (bounds the temporary arrays)
# Full re-tests of a face that has no ear flagged: past these, only degenerate (collinear)
# corners are cut, so a face that keeps running out of ears stays O(k^2).
_MAX_RETESTS = 8


def newell_normals(p: np.ndarray) -> np.ndarray:
    """Newell normal (twice the area vector) of each polygon, p float [F, k, 3]."""
    q = np.roll(p, -1, axis=1)
    return np.cross(p, q).sum(axis=1)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of (a - o) x (b - o) over the last axis (x, y)."""
    return ((a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1])
            - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0]))


class _Clipper:
    """Lockstep ear clipping state of F polygons of k corners each."""

    def __init__(self, pts: np.ndarray) -> None:
        f, k, _ = pts.shape
        self.pts = pts
        self.nxt = np.broadcast_to((np.arange(k) + 1) % k, (f, k)).copy()
        self.prv = np.broadcast_to((np.arange(k) - 1) % k, (f, k)).copy()
        self.alive = np.ones((f, k), bool)
        self.ear = np.zeros((f, k), bool)

    def test(self, rows: np.ndarray, corners: np.ndarray) -> np.ndarray:
        """Whether each corner (rows[i], corners[i]) is an ear now."""
        out = np.empty(len(rows), bool)
        step = max(1, _CHUNK // self.pts.shape[1])
        for s in range(0, len(rows), step):
            r, c = rows[s:s + step], corners[s:s + step]
            ip, inx = self.prv[r, c], self.nxt[r, c]
            a, b, d = self.pts[r, ip], self.pts[r, c], self.pts[r, inx]
            convex = _cross(a, b, d) > 0.0
            p = self.pts[r]  # [m, k, 2]
            a3, b3, d3 = a[:, None], b[:, None], d[:, None]
            inside = (_cross(a3, b3, p) >= 0) & (_cross(b3, d3, p) >= 0) & (_cross(d3, a3, p) >= 0)
            inside &= self.alive[r]
            m = np.arange(len(r))
            inside[m, ip] = inside[m, c] = inside[m, inx] = False
            out[s:s + step] = convex & ~inside.any(axis=1)
        return out

    def retest_rows(self, rows: np.ndarray) -> None:
        """Test every live corner of `rows` afresh."""
        k = self.pts.shape[1]
        r = np.repeat(rows, k)
        c = np.tile(np.arange(k), len(rows))
        self.ear[rows] = self.test(r, c).reshape(len(rows), k) & self.alive[rows]

    def clip(self, rows: np.ndarray, corners: np.ndarray) -> np.ndarray:
        """Cut corner c off each row; returns the triangles [m, 3] (prev, c, next)."""
        ip, inx = self.prv[rows, corners], self.nxt[rows, corners]
        tris = np.stack([ip, corners, inx], axis=1)
        self.alive[rows, corners] = False
        self.ear[rows, corners] = False
        self.nxt[rows, ip] = inx
        self.prv[rows, inx] = ip
        r2 = np.concatenate([rows, rows])
        c2 = np.concatenate([ip, inx])
        self.ear[r2, c2] = self.test(r2, c2)
        return tris


def ear_clip_batch(pts: np.ndarray, progress: Callable[[float], None] | None = None,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Ear-clip F counter-clockwise simple 2D polygons pts [F, k, 2] in lockstep.

    Returns (triangles int64 [F, k-2, 3], ok bool [F]); a polygon with no ear left
    (not simple, or numerically degenerate) has ok False and its rows undefined.
    `progress(fraction done)` is called every few clipping steps.
    """
    f, k, _ = pts.shape
    tris = np.zeros((f, k - 2, 3), np.int64)
    ok = np.ones(f, bool)
    if f == 0:
        return tris, ok
    st = _Clipper(np.asarray(pts, np.float64))
    st.retest_rows(np.arange(f))
    retests = np.zeros(f, np.int64)
    for step in range(k - 3):
        rows = np.flatnonzero(ok)
        if rows.size == 0:
            break
        cand = st.ear[rows]
        stuck = rows[~cand.any(axis=1)]
        if stuck.size:  # clipping can create ears away from the cut: look again, a few
            again = stuck[retests[stuck] < _MAX_RETESTS]  # times (each costs O(k^2))
            retests[again] += 1
            st.retest_rows(again)
            cand = st.ear[rows]
            still = ~cand.any(axis=1)
            for i in np.flatnonzero(still):  # only degenerate corners left: cut a collinear one
                r = rows[i]
                c = np.flatnonzero(st.alive[r])
                flat = np.abs(_cross(st.pts[r, st.prv[r, c]], st.pts[r, c],
                                     st.pts[r, st.nxt[r, c]])) < 1e-12
                if flat.any():
                    cand[i, c[np.argmax(flat)]] = True
                else:
                    ok[r] = False
            keep = ok[rows]
            rows, cand = rows[keep], cand[keep]
            if rows.size == 0:
                break
        tris[rows, step] = st.clip(rows, np.argmax(cand, axis=1))
        if progress is not None and step % 16 == 15:
            progress((step + 1) / (k - 2))
    rows = np.flatnonzero(ok)
    last = np.argmax(st.alive[rows], axis=1)
    tris[rows, k - 3] = np.stack([st.prv[rows, last], last, st.nxt[rows, last]], axis=1)
    return tris, ok


def ear_clip(pts: np.ndarray) -> list[tuple[int, int, int]] | None:
    """Triangulate one counter-clockwise simple 2D polygon; None when no ear is found."""
    tris, ok = ear_clip_batch(np.asarray(pts, np.float64)[None])
    if not ok[0]:
        return None
    return [(int(a), int(b), int(c)) for a, b, c in tris[0]]


def _project(p: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """2D coordinates of polygons p [F, k, 3] in their planes, counter-clockwise about `normal`."""
    axis = np.argmax(np.abs(normal), axis=1)
    uv = np.array([(1, 2), (2, 0), (0, 1)])[axis]  # [F, 2]
    flip = normal[np.arange(len(p)), axis] < 0
    uv[flip] = uv[flip][:, ::-1]
    return np.take_along_axis(p, uv[:, None, :], axis=2)


def triangulate_faces(p: np.ndarray, progress: Callable[[float], None] | None = None,
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate polygons p [F, k, 3]: (local corner indices int64 [F, k-2, 3], fanned).

    `fanned` holds the face numbers of concave faces left as a fan: larger than
    `MAX_EAR_CLIP` corners, or with no ear to clip (not simple). `progress` is told
    the fraction of the ear clipping done, if any is needed.
    """
    f, k, _ = p.shape
    fan = np.stack([np.zeros(k - 2, np.int64), np.arange(1, k - 1), np.arange(2, k)], axis=1)
    out = np.broadcast_to(fan, (f, k - 2, 3)).copy()
    none = np.empty(0, np.int64)
    if k == 3 or f == 0:
        return out, none
    normal = newell_normals(p)
    edge = np.roll(p, -1, axis=1) - p
    turn = np.einsum("fkc,fc->fk", np.cross(np.roll(edge, 1, axis=1), edge), normal)
    scale = np.einsum("fc,fc->f", normal, normal)[:, None]
    concave = np.flatnonzero((turn < -1e-9 * scale).any(axis=1))
    if k > MAX_EAR_CLIP or concave.size == 0:
        return out, concave
    tris, ok = ear_clip_batch(_project(p[concave], normal[concave]), progress)
    out[concave[ok]] = tris[ok]
    return out, concave[~ok]


def triangulate(p: np.ndarray) -> np.ndarray:
    """Local corner indices int64 [F, k-2, 3] triangulating each polygon of p [F, k, 3]."""
    return triangulate_faces(p)[0]
