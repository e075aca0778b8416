"""The terrain API: vertex get/set and region read/write over a world store.

Coordinates are vertex indices `x, z` in `[0, size)`. A region `(x0, z0, w, h)` may span any
number of blocks; arrays are `[row, col] = [z, x]`. Access outside the world raises
`OutOfWorldError` saying the coordinates and the world size (the report returned 0.0).
Changes go to an LRU `BlockCache`; `flush()`/`close()` write dirty blocks back.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .block import ATTRIBUTES, OutOfWorldError, VertexArrays
from .cache import BlockCache
from .store import WorldStore

__all__ = ["Terrain"]


class Terrain:
    """Vertex-level access to a world store through a block cache (single-threaded)."""

    def __init__(self, store: WorldStore, cache_bytes: int = 256 << 20) -> None:
        """Wrap an open store; `cache_bytes` bounds the decoded blocks held in memory."""
        self.store = store
        self.cache = BlockCache(store, cache_bytes)
        self.size = store.header.size
        self.block_size = store.header.block_size

    @classmethod
    def open(cls, path: str | Path, cache_bytes: int = 256 << 20) -> Terrain:
        """Open the store at `path` for reading and writing."""
        return cls(WorldStore.open(path), cache_bytes)

    # -- checks --------------------------------------------------------------------------
    def _check_vertex(self, x: int, z: int) -> None:
        if not (0 <= x < self.size and 0 <= z < self.size):
            raise OutOfWorldError(
                f"{self.store.path}: vertex (x={x}, z={z}) is outside the world"
                f" [0, {self.size}) x [0, {self.size})"
            )

    def _check_region(self, x0: int, z0: int, w: int, h: int) -> None:
        if w < 0 or h < 0 or x0 < 0 or z0 < 0 or x0 + w > self.size or z0 + h > self.size:
            raise OutOfWorldError(
                f"{self.store.path}: region x={x0}..{x0 + w}, z={z0}..{z0 + h} is outside"
                f" the world [0, {self.size}) x [0, {self.size})"
            )

    @staticmethod
    def _check_attr(attr: str) -> None:
        if attr not in ATTRIBUTES:
            raise KeyError(f"unknown vertex attribute {attr!r}; known: {list(ATTRIBUTES)}")

    # -- one vertex ----------------------------------------------------------------------
    def get(self, x: int, z: int, attr: str) -> float | int | np.ndarray:
        """One attribute of vertex (x, z): height float, normal array(3), material int."""
        self._check_attr(attr)
        self._check_vertex(x, z)
        bs = self.block_size
        block = self.cache.get(x // bs, z // bs)
        value = getattr(block, attr)[z % bs, x % bs]
        if attr == "normal":
            return value.copy()
        return int(value) if attr == "material" else float(value)

    def set(self, x: int, z: int, attr: str, value: float | int | np.ndarray) -> None:
        """Set one attribute of vertex (x, z)."""
        self._check_attr(attr)
        self._check_vertex(x, z)
        bs = self.block_size
        bx, bz = x // bs, z // bs
        block = self.cache.get(bx, bz)
        getattr(block, attr)[z % bs, x % bs] = value
        self.cache.mark_dirty(bx, bz)

    # -- regions -------------------------------------------------------------------------
    def _spans(self, x0: int, z0: int, w: int, h: int):
        """(block id, block slice, region slice) for each block a region touches."""
        bs = self.block_size
        for bz in range(z0 // bs, -(-(z0 + h) // bs)):
            za, zb = max(z0, bz * bs), min(z0 + h, bz * bs + bs)
            for bx in range(x0 // bs, -(-(x0 + w) // bs)):
                xa, xb = max(x0, bx * bs), min(x0 + w, bx * bs + bs)
                yield (
                    (bx, bz),
                    (slice(za - bz * bs, zb - bz * bs), slice(xa - bx * bs, xb - bx * bs)),
                    (slice(za - z0, zb - z0), slice(xa - x0, xb - x0)),
                )

    def read_region(self, x0: int, z0: int, w: int, h: int) -> VertexArrays:
        """Copy of the vertices `x0 <= x < x0+w, z0 <= z < z0+h` as arrays `[h, w]`."""
        self._check_region(x0, z0, w, h)
        out = VertexArrays(
            np.empty((h, w), np.float32),
            np.empty((h, w, 3), np.float32),
            np.empty((h, w), np.uint8),
        )
        for (bx, bz), src, dst in self._spans(x0, z0, w, h):
            block = self.cache.get(bx, bz)
            out.height[dst] = block.height[src]
            out.normal[dst] = block.normal[src]
            out.material[dst] = block.material[src]
        return out

    def write_region(self, x0: int, z0: int, arrays: VertexArrays) -> None:
        """Write arrays (any object with height/normal/material `[h, w]`) at (x0, z0)."""
        h, w = arrays.height.shape
        if arrays.normal.shape != (h, w, 3) or arrays.material.shape != (h, w):
            raise ValueError(
                f"region arrays disagree: height {arrays.height.shape}, normal"
                f" {arrays.normal.shape}, material {arrays.material.shape}"
            )
        self._check_region(x0, z0, w, h)
        bs = self.block_size
        for (bx, bz), dst, src in self._spans(x0, z0, w, h):
            block = self.cache.get(bx, bz)
            block.height[dst] = arrays.height[src]
            block.normal[dst] = arrays.normal[src]
            block.material[dst] = arrays.material[src]
            self._pad_edge(block, bx, bz, bs)
            self.cache.mark_dirty(bx, bz)

    def _pad_edge(self, block, bx: int, bz: int, bs: int) -> None:
        """Repeat the world's last row/column into the padding of an edge block."""
        vx, vz = self.size - bx * bs, self.size - bz * bs
        for arr in (block.height, block.normal, block.material):
            if vx < bs:
                arr[:, vx:] = arr[:, vx - 1 : vx]
            if vz < bs:
                arr[vz:, :] = arr[vz - 1 : vz, :]

    def flush(self) -> int:
        """Write dirty blocks back; return how many."""
        return self.cache.flush()

    def close(self) -> None:
        """Flush and close the store."""
        self.cache.flush()
        self.store.close()

    def __enter__(self) -> Terrain:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
