"""StreamingSystem: chunk entities follow the TerrainView ring as the camera moves."""

from __future__ import annotations

import esper
import numpy as np

from engine.app import App
from engine.components import Camera
from engine.world import WorldStore, filled_block
from engine.world.terrain_view import TerrainView
from systems.camera import CameraSystem
from systems.input import InputSystem
from systems.streaming import StreamingSystem, TerrainChunk, terrain_streaming

N, NB = 16, 10


def _store(tmp_path) -> WorldStore:
    s = WorldStore.create(tmp_path / "w.terra", size=N * NB - 3, block_size=N,
                          recipe={"spacing": 2.0})
    s.write_blocks(filled_block(bx, bz, N, float(bx + 100 * bz)) for bx in range(NB)
                   for bz in range(NB))
    return s


def _core(app: App) -> None:
    """The systems streaming is ordered after."""
    app.add_system(InputSystem())
    app.add_system(CameraSystem())


def _chunks() -> dict:
    return {c.block: c for _, c in esper.get_component(TerrainChunk)}


def test_chunks_follow_the_camera(tmp_path):
    store = _store(tmp_path)
    app = App()
    app.use(_core)
    cam = Camera(position=(1.5 * N * 2.0, 10.0, 1.5 * N * 2.0))  # block (1, 1) at spacing 2
    esper.create_entity(cam)
    app.add_system(StreamingSystem(store=store, k=5, threshold=1, sync=True))
    app.run_ticks(1)
    view = app.resources[TerrainView]
    assert view.spacing == 2.0 and view.camera_block == (1, 1)
    chunks = _chunks()
    assert set(chunks) == {(x, z) for x in range(0, 4) for z in range(0, 4)}  # dummies: none
    c = chunks[(2, 3)]
    assert c.origin == (2 * N * 2.0, 3 * N * 2.0) and c.spacing == 2.0 and c.size == N
    assert float(c.data.height[0, 0]) == 302.0
    cam.position = (6.5 * N * 2.0, 10.0, 1.5 * N * 2.0)  # fly to block (6, 1)
    app.run_ticks(1)
    chunks = _chunks()
    assert set(chunks) == {(x, z) for x in range(4, 9) for z in range(0, 4)}
    assert all(np.all(c.data.height == c.block[0] + 100 * c.block[1]) for c in chunks.values())
    cam.position = (9.5 * N * 2.0, 10.0, 9.5 * N * 2.0)  # the corner: the edge blocks
    app.run_ticks(1)
    chunks = _chunks()
    assert set(chunks) == {(x, z) for x in range(7, 10) for z in range(7, 10)}
    assert chunks[(9, 9)].valid == (N - 3, N - 3) and chunks[(8, 9)].valid == (N, N - 3)
    app.close()
    store.close()


def test_streaming_takes_a_position_callable_and_store_path(tmp_path):
    _store(tmp_path).close()
    pos = [(-100.0, 0.0, -100.0)]  # outside the world: no chunks
    app = App()
    app.use(_core)
    app.use(terrain_streaming(str(tmp_path / "w.terra"), position=lambda: pos[0], k=3,
                              sync=True))
    app.run_ticks(2)
    assert _chunks() == {}
    pos[0] = (0.5 * N * 2.0, 0.0, 0.5 * N * 2.0)
    app.run_ticks(1)
    assert set(_chunks()) == {(0, 0), (1, 0), (0, 1), (1, 1)}
    app.close()
