"""Vectorized OBJ reader: splits the bytes by statement type and parses number blocks at once.

It returns None whenever a line is not in the plain form it understands (indented
geometry, malformed numbers, mixed face formats); the caller then uses the
line-by-line reader, which also produces the exact error message.
"""

from __future__ import annotations

import numpy as np

from .obj_ir import GEOMETRY, FaceBlock, ObjIR

__all__ = ["parse_fast"]

_SP, _NL, _CR, _BS, _HASH, _SLASH = 32, 10, 13, 92, 35, 47
# corner format codes -> (ints per corner, has vt, has vn)
_FORMATS = {0: (1, False, False), 1: (2, True, False), 2: (3, True, True), 3: (2, False, True)}


def _prepare(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Normalize bytes in place (BOM, CR, tabs, continuations, comments); return (bytes, joins)."""
    a = np.frombuffer(data, np.uint8).copy()
    if data.startswith(b"\xef\xbb\xbf"):
        a[:3] = _SP
    joins = np.empty(0, np.int64)
    bs = np.flatnonzero(a == _BS)
    if bs.size:
        pad = np.concatenate([a, np.zeros(2, np.uint8)])
        m1 = pad[bs + 1] == _NL
        m2 = (pad[bs + 1] == _CR) & (pad[bs + 2] == _NL)
        joins = np.sort(np.concatenate([bs[m1] + 1, bs[m2] + 2]))
        a[bs[m1 | m2]] = _SP
        a[joins] = _SP
    cr = a == _CR
    if cr.any():
        a[cr] = _SP if (a == _NL).any() else _NL
    a[(a == 9) | (a == 11) | (a == 12)] = _SP
    hashes = np.flatnonzero(a == _HASH)
    if hashes.size:
        nl = np.flatnonzero(a == _NL)
        line = np.searchsorted(nl, hashes)
        _, first = np.unique(line, return_index=True)
        start = hashes[first]
        stop = np.append(nl, a.size)[line[first]]
        d = np.zeros(a.size + 1, np.int32)
        d[start] += 1
        d[stop] -= 1
        a[np.cumsum(d[:-1]) > 0] = _SP
    return a, joins


def _tokens(sub: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Token-start mask of `sub` and the number of tokens of each line starting at `offsets`."""
    word = (sub != _SP) & (sub != _NL)
    start = word.copy()
    start[1:] &= ~word[:-1]
    return start, np.add.reduceat(start, offsets, dtype=np.int64)


def _numbers(sub: np.ndarray, dtype: type) -> np.ndarray | None:
    try:
        return np.fromstring(sub.tobytes(), dtype=dtype, sep=" ")
    except ValueError:
        return None


def _floats(a: np.ndarray, owner: np.ndarray, lines: np.ndarray, lengths: np.ndarray,
            allowed: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Parse the float lines `lines`; return (values, first value index, count) per line."""
    if lines.size == 0:
        return np.empty(0), np.empty(0, np.int64), np.empty(0, np.int64)
    sub = a[owner]
    offsets = np.concatenate([[0], np.cumsum(lengths[lines] + 1)[:-1]])
    _, count = _tokens(sub, offsets)
    if not np.isin(count, allowed).all():
        return None
    vals = _numbers(sub, np.float64)
    if vals is None or vals.size != int(count.sum()):
        return None
    return vals, np.cumsum(count) - count, count


def parse_fast(data: bytes) -> ObjIR | None:
    """Parse OBJ bytes with array operations, or return None when a line needs the slow reader."""
    a, joins = _prepare(data)
    nl = np.flatnonzero(a == _NL)
    starts = np.concatenate([[0], nl + 1])
    ends = np.append(nl, a.size)
    lengths = ends - starts
    lineno = np.arange(1, starts.size + 1) + np.searchsorted(joins, starts)
    pad = np.concatenate([a, np.full(3, _SP, np.uint8)])
    c0, c1, c2 = pad[starts], pad[starts + 1], pad[starts + 2]
    typ = np.zeros(starts.size, np.uint8)
    is_v = c0 == ord("v")
    typ[is_v & (c1 == _SP)] = 1
    typ[is_v & (c1 == ord("t")) & (c2 == _SP)] = 2
    typ[is_v & (c1 == ord("n")) & (c2 == _SP)] = 3
    typ[(c0 == ord("f")) & (c1 == _SP)] = 4

    directives: list[tuple[int, str, str]] = []
    raw = a.tobytes()
    for i in np.flatnonzero((typ == 0) & (lengths > 0)):
        text = raw[starts[i]:ends[i]].decode("utf-8", errors="replace").strip()
        if not text:
            continue
        parts = text.split(None, 1)
        if parts[0] in GEOMETRY:
            return None
        directives.append((int(lineno[i]), parts[0].lower(), parts[1] if len(parts) > 1 else ""))

    for t, width in ((1, 1), (2, 2), (3, 2), (4, 1)):
        sel = starts[typ == t]
        for j in range(width):
            a[sel + j] = _SP
    owner = np.repeat(typ, lengths + 1)[: a.size]

    lines_v, lines_t, lines_n = (np.flatnonzero(typ == t) for t in (1, 2, 3))
    got = _floats(a, owner == 1, lines_v, lengths, (3, 4))
    if got is None:
        return None
    vals, first, _ = got
    pos = vals[first[:, None] + np.arange(3)] if vals.size else np.empty((0, 3))
    got = _floats(a, owner == 2, lines_t, lengths, (1, 2, 3))
    if got is None:
        return None
    vals, first, count = got
    uv = np.zeros((lines_t.size, 2))
    if vals.size:
        uv[:, 0] = vals[first]
        two = count >= 2
        uv[two, 1] = vals[first[two] + 1]
    got = _floats(a, owner == 3, lines_n, lengths, (3,))
    if got is None:
        return None
    vals, first, _ = got
    nrm = vals[first[:, None] + np.arange(3)] if vals.size else np.empty((0, 3))

    blocks = _faces(a, owner == 4, typ, lengths, lineno)
    if blocks is None:
        return None
    return ObjIR(pos=pos, uv=uv, nrm=nrm, blocks=blocks, directives=directives)


def _faces(a: np.ndarray, owner: np.ndarray, typ: np.ndarray, lengths: np.ndarray,
           lineno: np.ndarray) -> list[FaceBlock] | None:
    """Parse all `f` lines into face blocks grouped by corner count and format."""
    lines = np.flatnonzero(typ == 4)
    if lines.size == 0:
        return []
    sub = a[owner]
    offsets = np.concatenate([[0], np.cumsum(lengths[lines] + 1)[:-1]])
    start, k = _tokens(sub, offsets)
    if (k < 3).any():
        return None
    token = np.cumsum(start, dtype=np.int64) - 1
    ntok = int(k.sum())
    slash = sub == _SLASH
    per_tok = np.bincount(token[slash], minlength=ntok)
    double = np.flatnonzero(slash[:-1] & slash[1:])
    dd_tok = np.bincount(token[double], minlength=ntok)
    tok_off = np.cumsum(k) - k
    smin = np.minimum.reduceat(per_tok, tok_off)
    smax = np.maximum.reduceat(per_tok, tok_off)
    dd = np.add.reduceat(dd_tok, tok_off)
    if (smin != smax).any() or (smax > 2).any():
        return None
    code = np.full(lines.size, -1, np.int64)
    code[smax == 0] = 0
    code[(smax == 1) & (dd == 0)] = 1
    code[(smax == 2) & (dd == 0)] = 2
    code[(smax == 2) & (dd == k)] = 3
    if (code < 0).any():
        return None
    m = np.array([_FORMATS[c][0] for c in range(4)])[code]
    sub[slash] = _SP
    ints = _numbers(sub, np.int64)
    per_line = k * m
    if ints is None or ints.size != int(per_line.sum()) or (ints == 0).any():
        return None
    ioff = np.cumsum(per_line) - per_line
    counts = np.stack([np.cumsum(typ == t) for t in (1, 2, 3)], axis=1)
    before = counts[lines] - 0  # face lines add nothing to v/vt/vn counts
    blocks: list[FaceBlock] = []
    key = code * (int(k.max()) + 1) + k
    for kv in np.unique(key):
        rows = np.flatnonzero(key == kv)
        c, kk = int(code[rows[0]]), int(k[rows[0]])
        width, has_t, has_n = _FORMATS[c]
        idx = ints[ioff[rows, None] + np.arange(kk * width)].reshape(rows.size, kk, width)
        blocks.append(FaceBlock(
            k=kk, v=idx[:, :, 0].copy(),
            t=idx[:, :, 1].copy() if has_t else None,
            n=idx[:, :, width - 1].copy() if has_n else None,
            line=lineno[lines[rows]], before=before[rows],
        ))
    return blocks
