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
]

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
