"""`terra sph bench` and `terra sph scene`: JSON shapes, video, errors."""

from __future__ import annotations

import json

import pytest

from game.cli import main

pytestmark = pytest.mark.opencl


def test_bench_json(capsys):
    """bench --json prints particles, grid, device and a positive rate."""
    assert main(["sph", "bench", "--particles", "2048", "--grid", "atomic", "--substeps", "1",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"particles", "grid", "device", "particle_steps_per_s"}
    assert out["particles"] == 2048 and out["grid"] == "atomic"
    assert out["particle_steps_per_s"] > 0


def test_dambreak_json_and_video(capsys, tmp_path):
    """scene dambreak --json gives L, H, g and the t/front series; --video writes frames."""
    video = tmp_path / "db.mp4"
    assert main(["sph", "scene", "dambreak", "--steps", "3", "--json", "--video", str(video)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"L", "H", "g", "t", "front", "ticks", "martin_moyce"}
    assert out["ticks"] == 3 and isinstance(out["martin_moyce"], dict)
    assert out["L"] == 0.1 and out["H"] == 0.2 and out["g"] == 9.81
    assert len(out["t"]) == len(out["front"]) == 3
    assert out["front"][0] >= out["L"] * 0.99
    import imageio.v2 as imageio

    reader = imageio.get_reader(str(video))
    first = reader.get_data(0)
    assert first.ndim == 3 and first.shape[2] == 3 and first.std() > 0  # particles drawn
    assert reader.count_frames() == 3
    reader.close()


def test_hydrostatic_json(capsys):
    """scene hydrostatic --json reports the density and energy measures."""
    assert main(["sph", "scene", "hydrostatic", "--steps", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scene"] == "hydrostatic" and out["nonfinite"] == 0
    assert 900 < out["mean_density"] < 1100


def test_unknown_scene_is_one_line_error(capsys):
    """A bad scene name exits 2 with a message naming the choices."""
    assert main(["sph", "scene", "waterfall", "--steps", "1"]) == 2
    err = capsys.readouterr().err
    assert "waterfall" in err and "dambreak" in err and "Traceback" not in err
