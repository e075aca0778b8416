"""`terra worldgen --out`: the store equals the in-memory world; resume and errors via the CLI."""

from __future__ import annotations

import json

import numpy as np

from engine.world import Terrain, WorldStore
from game.cli import main


def test_worldgen_out_equals_generate_world(tmp_path, capsys):
    from engine.terrain import default_recipe, generate_world

    out = tmp_path / "w.terra"
    argv = ["worldgen", "--size", "300", "--seed", "7", "--out", str(out), "--workers", "1",
            "--block-size", "64", "--tile-blocks", "2", "--codec", "f32", "--no-progress",
            "--json"]
    assert main(argv) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["tiles"] == 9 and info["tiles_generated"] == 9
    assert 0 < info["bytes_per_vertex"] < 20
    world = generate_world(default_recipe(300, 7))
    with Terrain.open(out) as t:
        h = t.store.header
        assert (h.size, h.block_size, h.seed, h.recipe["seed"]) == (300, 64, 7, 7)
        r = t.read_region(0, 0, 300, 300)
    np.testing.assert_array_equal(r.height, world.height)
    np.testing.assert_array_equal(r.material, world.material)
    assert np.abs(r.normal - world.normal).max() < 1e-3
    assert main(argv) == 0  # again: everything is resumed, nothing generated
    assert json.loads(capsys.readouterr().out)["tiles_generated"] == 0


def test_worldgen_out_refuses_other_world_and_bad_options(tmp_path, capsys):
    out = tmp_path / "w.terra"
    base = ["worldgen", "--size", "130", "--out", str(out), "--workers", "1", "--no-progress",
            "--block-size", "64"]
    assert main(base + ["--seed", "1"]) == 0
    capsys.readouterr()
    assert main(base + ["--seed", "2"]) == 2
    err = capsys.readouterr().err
    assert "seed: 1 != 2" in err and "--overwrite" in err and len(err.splitlines()) == 1
    assert main(base + ["--seed", "2", "--overwrite"]) == 0
    with WorldStore.open(out) as s:
        assert s.header.seed == 2
    assert main(base + ["--block-size", "100", "--overwrite"]) == 2
    assert "power of two" in capsys.readouterr().err


def test_worldgen_out_on_a_dask_cluster_equals_local(tmp_path, capsys):
    from distributed import LocalCluster

    args = ["worldgen", "--size", "200", "--block-size", "64", "--tile-blocks", "1",
            "--no-progress", "--codec", "f32"]
    assert main(args + ["--out", str(tmp_path / "local.terra"), "--workers", "1"]) == 0
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster:
        assert main(args + ["--out", str(tmp_path / "dask.terra"), "--scheduler",
                            cluster.scheduler_address]) == 0
    with WorldStore.open(tmp_path / "local.terra") as a, WorldStore.open(tmp_path / "dask.terra") as b:
        assert a.block_ids() == b.block_ids() and len(a.block_ids()) == 16
        for bid in a.block_ids():
            assert a.read_blob(*bid) == b.read_blob(*bid)  # byte-identical blobs


def test_worldgen_scheduler_without_dask_names_the_extra(tmp_path, capsys, monkeypatch):
    """Without dask installed, --scheduler is one `terra worldgen: error:` line naming the
    extra to install, exit 2, and no store is left behind."""
    import sys

    for name in ("dask", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)  # import of it raises ImportError
    out = tmp_path / "w.terra"
    rc = main(["worldgen", "--size", "130", "--block-size", "64", "--no-progress", "--out",
               str(out), "--scheduler", "tcp://127.0.0.1:8786"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1, err
    assert err.startswith("terra worldgen: error: --scheduler needs Dask")
    assert "pip install 'terra[dist]'" in err and "make bench" in err
    assert not out.exists()
