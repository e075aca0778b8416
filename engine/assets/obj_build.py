"""From parsed OBJ arrays to drawable parts: index checks, triangulation, normals, dedup."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .model import Material, ModelPart, ObjError
from .obj_ir import ObjIR
from .text import Warnings
from .triangulate import MAX_EAR_CLIP, triangulate_faces

__all__ = ["Triangles", "collect_triangles", "build_parts"]


class Triangles:
    """All triangles of a file: corner indices (0-based, -1 = absent) and source line."""

    def __init__(self, v: np.ndarray, t: np.ndarray, n: np.ndarray, line: np.ndarray) -> None:
        self.v, self.t, self.n, self.line = v, t, n, line


def _resolve(raw: np.ndarray, before: np.ndarray, total: int, what: str, label: str,
             line: np.ndarray) -> np.ndarray:
    """Turn 1-based / negative indices into 0-based ones; raise naming the first bad line."""
    if raw.size and raw.min() > 0 and raw.max() <= total:
        return raw - 1
    idx = np.where(raw > 0, raw - 1, before[:, None] + raw)
    bad = (idx < 0) | (idx >= total) | (raw == 0)
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        r = rows[np.argmin(line[rows])]
        c = int(np.flatnonzero(bad[r])[0])
        raise ObjError(f"{label}:{int(line[r])}: {what} index {int(raw[r, c])} out of range "
                       f"({total} defined)")
    return idx


def collect_triangles(ir: ObjIR, label: str, warnings: Warnings | None = None,
                      progress: Callable[[int, int], None] | None = None) -> Triangles:
    """Check every index of `ir` and triangulate all faces, in file order.

    Concave faces kept as a fan (over `MAX_EAR_CLIP` corners, or not simple) are
    added to `warnings` naming their line. `progress(faces done, faces in all)` is
    called after each block of faces.
    """
    vs, ts, ns, lines = [], [], [], []
    errors: list[tuple[int, ObjError]] = []
    resolved = []
    for b in ir.blocks:
        try:
            v = _resolve(b.v, b.before[:, 0], len(ir.pos), "vertex", label, b.line)
            t = (_resolve(b.t, b.before[:, 1], len(ir.uv), "texture coordinate", label, b.line)
                 if b.t is not None else np.full_like(v, -1))
            n = (_resolve(b.n, b.before[:, 2], len(ir.nrm), "normal", label, b.line)
                 if b.n is not None else np.full_like(v, -1))
        except ObjError as exc:  # report the first bad line of the file, whatever its block
            errors.append((int(str(exc).split(":")[1]), exc))
            continue
        resolved.append((b, v, t, n))
    if errors:
        raise min(errors, key=lambda e: e[0])[1]
    total, done = sum(len(b.line) for b, *_ in resolved), 0
    for b, v, t, n in resolved:
        if b.k == 3:
            vs.append(v)
            ts.append(t)
            ns.append(n)
        else:
            step = None
            if progress is not None:
                def step(frac: float, done: int = done, faces: int = len(b.line)) -> None:
                    progress(done + int(frac * faces), total)
            local, fanned = triangulate_faces(ir.pos[v], step)  # [F, k-2, 3]
            if warnings is not None:
                _warn_fanned(warnings, label, b.line[fanned], b.k)
            rows = np.arange(v.shape[0])[:, None, None]
            vs.append(v[rows, local].reshape(-1, 3))
            ts.append(t[rows, local].reshape(-1, 3))
            ns.append(n[rows, local].reshape(-1, 3))
        lines.append(np.repeat(b.line, b.k - 2))
        done += len(b.line)
        if progress is not None:
            progress(done, total)
    if not vs:
        e = np.empty((0, 3), np.int64)
        return Triangles(e, e, e, np.empty(0, np.int64))
    line = np.concatenate(lines)
    if len(vs) == 1:
        return Triangles(vs[0], ts[0], ns[0], line)
    order = np.argsort(line, kind="stable")
    return Triangles(np.concatenate(vs)[order], np.concatenate(ts)[order],
                     np.concatenate(ns)[order], line[order])


def _warn_fanned(warnings: Warnings, label: str, lines: np.ndarray, k: int) -> None:
    if k > MAX_EAR_CLIP:
        why, kind = (f"concave face of {k} corners kept as a fan (ear clipping stops at "
                     f"{MAX_EAR_CLIP} corners); it may overlap itself", "fan-large")
    else:
        why, kind = "face is not a simple polygon; kept as a fan", "fan-not-simple"
    for line in np.sort(lines):
        warnings.add(f"{label}:{int(line)}", why, kind=kind)


def _unit(x: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(x, axis=-1, keepdims=True)
    out = np.zeros_like(x)
    np.divide(x, length, out=out, where=length > 1e-30)
    return out


def _accumulate(index: np.ndarray, values: np.ndarray, size: int) -> np.ndarray:
    """Sum rows of `values` [m, c] into `size` bins by `index` (fast bincount per column)."""
    return np.stack([np.bincount(index, values[:, c], minlength=size)
                     for c in range(values.shape[1])], axis=1)


def _generated_normals(pos: np.ndarray, tri: Triangles, smooth: np.ndarray,
                       n_given: int) -> tuple[np.ndarray, np.ndarray]:
    """Normals for corners without `vn`: shared per (vertex, smoothing group), flat when s is off.

    Returns (extra normals, corner normal indices [T, 3] into given + extra).
    """
    n = tri.n.copy()
    missing = n < 0
    if not missing.any():
        return np.empty((0, 3)), n
    p = pos[tri.v]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # area weighted
    s = np.broadcast_to(smooth[:, None], n.shape)
    nv = max(len(pos), 1)
    # flat corners share a normal with coplanar neighbours: key them by the rounded direction
    q = np.round(_unit(face) * 1e5).astype(np.int64)
    _, dir_id = np.unique(q, axis=0, return_inverse=True)
    dir_id = np.broadcast_to(dir_id.reshape(-1)[:, None], n.shape)
    key = np.where(s > 0, tri.v * (int(smooth.max(initial=0)) + 1) + s, -1 - (dir_id * nv + tri.v))
    uniq, inv = np.unique(key[missing], return_inverse=True)
    rows = np.nonzero(missing)[0]
    acc = _accumulate(inv, face[rows], uniq.size)
    extra = _unit(acc)
    zero = np.linalg.norm(acc, axis=1) < 1e-30
    extra[zero] = (0.0, 1.0, 0.0)
    n[missing] = n_given + inv
    return extra, n


def _tangents(p: np.ndarray, uv: np.ndarray, nrm: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Per-vertex tangent xyz + handedness w from the uv layout (Lengyel's method)."""
    tri = idx.reshape(-1, 3)
    e1, e2 = p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    d1, d2 = uv[tri[:, 1]] - uv[tri[:, 0]], uv[tri[:, 2]] - uv[tri[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    r = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0, 1, det), 0.0)[:, None]
    sdir = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r
    tdir = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r
    flat = idx.reshape(-1)
    tan = _accumulate(flat, np.repeat(sdir, 3, axis=0), len(p))
    bit = _accumulate(flat, np.repeat(tdir, 3, axis=0), len(p))
    tan = tan - nrm * np.einsum("ij,ij->i", nrm, tan)[:, None]
    weak = np.linalg.norm(tan, axis=1) < 1e-12
    if weak.any():  # no usable uv: any vector perpendicular to the normal
        helper = np.where(np.abs(nrm[weak, 0:1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        tan[weak] = np.cross(nrm[weak], np.cross(helper, nrm[weak]))
    tan = _unit(tan)
    w = np.where(np.einsum("ij,ij->i", np.cross(nrm, tan), bit) < 0.0, -1.0, 1.0)
    return np.concatenate([tan, w[:, None]], axis=1)


def _dedup_key(v: np.ndarray, t: np.ndarray, n: np.ndarray, nt: int, nn: int) -> np.ndarray:
    """One int64 per (v, vt, vn) corner; two-stage when the product would overflow."""
    if (max(int(v.max(initial=0)), 1) + 1) * (nt + 2) * (nn + 2) < 2**62:
        return (v * (nt + 1) + (t + 1)) * (nn + 1) + (n + 1)
    _, k1 = np.unique(v * (nt + 1) + (t + 1), return_inverse=True)
    return k1.astype(np.int64) * (nn + 1) + (n + 1)


def build_parts(ir: ObjIR, tri: Triangles, material_of: np.ndarray, smooth: np.ndarray,
                materials: list[Material], names: list[str]) -> list[ModelPart]:
    """One part per material index in `material_of` [T]; `names` gives each part's name."""
    extra, nidx = _generated_normals(ir.pos, tri, smooth, len(ir.nrm))
    normals = _unit(np.concatenate([ir.nrm.reshape(-1, 3), extra]))
    uv = np.concatenate([ir.uv.reshape(-1, 2), np.zeros((1, 2))])  # row -1: absent uv
    parts: list[ModelPart] = []
    order = np.argsort(material_of, kind="stable")
    bounds = np.searchsorted(material_of[order], np.arange(len(materials) + 1))
    for m, mat in enumerate(materials):
        rows = order[bounds[m]:bounds[m + 1]]
        if rows.size == 0:
            continue
        v, t, n = tri.v[rows].ravel(), tri.t[rows].ravel(), nidx[rows].ravel()
        key = _dedup_key(v, t, n, len(ir.uv), len(normals))
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        p = ir.pos[v[first]]
        q = uv[t[first]]
        nr = normals[n[first]]
        cols = [p, q, nr]
        indices = inverse.astype(np.uint32)
        if mat.normal_mapped:
            cols.append(_tangents(p, q, nr, indices))
        verts = np.ascontiguousarray(np.concatenate(cols, axis=1), dtype=np.float32)
        parts.append(ModelPart(name=names[m], material=mat, vertices=verts, indices=indices))
    return parts
