"""Tiled world generation into the store: equals the direct result, resumes, Dask path."""

from __future__ import annotations

import numpy as np
import pytest

from engine.world import StoreFormatError, Terrain, WorldStore
from engine.world.tiled_gen import generate_into_store
from tests.world_fakes import fake_tile

SIZE, BS, TB = 200, 32, 2  # 7 x 7 blocks, 4 x 4 tiles, partial edge tiles
RECIPE = {"seed": 3, "name": "test"}


def _gen(path, **kw):
    kw = {"recipe": RECIPE, "seed": 3, "block_size": BS, "tile_blocks": TB, "codec": "f32",
          "workers": 1, "tile_fn": fake_tile, "progress": False} | kw
    return generate_into_store(path, SIZE, **kw)


def _blocks(path) -> dict:
    with WorldStore.open(path) as s:
        assert s.verify() == []
        return {bid: s.read_block(*bid) for bid in s.block_ids()}


def _assert_same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for bid in a:
        for f in ("height", "normal", "material"):
            np.testing.assert_array_equal(getattr(a[bid], f), getattr(b[bid], f), err_msg=str(bid))


def test_tiled_store_equals_direct_generation(tmp_path):
    r = _gen(tmp_path / "w.terra")
    assert (r.tiles_total, r.tiles_generated) == (16, 16)
    direct = fake_tile(RECIPE, 0, 0, SIZE, SIZE)
    with Terrain.open(tmp_path / "w.terra") as t:
        reg = t.read_region(0, 0, SIZE, SIZE)
        assert t.store.get_meta("worldgen_complete") == "1"
        assert t.store.header.recipe == RECIPE
    np.testing.assert_array_equal(reg.height, direct.height)
    np.testing.assert_array_equal(reg.material, direct.material)
    assert np.abs(reg.normal - direct.normal).max() < 1e-3


def test_interrupted_worldgen_resumes_to_the_same_store(tmp_path):
    _gen(tmp_path / "full.terra")

    def stop_after_5(done, total):
        if done == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _gen(tmp_path / "part.terra", on_tile=stop_after_5)
    with WorldStore.open(tmp_path / "part.terra") as s:
        assert len(s.block_ids()) < 49
        assert s.get_meta("worldgen_complete") is None
    r = _gen(tmp_path / "part.terra")
    assert (r.tiles_done_before, r.tiles_generated) == (5, 11)
    _assert_same(_blocks(tmp_path / "part.terra"), _blocks(tmp_path / "full.terra"))
    r = _gen(tmp_path / "part.terra")  # a finished world: nothing to do
    assert r.tiles_generated == 0


KILLED_RUN = f"""
import sys, time
from engine.world.tiled_gen import generate_into_store
from tests.world_fakes import fake_tile
def tick(done, total):
    print(done, flush=True)
    time.sleep(0.05)
generate_into_store(sys.argv[1], {SIZE}, recipe={RECIPE!r}, seed=3, block_size={BS},
                    tile_blocks={TB},
                    codec="f32", workers=1, tile_fn=fake_tile, progress=False, on_tile=tick)
"""


def test_worldgen_killed_with_sigkill_resumes(tmp_path):
    import os
    import signal
    import subprocess
    import sys

    from engine.paths import ROOT

    _gen(tmp_path / "full.terra")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", KILLED_RUN, str(tmp_path / "part.terra")],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for line in proc.stdout:
            if int(line) >= 6:
                break
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read()
    r = _gen(tmp_path / "part.terra")
    assert 6 <= r.tiles_done_before < 16
    assert r.tiles_done_before + r.tiles_generated == 16
    _assert_same(_blocks(tmp_path / "part.terra"), _blocks(tmp_path / "full.terra"))


def test_resume_refuses_a_different_world(tmp_path):
    _gen(tmp_path / "w.terra")
    with pytest.raises(StoreFormatError, match="seed: 3 != 4"):
        _gen(tmp_path / "w.terra", seed=4)
    _gen(tmp_path / "w.terra", seed=4, overwrite=True)


def test_process_pool_gives_the_same_store(tmp_path):
    _gen(tmp_path / "a.terra")
    _gen(tmp_path / "b.terra", workers=2)
    _assert_same(_blocks(tmp_path / "a.terra"), _blocks(tmp_path / "b.terra"))


def test_dask_local_cluster_gives_the_same_store(tmp_path):
    from distributed import LocalCluster

    _gen(tmp_path / "a.terra")
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster:
        r = _gen(tmp_path / "b.terra", scheduler=cluster.scheduler_address, workers=None)
    assert r.tiles_generated == 16
    _assert_same(_blocks(tmp_path / "a.terra"), _blocks(tmp_path / "b.terra"))


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    from engine.errors import TerraError

    with pytest.raises(TerraError, match="cannot reach Dask scheduler tcp://127.0.0.1:1"):
        _gen(tmp_path / "w.terra", scheduler="tcp://127.0.0.1:1", connect_timeout=1)
