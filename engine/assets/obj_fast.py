"""Vectorized OBJ reader: splits the bytes by statement type and parses number blocks at once.

It returns None whenever a line is not in the plain form it understands (indented
geometry, malformed numbers, mixed face formats); the caller then uses the
line-by-line reader, which also produces the exact error message.
"""

from __future__ import annotations

import numpy as np

from .obj_ir import GEOMETRY, FaceBlock, ObjIR

__all__ = ["parse_fast"]

_SP, _NL, _CR, _BS, _SLASH = 32, 10, 13, 92, 47
# corner format codes -> (ints per corner, has vt, has vn)
_FORMATS = {0: (1, False, False), 1: (2, True, False), 2: (3, True, True), 3: (2, False, True)}
_WHITE = bytes.maketrans(b"\t\v\f", b"   ")
_WHITE_CR = bytes.maketrans(b"\t\v\f\r", b"    ")
_NOSLASH = bytes.maketrans(b"/", b" ")
_MANY_COMMENTS = 20000


def _prepare(data: bytes) -> tuple[bytes, np.ndarray]:
    """Normalize BOM, CR, tabs, continuations and comments; return (bytes, joined newlines)."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = b"   " + data[3:]
    joins = np.empty(0, np.int64)
    if b"\\" in data:
        a = np.frombuffer(data, np.uint8).copy()
        bs = np.flatnonzero(a == _BS)
        pad = np.concatenate([a, np.zeros(2, np.uint8)])
        m1 = pad[bs + 1] == _NL
        m2 = (pad[bs + 1] == _CR) & (pad[bs + 2] == _NL)
        joins = np.sort(np.concatenate([bs[m1] + 1, bs[m2] + 2]))
        a[bs[m1 | m2]] = _SP
        a[joins] = _SP
        data = a.tobytes()
    if b"\r" in data and b"\n" not in data:
        data = data.replace(b"\r", b"\n")
    if any(c in data for c in (b"\t", b"\r", b"\v", b"\f")):
        data = data.translate(_WHITE_CR)
    return data, joins


def _strip_comments(data: bytes, a: np.ndarray) -> None:
    """Blank (in `a`, the writable copy of `data`) everything from a `#` to its line end."""
    i = data.find(b"#")
    seen = 0
    while i >= 0 and seen < _MANY_COMMENTS:
        j = data.find(b"\n", i)
        j = len(data) if j < 0 else j
        a[i:j] = _SP
        i = data.find(b"#", j)
        seen += 1
    if i < 0:
        return
    nl = np.flatnonzero(a == _NL)
    hashes = np.flatnonzero(a == ord("#"))
    line = np.searchsorted(nl, hashes)
    _, first = np.unique(line, return_index=True)
    d = np.zeros(a.size + 1, np.int32)
    d[hashes[first]] += 1
    d[np.append(nl, a.size)[line[first]]] -= 1
    a[np.cumsum(d[:-1]) > 0] = _SP


def _block(a: np.ndarray, starts: np.ndarray, ends: np.ndarray, lines: np.ndarray) -> np.ndarray:
    """The bytes of `lines` (sorted line indices) back to back, each followed by a newline."""
    breaks = np.flatnonzero(np.diff(lines) != 1)
    first = lines[np.concatenate([[0], breaks + 1])]
    last = lines[np.concatenate([breaks, [lines.size - 1]])]
    if first.size == 1:
        return a[starts[first[0]]:ends[last[0]] + 1]
    if first.size < 5000:
        return np.concatenate([a[starts[f]:ends[g] + 1] for f, g in zip(first, last, strict=True)])
    owner = np.zeros(starts.size, bool)
    owner[lines] = True
    return a[np.repeat(owner, ends - starts + 1)[: a.size]]


def _numbers(blk: np.ndarray, dtype: type, table: bytes | None = None) -> np.ndarray | None:
    raw = blk.tobytes()
    if table is not None:
        raw = raw.translate(table)
    try:
        return np.fromstring(raw, dtype=dtype, sep=" ")
    except ValueError:
        return None


def _floats(blk: np.ndarray, offsets: np.ndarray,
            allowed: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Parse a block of float lines; return (values, first value index, count) per line."""
    if offsets.size == 0:
        return np.empty(0), np.empty(0, np.int64), np.empty(0, np.int64)
    word = blk > _SP
    start = np.empty_like(word)
    start[0] = word[0]
    np.greater(word[1:], word[:-1], out=start[1:])
    count = np.diff(np.searchsorted(np.flatnonzero(start), np.append(offsets, blk.size)))
    if not np.isin(count, allowed).all():
        return None
    vals = _numbers(blk, np.float64)
    if vals is None or vals.size != int(count.sum()):
        return None
    return vals, np.cumsum(count) - count, count


def parse_fast(data: bytes) -> ObjIR | None:
    """Parse OBJ bytes with array operations, or return None when a line needs the slow reader."""
    data, joins = _prepare(data)
    a = np.frombuffer(bytearray(data), np.uint8)
    if b"#" in data:
        _strip_comments(data, a)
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
    for i in np.flatnonzero((typ == 0) & (lengths > 0)):
        text = a[starts[i]:ends[i]].tobytes().decode("utf-8", errors="replace").strip()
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

    arrays = []
    for t, allowed in ((1, (3, 4, 6, 7)), (2, (1, 2, 3)), (3, (3,))):
        lines = np.flatnonzero(typ == t)
        offsets = np.concatenate([[0], np.cumsum(lengths[lines] + 1)[:-1]]).astype(np.int64)
        blk = _block(a, starts, ends, lines) if lines.size else np.empty(0, np.uint8)
        got = _floats(blk, offsets[: lines.size], allowed)
        if got is None:
            return None
        arrays.append(got)
    (pv, pf, _), (tv, tf, tc), (nv, nf, _) = arrays
    pos = pv[pf[:, None] + np.arange(3)] if pv.size else np.empty((0, 3))
    uv = np.zeros((tf.size, 2))
    if tv.size:
        uv[:, 0] = tv[tf]
        two = tc >= 2
        uv[two, 1] = tv[tf[two] + 1]
    nrm = nv[nf[:, None] + np.arange(3)] if nv.size else np.empty((0, 3))

    blocks = _faces(a, starts, ends, typ, lineno)
    if blocks is None:
        return None
    return ObjIR(pos=pos, uv=uv, nrm=nrm, blocks=blocks, directives=directives)


def _faces(a: np.ndarray, starts: np.ndarray, ends: np.ndarray, typ: np.ndarray,
           lineno: np.ndarray) -> list[FaceBlock] | None:
    """Parse all `f` lines into face blocks grouped by corner count and format."""
    lines = np.flatnonzero(typ == 4)
    if lines.size == 0:
        return []
    blk = _block(a, starts, ends, lines)
    offsets = np.concatenate([[0], np.cumsum(ends[lines] - starts[lines] + 1)[:-1]])
    # every digit run must be followed by '/', ' ' or the line end, in the pattern of one format;
    # the other valid bytes (space, newline, '/', '-', '+') are all below '0'
    digit = blk > 47
    end = np.empty_like(digit)
    np.greater(digit[:-1], digit[1:], out=end[:-1])
    end[-1] = digit[-1]
    at = np.flatnonzero(end)
    if at.size == 0:
        return None
    nxt = blk[np.minimum(at + 1, blk.size - 1)]
    if at[-1] == blk.size - 1:
        nxt[-1] = _NL
    slash_after = nxt == _SLASH
    if not (slash_after | (nxt == _SP) | (nxt == _NL)).all():
        return None
    n = np.diff(np.searchsorted(at, np.append(offsets, blk.size)))
    if (n < 3).any():
        return None
    noff = np.cumsum(n) - n
    cs = np.concatenate([[0], np.cumsum(slash_after, dtype=np.int64)])
    s = cs[noff + n] - cs[noff]
    k = n - s
    if (k < 3).any():
        return None
    m = n // k
    if (m * k != n).any() or (m > 3).any():
        return None
    if m.min() == m.max():  # each line holds a multiple of m numbers: global index works
        width0 = int(m[0])
        sa = slash_after.reshape(-1, width0)
        if not sa[:, : width0 - 1].all() or sa[:, width0 - 1].any():
            return None
    else:
        mm = np.repeat(m, n)
        j = np.arange(at.size) - np.repeat(noff, n)
        if (slash_after != (j % mm != mm - 1)).any():
            return None
    # every '/' follows a number (or another '/') and is followed by a number (or '/'):
    # "1/ 2" or "/1" would otherwise pass the digit-run check above
    raw = blk.tobytes()
    last = blk.size - 1
    if raw.count(b"/") != int(slash_after.sum()) + raw.count(b"//"):
        return None
    if (blk[np.minimum(at[slash_after] + 2, last)] <= _SP).any():
        return None
    dd = np.zeros(lines.size, np.int64)
    if b"//" in raw:
        double = np.flatnonzero((blk[:-1] == _SLASH) & (blk[1:] == _SLASH))
        if (blk[np.minimum(double + 2, last)] <= _SP).any():
            return None
        dd = np.bincount(np.searchsorted(offsets, double, side="right") - 1, minlength=lines.size)
    code = np.full(lines.size, -1, np.int64)
    code[m == 1] = 0
    code[(m == 2) & (dd == 0)] = 1
    code[(m == 3) & (dd == 0)] = 2
    code[(m == 2) & (dd == k)] = 3
    if (code < 0).any():
        return None
    try:
        ints = np.fromstring(raw.translate(_NOSLASH), dtype=np.int64, sep=" ")
    except ValueError:
        return None
    if ints.size != at.size or (ints == 0).any():
        return None
    counts = np.stack([np.cumsum(typ == t) for t in (1, 2, 3)], axis=1)
    before = counts[lines]  # face lines add nothing to the v/vt/vn counts
    blocks: list[FaceBlock] = []
    key = code * (int(k.max()) + 1) + k
    uniq = np.unique(key)
    for kv in uniq:
        rows = np.flatnonzero(key == kv) if uniq.size > 1 else np.arange(lines.size)
        c, kk = int(code[rows[0]]), int(k[rows[0]])
        width, has_t, has_n = _FORMATS[c]
        idx = ints[noff[rows, None] + np.arange(kk * width)].reshape(rows.size, kk, width)
        blocks.append(FaceBlock(
            k=kk, v=idx[:, :, 0],
            t=idx[:, :, 1] if has_t else None,
            n=idx[:, :, width - 1] if has_n else None,
            line=lineno[lines[rows]], before=before[rows],
        ))
    return blocks
