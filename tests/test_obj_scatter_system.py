"""The scatter system: one batch per chunk, deterministic from the world seed, dropped with it."""

from __future__ import annotations

import esper
import numpy as np

from engine.app import App
from game.vegetation import default_table
from systems.scatter import CHUNK_CELLS, ScatterSystem, VegetationBatch
from systems.terrain_mesh import TerrainMesh, rolling_hills


def make_app(seed: int) -> tuple[App, int]:
    """An app with only the scatter system and a 64 x 64 cell terrain mesh."""
    app = App(seed=seed)
    app.add_system(ScatterSystem(default_table(4.0)))
    z, x = np.mgrid[0:65, 0:65].astype(np.float32) * 2.0 - 64
    ent = esper.create_entity(TerrainMesh(rolling_hills(x, z), spacing=2.0, origin=(-64, -64)))
    return app, ent


def batches() -> list[VegetationBatch]:
    """Every batch of the current world, in chunk order."""
    return sorted((b for _, b in esper.get_component(VegetationBatch)), key=lambda b: b.chunk)


def test_one_batch_per_chunk_created_once():
    app, _ = make_app(1)
    app.run_ticks(3)
    got = batches()
    assert len(got) == (64 // CHUNK_CELLS) ** 2
    assert sorted(b.chunk for b in got) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert sum(len(b.model) for b in got) > 20
    for b in got:
        assert b.position.dtype == np.float32 and b.position.shape[1] == 3
        assert (np.abs(b.position[:, [0, 2]]) <= 64).all()
    app.close()


def test_same_world_seed_same_vegetation():
    a, _ = make_app(7)
    a.run_ticks(1)
    ha = a.system("scatter").state_hash(a)
    pos_a = np.concatenate([b.position for b in batches()])
    a.close()
    b, _ = make_app(7)
    b.run_ticks(1)
    assert b.system("scatter").state_hash(b) == ha
    np.testing.assert_array_equal(np.concatenate([x.position for x in batches()]), pos_a)
    b.close()
    c, _ = make_app(8)
    c.run_ticks(1)
    assert c.system("scatter").state_hash(c) != ha
    c.close()


def test_batches_dropped_with_their_terrain():
    app, ent = make_app(2)
    app.run_ticks(1)
    assert batches()
    esper.delete_entity(ent, immediate=True)
    app.run_ticks(1)
    assert batches() == []
    app.close()


def test_demo_schedule_has_scatter_and_vegetation():
    from engine.schedule import resolve
    from game.scene import build_app

    app = build_app(0, gl=None, script=None, use_entry_points=False)
    names = [s.name for s in resolve(app.systems)]
    assert "scatter" in names and "vegetation" in names
    assert names.index("view") < names.index("vegetation") < names.index("present")
    passes = [p.name for p in app.graph.passes]
    assert "gbuffer.vegetation" in passes and "shadow.vegetation" in passes
    app.close()


class FakeChunk:
    """Stands in for the streaming system's TerrainChunk (same fields)."""

    def __init__(self, block, size=33):
        from types import SimpleNamespace

        h = np.full((size, size), 5.0, np.float32)
        n = np.zeros((size, size, 3), np.float32)
        n[..., 1] = 1
        m = np.full((size, size), 2, np.uint8)
        self.block, self.spacing, self.size = block, 2.0, size
        self.origin = (block[0] * size * 2.0, block[1] * size * 2.0)
        self.valid = (size, size - 3)  # last rows are padding
        self.data = SimpleNamespace(height=h, normal=n, material=m)
        self.revision = 0


def test_streamed_chunks_get_one_batch_each_and_lose_it_with_the_chunk():
    from systems.scatter import terrain_chunk

    app = App(seed=4)
    app.add_system(ScatterSystem(default_table(4.0), sources=[(FakeChunk, terrain_chunk)]))
    a = esper.create_entity(FakeChunk((0, 0)))
    esper.create_entity(FakeChunk((1, 0)))
    app.run_ticks(1)
    got = batches()
    assert [b.chunk for b in got] == [(0, 0), (1, 0)]
    first = next(b for b in got if b.chunk == (0, 0))
    assert (first.position[:, 1] == 5.0).all()
    assert (first.position[:, 2] < (33 - 3 - 1) * 2.0).all()  # padding rows get nothing
    esper.delete_entity(a, immediate=True)
    app.run_ticks(1)
    assert [b.chunk for b in batches()] == [(1, 0)]
    app.close()
