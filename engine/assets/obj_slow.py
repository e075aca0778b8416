"""Line-by-line OBJ reader: handles every odd line and names file:line on errors."""

from __future__ import annotations

import math

import numpy as np

from .model import ObjError
from .obj_ir import FaceBlock, ObjIR
from .text import logical_lines

__all__ = ["parse_slow"]

_MAX_INDEX = 2**62  # int64 arrays hold the indices


def _floats(tokens: list[str], where: str) -> list[float]:
    try:
        vals = [float(t) for t in tokens]
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise ObjError(f"{where}: malformed number '{bad[:40]}'") from None
    for t, v in zip(tokens, vals, strict=True):
        if not math.isfinite(v):
            raise ObjError(f"{where}: number '{t[:40]}' is not finite")
    return vals


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _index(token: str, where: str) -> int:
    try:
        value = int(token)
    except ValueError:
        raise ObjError(f"{where}: malformed index '{token}'") from None
    if value == 0:
        raise ObjError(f"{where}: index 0 is not valid (OBJ indices start at 1)")
    if abs(value) > _MAX_INDEX:
        raise ObjError(f"{where}: index {token[:20]} out of range")
    return value


def parse_slow(data: bytes, label: str) -> ObjIR:
    """Parse OBJ bytes statement by statement; raise `ObjError` naming `label:line`."""
    pos: list[list[float]] = []
    uv: list[list[float]] = []
    nrm: list[list[float]] = []
    groups: dict[tuple[int, bool, bool], list[tuple[list[int], list[int], list[int], int,
                                                   tuple[int, int, int]]]] = {}
    directives: list[tuple[int, str, str]] = []
    for line, text in logical_lines(data):
        where = f"{label}:{line}"
        parts = text.split(None, 1)
        kw = parts[0]
        rest = parts[1] if len(parts) > 1 else ""
        if kw == "v":
            vals = _floats(rest.split(), where)
            if len(vals) not in (3, 4, 6, 7):
                raise ObjError(f"{where}: 'v' needs 3 or 4 numbers, got {len(vals)}")
            pos.append(vals[:3])
        elif kw == "vt":
            vals = _floats(rest.split(), where)
            if not 1 <= len(vals) <= 3:
                raise ObjError(f"{where}: 'vt' needs 1 to 3 numbers, got {len(vals)}")
            uv.append([vals[0], vals[1] if len(vals) > 1 else 0.0])
        elif kw == "vn":
            vals = _floats(rest.split(), where)
            if len(vals) != 3:
                raise ObjError(f"{where}: 'vn' needs 3 numbers, got {len(vals)}")
            nrm.append(vals)
        elif kw == "f":
            tokens = rest.split()
            if len(tokens) < 3:
                raise ObjError(f"{where}: a face needs at least 3 vertices, got {len(tokens)}")
            vs: list[int] = []
            ts: list[int] = []
            ns: list[int] = []
            fmt: tuple[bool, bool] | None = None
            for tok in tokens:
                fields = tok.split("/")
                if len(fields) > 3 or not fields[0]:
                    raise ObjError(f"{where}: malformed face vertex '{tok}'")
                has_t = len(fields) > 1 and fields[1] != ""
                has_n = len(fields) > 2
                if has_n and not fields[2]:
                    raise ObjError(f"{where}: malformed face vertex '{tok}'")
                if fmt is None:
                    fmt = (has_t, has_n)
                elif fmt != (has_t, has_n):
                    raise ObjError(f"{where}: face mixes vertex formats ('{tokens[0]}', '{tok}')")
                vs.append(_index(fields[0], where))
                if has_t:
                    ts.append(_index(fields[1], where))
                if has_n:
                    ns.append(_index(fields[2], where))
            assert fmt is not None
            key = (len(tokens), fmt[0], fmt[1])
            groups.setdefault(key, []).append((vs, ts, ns, line, (len(pos), len(uv), len(nrm))))
        else:
            directives.append((line, kw.lower(), rest))
    blocks = []
    for (k, has_t, has_n), faces in groups.items():
        blocks.append(FaceBlock(
            k=k,
            v=np.array([f[0] for f in faces], dtype=np.int64).reshape(-1, k),
            t=np.array([f[1] for f in faces], dtype=np.int64).reshape(-1, k) if has_t else None,
            n=np.array([f[2] for f in faces], dtype=np.int64).reshape(-1, k) if has_n else None,
            line=np.array([f[3] for f in faces], dtype=np.int64),
            before=np.array([f[4] for f in faces], dtype=np.int64).reshape(-1, 3),
        ))
    return ObjIR(
        pos=np.array(pos, dtype=np.float64).reshape(-1, 3),
        uv=np.array(uv, dtype=np.float64).reshape(-1, 2),
        nrm=np.array(nrm, dtype=np.float64).reshape(-1, 3),
        blocks=blocks,
        directives=directives,
    )
