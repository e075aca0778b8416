"""LRU cache of decoded blocks with a byte budget and dirty write-back."""

from __future__ import annotations

from collections import OrderedDict

from .block import BlockData, block_nbytes, filled_block
from .store import WorldStore

__all__ = ["BlockCache"]


class BlockCache:
    """Keeps recently used blocks in memory, at most `budget_bytes` of arrays.

    `get` loads on a miss (a never-written block comes back flat at the store's base height);
    `mark_dirty` flags a block changed; evicting a dirty block writes it back first; `flush`
    writes every dirty block in one transaction. Not thread-safe: one owner thread.
    At least one block is always kept, whatever the budget.
    """

    def __init__(self, store: WorldStore, budget_bytes: int = 256 << 20) -> None:
        """Cache blocks of `store` within `budget_bytes`."""
        self.store = store
        self.budget_bytes = int(budget_bytes)
        self._blocks: OrderedDict[tuple[int, int], BlockData] = OrderedDict()
        self._dirty: set[tuple[int, int]] = set()
        self.hits = 0
        self.misses = 0
        self.evictions = 0
        self.writebacks = 0

    @property
    def nbytes(self) -> int:
        """Bytes of block arrays held now."""
        return len(self._blocks) * block_nbytes(self.store.header.block_size)

    @property
    def capacity(self) -> int:
        """Most blocks held at once (budget / block bytes, at least 1)."""
        return max(1, self.budget_bytes // block_nbytes(self.store.header.block_size))

    def __contains__(self, bid: tuple[int, int]) -> bool:
        return bid in self._blocks

    def __len__(self) -> int:
        return len(self._blocks)

    def get(self, bx: int, bz: int) -> BlockData:
        """Block (bx, bz), from memory or the store."""
        bid = (bx, bz)
        block = self._blocks.get(bid)
        if block is not None:
            self.hits += 1
            self._blocks.move_to_end(bid)
            return block
        self.misses += 1
        block = self.store.read_block(bx, bz)
        if block is None:
            h = self.store.header
            block = filled_block(bx, bz, h.block_size, h.base_height)
        self._blocks[bid] = block
        self._evict()
        return block

    def mark_dirty(self, bx: int, bz: int) -> None:
        """Flag a cached block as changed (it is written on eviction or flush)."""
        if (bx, bz) not in self._blocks:
            raise KeyError(f"block {(bx, bz)} is not cached")
        self._dirty.add((bx, bz))

    @property
    def dirty(self) -> frozenset[tuple[int, int]]:
        """Ids of blocks changed since they were last written."""
        return frozenset(self._dirty)

    def _evict(self) -> None:
        cap = self.capacity
        while len(self._blocks) > cap:
            bid, block = next(iter(self._blocks.items()))
            if bid in self._dirty:
                self.store.write_block(block)
                self._dirty.discard(bid)
                self.writebacks += 1
            del self._blocks[bid]
            self.evictions += 1

    def flush(self) -> int:
        """Write every dirty block (one transaction); return how many."""
        if not self._dirty:
            return 0
        blocks = [self._blocks[bid] for bid in sorted(self._dirty)]
        self.store.write_blocks(blocks)
        self.writebacks += len(blocks)
        self._dirty.clear()
        return len(blocks)

    def clear(self) -> None:
        """Flush, then drop every cached block."""
        self.flush()
        self._blocks.clear()
