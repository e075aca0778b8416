"""`terra sph bench` and `terra sph scene`: JSON shapes, video, errors."""

from __future__ import annotations

import json

import pytest

from game.cli import main

pytestmark = pytest.mark.opencl


BENCH_KEYS = {"particles", "grid", "solver", "device", "particle_steps_per_s", "dt",
              "sim_seconds_per_s"}


def test_bench_json(capsys):
    """bench --json prints particles, grid, solver, device, rates and the mean substep."""
    assert main(["sph", "bench", "--particles", "2048", "--grid", "atomic", "--substeps", "1",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == BENCH_KEYS
    assert out["particles"] == 2048 and out["grid"] == "atomic" and out["solver"] == "wcsph"
    assert out["particle_steps_per_s"] > 0 and out["sim_seconds_per_s"] > 0
    from engine.sph.bench import bench_block

    assert out["dt"] == pytest.approx(bench_block(2048)[2].dt)  # WCSPH: the fixed substep


def test_bench_dfsph_json(capsys):
    """--solver dfsph: its CFL step is much longer than WCSPH's fixed one."""
    assert main(["sph", "bench", "--particles", "1024", "--solver", "dfsph", "--substeps", "1",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == BENCH_KEYS and out["solver"] == "dfsph"
    assert out["dt"] > 1e-3 and out["sim_seconds_per_s"] > 0


@pytest.mark.slow
def test_bench_demo_json(capsys):
    """--scene demo measures the demo river's configuration with its own solver."""
    from engine.sph.demo import DEMO_WATER

    assert main(["sph", "bench", "--scene", "demo", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == BENCH_KEYS | {"scene"} and out["scene"] == "demo"
    assert out["solver"] == DEMO_WATER.solver and 0 < out["particles"] <= DEMO_WATER.particles
    assert out["sim_seconds_per_s"] > 0


@pytest.mark.parametrize("argv,needle", [
    (["bench", "--solver", "bogus"], "unknown solver 'bogus'"),
    (["bench", "--particles", "nan"], "--particles must be a positive whole number"),
    (["bench", "--particles", "-5"], "--particles must be a positive whole number"),
    (["bench", "--substeps", "1.5"], "--substeps must be a positive whole number"),
    (["bench", "--scene", "ocean"], "unknown bench scene 'ocean'"),
    (["bench", "--solver", "dfsph", "--grid", "atomic"], "sorted grid only"),
    (["scene", "hydrostatic", "--solver", "iisph"], "unknown solver 'iisph'"),
    (["scene", "hydrostatic", "--steps", "0"], "--steps must be a positive whole number"),
    (["scene", "hydrostatic", "--steps", "inf"], "--steps must be a positive whole number"),
])
def test_bad_input_is_one_line_error(capsys, argv, needle):
    """Bad values exit 2 with one line 'terra sph: error: ...', never a traceback."""
    assert main(["sph", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("terra sph: error: ") and needle in err


def test_dambreak_json_and_video(capsys, tmp_path):
    """scene dambreak --json gives L, H, g, the t/front series and the solver's step; --video."""
    video = tmp_path / "db.mp4"
    assert main(["sph", "scene", "dambreak", "--steps", "3", "--json", "--video", str(video)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"L", "H", "g", "t", "front", "solver", "dt", "sim_seconds_per_s"}
    assert out["solver"] == "wcsph" and out["dt"] == pytest.approx(1 / 6000)
    assert out["L"] == 0.1 and out["H"] == 0.2 and out["g"] == 9.81
    assert len(out["t"]) == len(out["front"]) == 3
    assert out["front"][0] >= out["L"] * 0.99
    import imageio.v2 as imageio

    reader = imageio.get_reader(str(video))
    first = reader.get_data(0)
    assert first.ndim == 3 and first.shape[2] == 3 and first.std() > 0  # particles drawn
    assert reader.count_frames() == 3
    reader.close()


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_hydrostatic_json(capsys, solver):
    """scene hydrostatic --json reports the density and energy measures, solver and step."""
    assert main(["sph", "scene", "hydrostatic", "--steps", "1", "--solver", solver,
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scene"] == "hydrostatic" and out["nonfinite"] == 0
    assert 900 < out["mean_density"] < 1100
    assert out["solver"] == solver and out["sim_seconds_per_s"] > 0
    assert out["time_s"] == pytest.approx(1 / 60) and out["dt"] > 0


def test_unknown_scene_is_one_line_error(capsys):
    """A bad scene name exits 2 with a message naming the choices."""
    assert main(["sph", "scene", "waterfall", "--steps", "1"]) == 2
    err = capsys.readouterr().err
    assert "waterfall" in err and "dambreak" in err and "Traceback" not in err
