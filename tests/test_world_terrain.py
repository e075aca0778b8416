"""Terrain API: get/set and regions across block boundaries, range errors, LRU write-back."""

from __future__ import annotations

import numpy as np
import pytest

from engine.world import OutOfWorldError, Terrain, VertexArrays, WorldStore
from engine.world.block import block_nbytes


def _terrain(tmp_path, size=200, bs=64, codec="f32", cache_blocks=64) -> Terrain:
    store = WorldStore.create(tmp_path / "w.terra", size=size, block_size=bs, codec=codec,
                              base_height=1.0)
    return Terrain(store, cache_bytes=cache_blocks * block_nbytes(bs))


def _arrays(h: int, w: int, seed: int = 0) -> VertexArrays:
    rng = np.random.default_rng(seed)
    nrm = rng.normal(size=(h, w, 3)).astype(np.float32)
    nrm[..., 1] = np.abs(nrm[..., 1]) + 0.5
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    return VertexArrays(
        rng.uniform(-50, 300, (h, w)).astype(np.float32),
        nrm,
        rng.integers(0, 8, (h, w)).astype(np.uint8),
    )


def test_unwritten_world_reads_base_height(tmp_path):
    with _terrain(tmp_path) as t:
        assert t.get(0, 0, "height") == 1.0
        np.testing.assert_array_equal(t.get(199, 199, "normal"), [0, 1, 0])
        assert t.get(5, 7, "material") == 0


def test_get_set_across_block_boundaries(tmp_path):
    with _terrain(tmp_path) as t:
        pts = [(63, 63), (64, 63), (63, 64), (64, 64), (0, 199), (199, 0), (199, 199), (127, 128)]
        for i, (x, z) in enumerate(pts):
            t.set(x, z, "height", 10.0 + i)
            t.set(x, z, "material", i + 1)
            t.set(x, z, "normal", [0.6, 0.8, 0.0])
        for i, (x, z) in enumerate(pts):
            assert t.get(x, z, "height") == 10.0 + i
            assert t.get(x, z, "material") == i + 1
        assert t.get(65, 63, "height") == 1.0  # neighbours untouched
    with Terrain.open(tmp_path / "w.terra") as t:  # survived flush + reopen (f32 is exact)
        for i, (x, z) in enumerate(pts):
            assert t.get(x, z, "height") == 10.0 + i
            np.testing.assert_allclose(t.get(x, z, "normal"), [0.6, 0.8, 0.0], atol=1e-4)


@pytest.mark.parametrize("codec", ["f32", "q16"])
def test_region_round_trip_across_blocks(tmp_path, codec):
    a = _arrays(150, 170)
    with _terrain(tmp_path, codec=codec) as t:
        t.write_region(20, 30, a)
        r = t.read_region(20, 30, 170, 150)  # from cache: exact
        np.testing.assert_array_equal(r.height, a.height)
        np.testing.assert_array_equal(r.material, a.material)
        edge = t.read_region(0, 0, 200, 30)  # rows above the write are untouched
        assert np.all(edge.height == 1.0)
    with Terrain.open(tmp_path / "w.terra") as t:
        r = t.read_region(20, 30, 170, 150)
        tol = 0.0 if codec == "f32" else 350 / 65535  # block span / 65535 / 2, twice for slack
        assert np.abs(r.height - a.height).max() <= tol
        np.testing.assert_array_equal(r.material, a.material)
        cosang = (r.normal * a.normal).sum(-1)
        assert cosang.min() > np.cos(np.radians(1.0))
        sub = t.read_region(63, 63, 3, 3)  # a corner where four blocks meet
        np.testing.assert_array_equal(sub.material, a.material[33:36, 43:46])


def test_out_of_range_raises_clear_error(tmp_path):
    with _terrain(tmp_path) as t:
        for x, z in [(-1, 0), (0, -1), (200, 0), (0, 200), (10_000, 5)]:
            with pytest.raises(OutOfWorldError, match=rf"\(x={x}, z={z}\).*\[0, 200\)"):
                t.get(x, z, "height")
            with pytest.raises(OutOfWorldError):
                t.set(x, z, "height", 1.0)
        with pytest.raises(OutOfWorldError, match="region"):
            t.read_region(150, 0, 51, 10)
        with pytest.raises(OutOfWorldError):
            t.write_region(-1, 0, _arrays(2, 2))
        with pytest.raises(KeyError, match="attribute"):
            t.get(0, 0, "colour")
        assert isinstance(OutOfWorldError("x"), IndexError)


def test_lru_evicts_and_writes_back_dirty_blocks(tmp_path):
    t = _terrain(tmp_path, size=256, bs=64, cache_blocks=3)
    store = t.store
    for i, bx in enumerate(range(4)):  # touch 4 blocks with a 3-block budget
        t.set(bx * 64 + 5, 7, "height", 100.0 + i)
    assert len(t.cache) == 3
    assert t.cache.evictions == 1 and t.cache.writebacks == 1
    assert store.block_ids() == {(0, 0)}  # the least recently used block was written back
    assert t.cache.dirty == {(1, 0), (2, 0), (3, 0)}
    reads = store.reads
    assert t.get(5, 7, "height") == 100.0  # re-read from disk after eviction
    assert store.reads == reads + 1
    t.get(2 * 64 + 5, 7, "height")  # a hit: no disk read
    assert store.reads == reads + 1
    t.close()
    with WorldStore.open(tmp_path / "w.terra") as s:
        assert s.block_ids() == {(0, 0), (1, 0), (2, 0), (3, 0)}
        assert [s.read_block(bx, 0).height[7, 5] for bx in range(4)] == [100, 101, 102, 103]
