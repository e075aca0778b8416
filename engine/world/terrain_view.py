"""TerrainView: the k x k ring of blocks around the camera, streamed on a background thread.

The ring is centred on a block; it recentres on the camera's block only after the camera is
more than `threshold` blocks away from the centre (Chebyshev distance). Blocks in both the old
and the new ring are kept; blocks that leave go to a small spare LRU; only blocks found in
neither are read, by a loader thread, nearest first. Blocks the next recentre in the direction
of travel would need are prefetched into the spare LRU, so a recentre normally reads nothing.

`update(position)` (main thread, once per tick) never touches the disk and never waits: it
installs blocks the loader finished and queues new requests. A block not loaded yet, a block
outside the world, and a block that failed its checksum are all served as the shared read-only
*dummy block* (flat at `dummy_height`, normal up, material 0); damaged blocks are listed in
`errors` by id and are never served as data.

For the clipmap: `sample_region(x0, z0, w, h, step)` samples the served data at vertex indices
`x0 + i*step`, `z0 + j*step` (world units = index * spacing). `revision` grows by one each time
served content changes; `changes_since(rev)` lists the blocks whose content changed after `rev`
(or None when the log no longer reaches back: refresh everything). Block (bx, bz) covers vertex
indices `[bx*n, bx*n + n) x [bz*n, bz*n + n)`.
"""

from __future__ import annotations

import logging
import math
import os
import queue
import sys
import threading
import time
from collections import OrderedDict, deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .block import BlockData, CorruptBlockError, VertexArrays, block_nbytes, filled_block
from .store import WorldStore

__all__ = ["TerrainView", "ViewChanges"]

log = logging.getLogger(__name__)
BlockId = tuple[int, int]


@dataclass(slots=True)
class ViewChanges:
    """What one `update` changed: blocks now served from data, blocks no longer served."""

    loaded: list[BlockId] = field(default_factory=list)
    dropped: list[BlockId] = field(default_factory=list)
    recentred: bool = False


class TerrainView:
    """A ring of k x k blocks around the camera (k odd), loaded without stalling the caller."""

    def __init__(
        self,
        store: WorldStore,
        k: int = 9,
        threshold: int = 1,
        spacing: float | None = None,
        prefetch: bool = True,
        spare_blocks: int | None = None,
        dummy_height: float | None = None,
        switch_interval: float | None = 0.0005,
    ) -> None:
        """Stream blocks of `store`; `spacing`: world units between vertices (default: the
        recipe's `spacing` in the store header, else 1).

        `switch_interval`: lower the interpreter's thread switch interval to at most this many
        seconds (None: leave it). CPython's default of 5 ms lets the loader thread hold the GIL
        that long while the main thread waits -- measured here as 2.6 ms frame stalls.
        """
        if k < 1 or k % 2 == 0:
            raise ValueError(f"ring size k={k} must be odd and positive")
        if not 0 <= threshold <= k // 2:
            raise ValueError(f"threshold {threshold} must be in [0, {k // 2}] for k={k}")
        self.store = store
        self.k, self.radius, self.threshold = k, k // 2, threshold
        self.spacing = float(store.header.recipe.get("spacing", 1.0) if spacing is None
                             else spacing)
        self.block_size = store.header.block_size
        self.size = store.header.size
        self.blocks_per_side = store.header.blocks_per_side
        self.prefetch = prefetch
        self.spare_blocks = 2 * k if spare_blocks is None else spare_blocks
        h = store.header.base_height if dummy_height is None else dummy_height
        self.dummy = filled_block(-1, -1, self.block_size, h, 0, dummy=True)
        for arr in (self.dummy.height, self.dummy.normal, self.dummy.material):
            arr.flags.writeable = False
        self.center: BlockId | None = None
        self.camera_block: BlockId | None = None
        self.revision = 0
        self.errors: dict[BlockId, str] = {}
        self.disk_reads = 0
        self._ring: dict[BlockId, BlockData | None] = {}  # None: requested, not loaded yet
        self._spare: OrderedDict[BlockId, BlockData] = OrderedDict()
        self._log: deque[tuple[int, BlockId]] = deque(maxlen=8 * k * k)
        self._last_cam: BlockId | None = None
        self._heading = (0, 0)
        self._wanted: frozenset[BlockId] = frozenset()
        self._requested: set[BlockId] = set()
        self._requests: queue.PriorityQueue = queue.PriorityQueue()
        self._results: deque[tuple[BlockId, BlockData | None, str | None]] = deque()
        self._seq = 0
        self._events = ViewChanges()  # changes not yet returned by `update`
        if switch_interval is not None and sys.getswitchinterval() > switch_interval:
            sys.setswitchinterval(switch_interval)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._load_loop, name="terrain-loader", daemon=True)
        self._thread.start()

    # -- geometry ------------------------------------------------------------------------
    def block_of(self, x: float, z: float) -> BlockId:
        """The block id containing world position (x, z); valid outside the world too."""
        span = self.block_size * self.spacing
        return (math.floor(x / span), math.floor(z / span))

    def in_world(self, bid: BlockId) -> bool:
        """Whether block id `bid` lies inside the world."""
        return 0 <= bid[0] < self.blocks_per_side and 0 <= bid[1] < self.blocks_per_side

    def ring_ids(self, center: BlockId | None = None) -> list[BlockId]:
        """Block ids of the ring around `center` (default: the current centre), row by row."""
        at = self.center if center is None else center
        assert at is not None, "ring_ids before the view was centred"
        cx, cz = at
        r = self.radius
        return [(cx + i, cz + j) for j in range(-r, r + 1) for i in range(-r, r + 1)]

    # -- main thread ---------------------------------------------------------------------
    def update(self, position: Sequence[float]) -> ViewChanges:
        """Follow the camera at world `position` (x, y, z); never blocks on disk."""
        cam = self.block_of(float(position[0]), float(position[2]))
        self.camera_block = cam
        turned = False
        if self._last_cam is not None and cam != self._last_cam:
            heading = (_sign(cam[0] - self._last_cam[0]), _sign(cam[1] - self._last_cam[1]))
            turned, self._heading = heading != self._heading, heading
        self._last_cam = cam
        changes, self._events = self._events, ViewChanges()
        if self.center is None or _cheb(cam, self.center) > self.threshold:
            self._recentre(cam, changes)
        elif turned:
            self._request(self.center)
        self._drain(changes)
        return changes

    @property
    def heading(self) -> tuple[int, int]:
        """The sign (x, z) of the camera's last move between blocks."""
        return self._heading

    def place(self, center: BlockId, camera: BlockId, heading: tuple[int, int]) -> ViewChanges:
        """Centre the ring on `center` with the camera last in block `camera`, moving along
        `heading`, as `update` had left it (restoring a state snapshot: the centre moves only
        past the threshold, so it depends on the path, not on the camera alone)."""
        changes, self._events = self._events, ViewChanges()
        self._heading = heading
        self._last_cam = self.camera_block = camera
        self._recentre(center, changes)
        self._drain(changes)
        return changes

    def _recentre(self, cam: BlockId, changes: ViewChanges) -> None:
        old = self._ring
        new_ids = self.ring_ids(cam)
        new: dict[BlockId, BlockData | None] = {}
        for bid in new_ids:
            if bid in old:
                new[bid] = old[bid]
            elif bid in self._spare:
                new[bid] = self._spare.pop(bid)
                self._changed(bid, changes.loaded)
            elif not self.in_world(bid) or bid in self.errors:
                new[bid] = self.dummy
            else:
                new[bid] = None
        for bid, block in old.items():
            if bid not in new and block is not None:
                if not block.dummy:
                    self._spare[bid] = block
                    self._spare.move_to_end(bid)
                    self._changed(bid, changes.dropped)
        self._ring, self.center = new, cam
        changes.recentred = True
        while len(self._spare) > self.spare_blocks:
            self._spare.popitem(last=False)
        self._request(cam)

    def _request(self, cam: BlockId) -> None:  # cam: the ring centre
        """Queue ring blocks still missing (nearest first) and, last, the prefetch strip."""
        need = [bid for bid, b in self._ring.items() if b is None]
        ahead: list[BlockId] = []
        if self.prefetch and self._heading != (0, 0):
            step = self.threshold + 1
            nxt = (cam[0] + step * self._heading[0], cam[1] + step * self._heading[1])
            ahead = [
                b for b in self.ring_ids(nxt)
                if b not in self._ring and b not in self._spare and self.in_world(b)
                and b not in self.errors
            ]
        self._wanted = frozenset(need) | frozenset(ahead)
        for prio, bid in [(_cheb(b, cam), b) for b in need] + [(1000, b) for b in ahead]:
            if bid not in self._requested:
                self._requested.add(bid)
                self._seq += 1
                self._requests.put((prio, self._seq, bid))

    def _drain(self, changes: ViewChanges) -> None:
        """Install what the loader finished (cheap: dict updates only)."""
        while self._results:
            bid, block, err = self._results.popleft()
            self._requested.discard(bid)
            if err is not None:
                self.errors[bid] = err
                log.error("terrain view: %s (served as the dummy block)", err)
                if bid in self._ring:
                    old = self._ring[bid]
                    if old is not None and not old.dummy:
                        changes.dropped.append(bid)
                    self._ring[bid] = self.dummy
                continue
            if block is None:
                continue
            if bid in self._ring and self._ring[bid] is None:
                self._ring[bid] = block
                self._changed(bid, changes.loaded)
            elif bid not in self._ring:
                self._spare[bid] = block
                while len(self._spare) > self.spare_blocks:
                    self._spare.popitem(last=False)
        if self.center is not None and any(b is None and bid not in self._requested
                                           for bid, b in self._ring.items()):
            self._request(self.center)  # requests dropped while stale: ask again

    def _changed(self, bid: BlockId, into: list[BlockId]) -> None:
        self.revision += 1
        self._log.append((self.revision, bid))
        into.append(bid)

    # -- loader thread -------------------------------------------------------------------
    def _load_loop(self) -> None:
        try:  # Linux niceness is per thread: let the frame thread win the CPU
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 10)
        except (AttributeError, OSError):
            pass
        while not self._stop.is_set():
            try:
                _, _, bid = self._requests.get(timeout=0.1)
            except queue.Empty:
                continue
            if bid is None:
                break
            if bid not in self._wanted:
                self._results.append((bid, None, None))
                continue
            try:
                block = self.store.read_block(*bid)
                self.disk_reads += 1
                if block is None:  # never written: flat at the base height
                    h = self.store.header
                    block = filled_block(bid[0], bid[1], h.block_size, h.base_height)
                self._results.append((bid, block, None))
            except CorruptBlockError as exc:
                self._results.append((bid, None, str(exc)))
            except Exception as exc:  # noqa: BLE001 - a loader must not die silently
                self._results.append((bid, None, f"block {bid}: read failed: {exc!r}"))

    # -- data for consumers --------------------------------------------------------------
    def block(self, bx: int, bz: int) -> BlockData:
        """The block served for (bx, bz): its data, or the dummy (outside, pending, damaged)."""
        b = self._ring.get((bx, bz))
        return self.dummy if b is None else b

    def loaded(self) -> dict[BlockId, BlockData]:
        """Ring blocks served from real data now (no dummies, nothing pending)."""
        return {bid: b for bid, b in self._ring.items() if b is not None and not b.dummy}

    @property
    def pending(self) -> int:
        """Ring blocks requested but not loaded yet."""
        return sum(1 for b in self._ring.values() if b is None)

    def changes_since(self, revision: int) -> list[BlockId] | None:
        """Blocks whose served content changed after `revision`; None if the log is too short."""
        if revision >= self.revision:
            return []
        if not self._log or self._log[0][0] > revision + 1:
            return None
        return list(dict.fromkeys(bid for rev, bid in self._log if rev > revision))

    def sample_region(self, x0: int, z0: int, w: int, h: int, step: int = 1) -> VertexArrays:
        """Served data at vertices (x0 + i*step, z0 + j*step), arrays `[h, w]`."""
        if step < 1 or w < 0 or h < 0:
            raise ValueError(f"sample_region: step {step} must be >= 1 and w, h >= 0")
        out = VertexArrays(
            np.empty((h, w), np.float32),
            np.empty((h, w, 3), np.float32),
            np.empty((h, w), np.uint8),
        )
        # inside one block the samples are an arithmetic run: copy with basic strided slices
        for bz, rows, lz in self._runs(z0, h, step):
            for bx, cols, lx in self._runs(x0, w, step):
                blk = self.block(bx, bz)
                out.height[rows, cols] = blk.height[lz, lx]
                out.normal[rows, cols] = blk.normal[lz, lx]
                out.material[rows, cols] = blk.material[lz, lx]
        xs = x0 + step * np.arange(w)
        zs = z0 + step * np.arange(h)
        in_x = (xs >= 0) & (xs < self.size)
        in_z = (zs >= 0) & (zs < self.size)
        if not (in_x.all() and in_z.all()):  # edge-block padding and beyond: the dummy's values
            outside = ~(in_z[:, None] & in_x[None, :])
            out.height[outside] = self.dummy.height[0, 0]
            out.normal[outside] = (0.0, 1.0, 0.0)
            out.material[outside] = 0
        return out

    def height_at(self, x: float, z: float) -> float:
        """Bilinear height of the served data at world position (x, z) (for ground clamps)."""
        fx, fz = x / self.spacing, z / self.spacing
        i, j = math.floor(fx), math.floor(fz)
        s = self.sample_region(i, j, 2, 2).height
        tx, tz = fx - i, fz - j
        top = s[0, 0] * (1 - tx) + s[0, 1] * tx
        return float(top * (1 - tz) + (s[1, 0] * (1 - tx) + s[1, 1] * tx) * tz)

    def _runs(self, start: int, count: int, step: int):
        """(block index, output slice, in-block slice) for samples start + i*step, i < count."""
        bs = self.block_size
        i = 0
        while i < count:
            v = start + i * step
            b = v // bs
            local = v - b * bs
            n = min(count - i, (bs - 1 - local) // step + 1)
            yield b, slice(i, i + n), slice(local, local + (n - 1) * step + 1, step)
            i += n

    def invalidate(self, ids: Sequence[BlockId]) -> None:
        """Reload these blocks (after the store changed under them); served as dummy meanwhile."""
        for bid in ids:
            self._spare.pop(bid, None)
            self.errors.pop(bid, None)
            if bid in self._ring and self.in_world(bid):
                old = self._ring[bid]
                if old is not None and not old.dummy:
                    self._changed(bid, self._events.dropped)
                self._ring[bid] = None
        if self.center is not None:
            self._request(self.center)

    @property
    def nbytes(self) -> int:
        """Bytes of block arrays held (ring and spare; the shared dummy counted once)."""
        held = sum(1 for b in self._ring.values() if b is not None and not b.dummy)
        return (held + len(self._spare) + 1) * block_nbytes(self.block_size)

    def wait_ready(self, timeout: float = 30.0) -> bool:
        """Block until the whole ring is loaded (for tools and tests, not the frame loop)."""
        end = time.monotonic() + timeout
        while self.pending and time.monotonic() < end:
            self._drain(self._events)  # reported by the next `update`
            time.sleep(0.002)
        return not self.pending

    def close(self) -> None:
        """Stop the loader thread."""
        self._stop.set()
        self._requests.put((-1, -1, None))
        self._thread.join(timeout=5)

    def __enter__(self) -> TerrainView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _cheb(a: BlockId, b: BlockId) -> int:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


def _sign(v: int) -> int:
    return (v > 0) - (v < 0)
