"""Block data: the per-vertex arrays of one store block, and the errors about blocks.

A block covers `n x n` vertices (n = the store's block size, a power of two).
Block `(bx, bz)` holds the vertices with `x in [bx*n, bx*n + n)` and
`z in [bz*n, bz*n + n)`. Arrays are indexed `[row, col] = [z, x]`, like
`engine.terrain.TerrainArrays`. Blocks on the world's far edge are padded up to
`n x n` by repeating the last row/column; the padding is never handed out by the
`Terrain` API.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.errors import TerraError

__all__ = [
    "ATTRIBUTES",
    "BlockData",
    "VertexArrays",
    "CorruptBlockError",
    "OutOfWorldError",
    "StoreFormatError",
    "StoreWriteError",
    "filled_block",
    "block_nbytes",
    "value_problem",
    "MAX_ABS_HEIGHT",
    "MATERIAL_COUNT",
]

#: Heights beyond +-100 km are no terrain (Earth's relief spans 20 km): such a block is damage.
MAX_ABS_HEIGHT = 1.0e5
#: Material ids are indices into `engine.terrain.materials.Material` (kept in step by a test).
MATERIAL_COUNT = 9
#: How far a stored normal's length may be from 1 (octahedral decoding gives ~1e-6).
NORMAL_TOLERANCE = 1e-3

#: Vertex attributes and their per-vertex shape/dtype (height, unit normal with y up, material).
ATTRIBUTES: dict[str, tuple[tuple[int, ...], type]] = {
    "height": ((), np.float32),
    "normal": ((3,), np.float32),
    "material": ((), np.uint8),
}


class CorruptBlockError(TerraError):
    """A stored block failed its checksum or could not be decoded; never handed out as data."""

    def __init__(self, path: str, block: tuple[int, int], why: str) -> None:
        super().__init__(f"{path}: block {block}: {why}")
        self.path = path
        self.block = block


class OutOfWorldError(TerraError, IndexError):
    """A vertex or region outside the world was read or written."""


class StoreFormatError(TerraError):
    """A file is not a world store, or its header disagrees with what was asked for."""


class StoreWriteError(TerraError):
    """Writing to a store failed (disk full, I/O error); the message names the real cause."""


@dataclass(slots=True)
class VertexArrays:
    """Per-vertex arrays of a region: `height[h,w]` f32, `normal[h,w,3]` f32, `material[h,w]` u8.

    Field-compatible with `engine.terrain.TerrainArrays` (index `[row, col] = [z, x]`).
    """

    height: np.ndarray
    normal: np.ndarray
    material: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) = (h, w)."""
        return self.height.shape


@dataclass(slots=True)
class BlockData:
    """One block: id `(bx, bz)` and its `n x n` arrays (see the module docstring for layout).

    `height[n,n]` float32, `normal[n,n,3]` float32 (unit, y up), `material[n,n]` uint8.
    `dummy` is True for the shared stand-in block served outside the world.
    """

    bx: int
    bz: int
    height: np.ndarray
    normal: np.ndarray
    material: np.ndarray
    dummy: bool = False

    @property
    def id(self) -> tuple[int, int]:
        """The block id `(bx, bz)`."""
        return (self.bx, self.bz)

    @property
    def size(self) -> int:
        """Vertices per side."""
        return int(self.height.shape[0])

    @property
    def nbytes(self) -> int:
        """Bytes held by the three arrays."""
        return int(self.height.nbytes + self.normal.nbytes + self.material.nbytes)


def block_nbytes(n: int) -> int:
    """Bytes that one decoded `n x n` block holds in memory (17 bytes per vertex)."""
    return n * n * (4 + 12 + 1)


def filled_block(
    bx: int, bz: int, n: int, height: float = 0.0, material: int = 0, dummy: bool = False
) -> BlockData:
    """A flat block: constant height, normals straight up (0, 1, 0), one material."""
    normal = np.zeros((n, n, 3), np.float32)
    normal[..., 1] = 1.0
    return BlockData(
        bx,
        bz,
        np.full((n, n), height, np.float32),
        normal,
        np.full((n, n), material, np.uint8),
        dummy,
    )


def value_problem(block: BlockData, normals: bool = True) -> str | None:
    """What is absurd about a block's values (None if nothing): heights not finite or beyond
    `MAX_ABS_HEIGHT`, material ids outside the material table, normals (if `normals`) not unit
    length. The encoder checks all but normals, which its encoding makes unit."""
    h = block.height
    finite = np.isfinite(h)
    if not finite.all():
        return f"{int(h.size - np.count_nonzero(finite))} heights are not finite"
    hmax = float(np.abs(h).max()) if h.size else 0.0
    if hmax > MAX_ABS_HEIGHT:
        return f"height {hmax:.3g} m is beyond the +-{MAX_ABS_HEIGHT:g} m a terrain can have"
    mmax = int(block.material.max()) if block.material.size else 0
    if mmax >= MATERIAL_COUNT:
        return f"material id {mmax} is not in the material table (0..{MATERIAL_COUNT - 1})"
    if not normals:
        return None
    n = block.normal
    length2 = np.einsum("...i,...i->...", n, n)
    off = np.abs(length2 - 1.0)
    if not (off <= 2 * NORMAL_TOLERANCE).all():  # |len^2 - 1| ~ 2 |len - 1|
        i = int(np.argmax(np.where(np.isfinite(off), off, np.inf)))
        return f"normal {i} has length {float(np.sqrt(length2.flat[i])):.3g}, not 1"
    return None
