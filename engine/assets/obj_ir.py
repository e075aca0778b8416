"""The intermediate form both OBJ readers produce: raw arrays and face blocks."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["FaceBlock", "ObjIR", "GEOMETRY"]

GEOMETRY = ("v", "vt", "vn", "f")


@dataclass(slots=True)
class FaceBlock:
    """Faces with `k` corners in one corner format; indices as written (1-based or negative)."""

    k: int
    v: np.ndarray  # int64 [F, k]
    t: np.ndarray | None  # int64 [F, k] or None
    n: np.ndarray | None  # int64 [F, k] or None
    line: np.ndarray  # int64 [F], 1-based source line of each face
    before: np.ndarray  # int64 [F, 3], how many v, vt, vn precede each face


@dataclass(slots=True)
class ObjIR:
    """Parsed OBJ content before triangulation and de-duplication."""

    pos: np.ndarray  # float64 [NV, 3]
    uv: np.ndarray  # float64 [NT, 2]
    nrm: np.ndarray  # float64 [NN, 3]
    blocks: list[FaceBlock] = field(default_factory=list)
    directives: list[tuple[int, str, str]] = field(default_factory=list)  # (line, keyword, rest)
