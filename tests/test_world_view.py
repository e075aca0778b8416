"""TerrainView: ring reuse (counted disk reads), dummy outside the world, prefetch, sampling."""

from __future__ import annotations

import numpy as np
import pytest

from engine.world import BlockData, WorldStore, filled_block
from engine.world.terrain_view import TerrainView

N, NB = 16, 12  # 12 x 12 blocks of 16 x 16 vertices


def _block(bx: int, bz: int) -> BlockData:
    """Height encodes the block id and the local vertex, so every sample can be checked."""
    b = filled_block(bx, bz, N, 0.0, material=(bx + bz) % 7 + 1)
    z, x = np.mgrid[0:N, 0:N]
    b.height[:] = 1000 * bz + 10 * bx + (x + z) / 100
    return b


@pytest.fixture
def store(tmp_path):
    s = WorldStore.create(tmp_path / "w.terra", size=N * NB - 5, block_size=N, codec="f32",
                          base_height=-7.0)
    s.write_blocks([_block(bx, bz) for bx in range(NB) for bz in range(NB)])
    yield s
    s.close()


def _pos(bx: float, bz: float) -> tuple[float, float, float]:
    """World position at the middle of block (bx, bz), spacing 1."""
    return ((bx + 0.5) * N, 50.0, (bz + 0.5) * N)


def test_ring_loads_k_by_k_then_reuses_overlap(store):
    with TerrainView(store, k=5, threshold=1, prefetch=False) as v:
        v.update(_pos(6, 6))
        assert v.wait_ready()
        assert v.disk_reads == 25 and store.reads == 25
        assert set(v.loaded()) == {(x, z) for x in range(4, 9) for z in range(4, 9)}
        v.update(_pos(7, 6))  # within the threshold: no recentre, no reads
        assert v.center == (6, 6) and v.disk_reads == 25
        first = v.block(6, 6)
        ch = v.update(_pos(8, 6))  # 2 blocks away: recentre on (8, 6)
        assert ch.recentred and v.center == (8, 6)
        assert v.wait_ready()
        assert v.disk_reads == 25 + 2 * 5  # only the two new columns were read
        assert v.block(6, 6) is first  # overlapping blocks are the same objects
        assert set(ch.dropped) == {(4, z) for z in range(4, 9)} | {(5, z) for z in range(4, 9)}


def test_dummy_block_outside_the_world_without_disk(store):
    with TerrainView(store, k=5, threshold=0) as v:
        v.update(_pos(0, 0))  # corner: 3 x 3 of the ring is inside
        assert v.wait_ready()
        assert v.disk_reads == 9
        assert v.block(-1, 0) is v.dummy and v.block(0, -2) is v.dummy
        assert v.block(1, 1).height[0, 0] == 1010
        v.update((-30.5 * N, 0.0, 5.5 * N))  # camera far outside the world
        assert v.camera_block == (-31, 5)  # the real id is kept, not (-1, -1)
        assert v.wait_ready()
        assert v.disk_reads == 9
        assert all(v.block(*bid) is v.dummy for bid in v.ring_ids())
        assert not v.dummy.height.flags.writeable
        assert float(v.dummy.height[0, 0]) == -7.0


def test_prefetch_in_direction_of_travel_means_recentre_reads_nothing(store):
    with TerrainView(store, k=5, threshold=1, prefetch=True) as v:
        v.update(_pos(4, 6))
        assert v.wait_ready()
        v.update(_pos(5, 6))  # heading +x: the columns the next recentre needs are fetched
        import time

        deadline = time.monotonic() + 10
        while v.disk_reads < 25 + 10 and time.monotonic() < deadline:
            time.sleep(0.005)
        reads = v.disk_reads
        assert reads == 35
        ch = v.update(_pos(6, 6))
        assert ch.recentred and v.pending == 0  # every new block came from the prefetch
        assert v.disk_reads == reads
        assert len(ch.loaded) == 10


def test_sample_region_crosses_blocks_and_strides(store):
    with TerrainView(store, k=3, threshold=0) as v:
        v.update(_pos(5, 5))
        assert v.wait_ready()
        s = v.sample_region(4 * N + 10, 5 * N - 3, 20, 9, step=1)
        xs = 4 * N + 10 + np.arange(20)
        zs = 5 * N - 3 + np.arange(9)
        want = 1000 * (zs[:, None] // N) + 10 * (xs[None, :] // N) + (
            xs[None, :] % N + zs[:, None] % N) / 100
        np.testing.assert_allclose(s.height, want.astype(np.float32))
        s2 = v.sample_region(3 * N, 3 * N, 8, 8, step=8)  # coarse level, beyond the ring
        assert s2.height[0, 0] == -7.0  # block (3, 3) is outside the 3x3 ring: dummy
        assert s2.height[2, 2] == 1000 * 4 + 10 * 4
        np.testing.assert_array_equal(s2.normal[0, 0], [0, 1, 0])


def test_revision_and_changes_since(store):
    with TerrainView(store, k=3, threshold=0, prefetch=False) as v:
        v.update(_pos(5, 5))
        v.wait_ready()
        r0 = v.revision
        assert r0 == 9 and set(v.changes_since(0)) == set(v.ring_ids())
        assert v.changes_since(r0) == []
        v.update(_pos(6, 5))
        v.wait_ready()
        changed = set(v.changes_since(r0))
        assert changed == {(4, z) for z in (4, 5, 6)} | {(7, z) for z in (4, 5, 6)}


def test_corrupt_block_is_reported_and_served_as_dummy(store, tmp_path):
    import sqlite3

    con = sqlite3.connect(store.path)
    con.execute("UPDATE blocks SET crc = crc + 1 WHERE bx = 5 AND bz = 5")
    con.commit()
    con.close()
    with TerrainView(store, k=3, threshold=0) as v:
        v.update(_pos(5, 5))
        v.wait_ready()
        assert v.block(5, 5) is v.dummy
        assert "block (5, 5)" in v.errors[(5, 5)]
        assert v.block(4, 5).height[0, 0] == 5040


def test_view_memory_is_the_ring(store):
    with TerrainView(store, k=5, spare_blocks=0) as v:
        v.update(_pos(6, 6))
        v.wait_ready()
        assert v.nbytes == 26 * N * N * 17


def test_invalidate_reloads_changed_blocks(store):
    with TerrainView(store, k=3, threshold=0) as v:
        v.update(_pos(5, 5))
        v.wait_ready()
        v.update(_pos(5, 5))
        rev = v.revision
        b = _block(5, 5)
        b.height += 0.5
        store.write_block(b)
        v.invalidate([(5, 5)])
        ch = v.update(_pos(5, 5))
        assert ch.dropped == [(5, 5)] and v.block(5, 5) is v.dummy
        v.wait_ready()
        ch = v.update(_pos(5, 5))
        assert ch.loaded == [(5, 5)]
        assert v.block(5, 5).height[0, 0] == 5050.5
        assert v.changes_since(rev) == [(5, 5)]


@pytest.mark.parametrize("x0,z0,w,h,step", [(-20, -7, 30, 25, 3), (150, 170, 20, 19, 5),
                                            (17, 33, 40, 1, 1), (0, 0, 7, 9, 16)])
def test_sample_region_matches_per_vertex_lookup(store, x0, z0, w, h, step):
    with TerrainView(store, k=NB * 2 + 1, threshold=0) as v:
        v.update(_pos(6, 6))
        assert v.wait_ready()
        s = v.sample_region(x0, z0, w, h, step)
        for j in range(h):
            for i in range(w):
                x, z = x0 + i * step, z0 + j * step
                if 0 <= x < v.size and 0 <= z < v.size:
                    blk = v.block(x // N, z // N)
                    want = (blk.height[z % N, x % N], blk.material[z % N, x % N])
                else:
                    want = (-7.0, 0)
                assert (s.height[j, i], s.material[j, i]) == want, (i, j)


def test_height_at_interpolates_in_world_units(store):
    with TerrainView(store, k=3, threshold=0, spacing=2.0) as v:
        v.update((5.5 * N * 2, 0.0, 5.5 * N * 2))
        v.wait_ready()
        x, z = 5 * N + 3, 5 * N + 4  # vertex indices
        h00 = v.block(5, 5).height[4, 3]
        assert v.height_at(x * 2.0, z * 2.0) == pytest.approx(h00)
        assert v.height_at(x * 2.0 + 1.0, z * 2.0) == pytest.approx(h00 + 0.005, abs=1e-3)
        assert v.height_at(-50.0, 3.0) == -7.0  # outside the world: the dummy
