"""The streaming system: keeps the `TerrainView` ring on the camera, chunks as entities.

Each ring block served from real data is one entity with a `TerrainChunk` component; the
system adds chunk entities when blocks arrive and deletes them when blocks leave the ring (or
are invalidated). Blocks outside the world, pending or damaged blocks get no entity (the view
serves them as its dummy block). Other systems (scatter, clipmap) read `TerrainChunk` entities
and `app.resources[TerrainView]`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import esper
import numpy as np

from engine.app import App
from engine.components import Camera
from engine.schedule import Phase, System
from engine.world.block import BlockData
from engine.world.store import WorldStore
from engine.world.terrain_view import TerrainView

__all__ = ["TerrainChunk", "StreamingSystem", "terrain_streaming"]


@dataclass(slots=True)
class TerrainChunk:
    """One streamed terrain block as an entity.

    * `block`: block id `(bx, bz)`; it covers vertex indices `x in [bx*size, bx*size + size)`,
      `z in [bz*size, bz*size + size)`.
    * `origin`: world position (x, z) of its vertex (0, 0), in world units (metres).
    * `spacing`: world units between neighbouring vertices.
    * `size`: vertices per side of the arrays.
    * `valid`: (cols, rows) of real vertices; smaller than `size` only on the world's far edge
      (the rest is padding that repeats the last row/column).
    * `data`: the block's arrays, shared with the view (read-only by convention):
      `data.height[size, size]` float32, `data.normal[size, size, 3]` float32 (unit, y up),
      `data.material[size, size]` uint8, indexed `[row, col] = [z, x]`.
    * `revision`: the view's `revision` when this chunk was installed.
    """

    block: tuple[int, int]
    origin: tuple[float, float]
    spacing: float
    size: int
    valid: tuple[int, int]
    data: BlockData
    revision: int


class StreamingSystem(System):
    """Moves the view's ring with the camera and adds/removes `TerrainChunk` entities."""

    name = "streaming"
    phase = Phase.SIM
    reads = (Camera, WorldStore)
    writes = (TerrainChunk, TerrainView)
    after = ("camera",)

    def __init__(
        self,
        view: TerrainView | None = None,
        store: str | WorldStore | None = None,
        position: Callable[[], Sequence[float]] | None = None,
        sync: bool = False,
        **view_args: Any,
    ) -> None:
        """Stream `view`, or a new view over `store` (a path or an open store).

        Without either, `setup` takes `app.resources[TerrainView]` or `[WorldStore]`.
        `position()` overrides the camera position (default: the first `Camera` entity).
        `sync=True` waits for the ring each tick (deterministic replays; frames may stall).
        """
        self.view = view
        self._store_arg = store
        self._view_args = view_args
        self.position = position
        self.sync = sync
        self.entities: dict[tuple[int, int], int] = {}
        self._own_view = False
        self._own_store: WorldStore | None = None

    def setup(self, app: App) -> None:
        """Find or make the view and publish it as `app.resources[TerrainView]`."""
        if self.view is None:
            self.view = app.resources.get(TerrainView)
        if self.view is None:
            store = self._store_arg or app.resources.get(WorldStore)
            if store is None:
                raise KeyError("streaming: no TerrainView or WorldStore given or in app.resources")
            if not isinstance(store, WorldStore):
                store = self._own_store = WorldStore.open(store, readonly=True)
            self.view = TerrainView(store, **self._view_args)
            self._own_view = True
        app.resources[TerrainView] = self.view

    def _camera_position(self) -> Sequence[float] | None:
        if self.position is not None:
            return self.position()
        for _, cam in esper.get_component(Camera):
            return cam.position
        return None

    def run(self, app: App, dt: float) -> None:
        """Follow the camera; turn this tick's ring changes into entity changes."""
        view = self.view
        pos = self._camera_position()
        if view is None or pos is None:
            return
        changes = view.update(pos)
        if self.sync and view.pending:
            view.wait_ready()
            changes.loaded += view.update(pos).loaded
        self._apply(view, changes)

    def snapshot(self, app: App) -> dict[str, np.ndarray] | None:
        """Where the view's ring is centred, the camera's last block and its heading."""
        view = self.view
        if view is None or view.center is None or view.camera_block is None:
            return None
        return {"TerrainView.center": np.array(view.center, np.int64),
                "TerrainView.camera_block": np.array(view.camera_block, np.int64),
                "TerrainView.heading": np.array(view.heading, np.int64)}

    def restore(self, app: App, state: dict[str, np.ndarray]) -> None:
        """Centre the ring where the snapshot had it (waiting for its blocks when `sync`)."""
        view = self.view
        if view is None:
            raise ValueError("the streaming system has no view")

        def block(key: str) -> tuple[int, int]:
            x, z = (int(v) for v in state[key])
            return (x, z)

        where = (block("TerrainView.center"), block("TerrainView.camera_block"),
                 block("TerrainView.heading"))
        changes = view.place(*where)
        if self.sync and view.pending:
            view.wait_ready()
            changes.loaded += view.place(*where).loaded  # what arrived while waiting
        self._apply(view, changes)

    def _apply(self, view: TerrainView, changes: Any) -> None:
        """Turn ring changes into terrain chunk entities."""
        for bid in changes.dropped:
            ent = self.entities.pop(bid, None)
            if ent is not None:
                esper.delete_entity(ent, immediate=True)
        for bid in changes.loaded:
            block = view.block(*bid)
            if block.dummy:
                continue
            chunk = self._chunk(view, bid, block)
            ent = self.entities.get(bid)
            if ent is None:
                self.entities[bid] = esper.create_entity(chunk)
            else:
                esper.add_component(ent, chunk)

    @classmethod
    def over_store(cls, path: str, sync: bool = False, **view_args: Any) -> StreamingSystem:
        """Open the store at `path` read-only with a view over it, both owned (closed on teardown).

        The view exists at once, so other parts (the clipmap) can be built over it before
        the app starts.
        """
        store = WorldStore.open(path, readonly=True)
        system = cls(view=TerrainView(store, **view_args), sync=sync)
        system._own_view, system._own_store = True, store
        return system

    @staticmethod
    def _chunk(view: TerrainView, bid: tuple[int, int], block: BlockData) -> TerrainChunk:
        n = view.block_size
        valid = (min(n, view.size - bid[0] * n), min(n, view.size - bid[1] * n))
        origin = (bid[0] * n * view.spacing, bid[1] * n * view.spacing)
        return TerrainChunk(bid, origin, view.spacing, n, valid, block, view.revision)

    def teardown(self, app: App) -> None:
        """Stop the loader of a view this system made."""
        if self._own_view and self.view is not None:
            self.view.close()
        if self._own_store is not None:
            self._own_store.close()


def terrain_streaming(store: str | WorldStore, **kwargs: Any) -> Callable[[Any], None]:
    """A plugin: `app.use(terrain_streaming("world.terra", k=9))` adds the streaming system."""

    def plugin(app: App) -> None:
        app.add_system(StreamingSystem(store=store, **kwargs))

    return plugin
