"""`terra replay FILE --out`: a recording rendered headless, a frame every --every ticks, to
PNGs or a video at the recording's speed, from its own camera or a named one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from game.cli import main
from game.scene import DEFAULT_CONFIG

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def mesh_recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("render") / "m.replay"
    assert main(["record", "--scene", "mesh", "--ticks", "24", "--out", str(out)]) == 0
    return out


def _frames(folder: Path) -> list[np.ndarray]:
    return [np.asarray(Image.open(p)) for p in sorted(folder.glob("frame_*.png"))]


def test_frames_every_n_ticks_follow_the_recorded_camera(mesh_recording, tmp_path, capsys):
    out = tmp_path / "frames"
    assert main(["replay", str(mesh_recording), "--out", str(out), "--every", "8",
                 "--size", "64x36"]) == 0
    assert "rendered 3 frames of ticks 0..23 (7.5 frames a second)" in capsys.readouterr().out
    frames = _frames(out)
    assert len(frames) == 3 and frames[0].shape == (36, 64, 3)
    assert not np.array_equal(frames[0], frames[2])  # the flyover moved the camera


def test_to_ends_the_frames_at_a_tick_and_a_video_plays_at_its_speed(mesh_recording, tmp_path,
                                                                    capsys):
    pytest.importorskip("imageio_ffmpeg")
    video = tmp_path / "r.mp4"
    assert main(["replay", str(mesh_recording), "--out", str(video), "--to", "10",
                 "--size", "64x36"]) == 0
    assert "rendered 6 frames of ticks 0..10 (30 frames a second)" in capsys.readouterr().out
    import imageio.v2 as imageio

    with imageio.get_reader(video) as reader:
        assert reader.get_meta_data()["fps"] == 30
        assert sum(1 for _ in reader) == 6


@pytest.mark.parametrize("argv, why", [
    (["--out", "x.gif"], "give a directory, a .png file or an .mp4 file"),
    (["--camera", "river"], "--camera NAME needs --out"),
    (["--out", "f", "--camera", "river"], "mesh scene has no named cameras"),
    (["--out", "f", "--to", "24"], "has ticks 0..23"),
    (["--out", "f", "--every", "0"], "--every"),
    (["--out", "f", "--verify", "--dump", "d"], "cannot be combined"),
])
def test_bad_render_arguments(mesh_recording, tmp_path, capsys, argv, why):
    argv = [str(tmp_path / a) if a in ("f", "d", "x.gif") else a for a in argv]
    capsys.readouterr()
    assert main(["replay", str(mesh_recording), "--size", "64x36", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("terra replay: error: ") and err.count("\n") == 1 and why in err, err


@pytest.mark.slow
def test_a_named_camera_changes_the_view_not_the_simulation(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(DEFAULT_CONFIG, "world_size", 257)
    monkeypatch.setitem(DEFAULT_CONFIG, "clipmap_n", 31)
    monkeypatch.setitem(DEFAULT_CONFIG, "clipmap_levels", 2)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    rec = tmp_path / "w.replay"
    assert main(["record", "--ticks", "12", "--out", str(rec)]) == 0
    own, named = tmp_path / "own", tmp_path / "named"
    for out, extra in ((own, []), (named, ["--camera", "overview"])):
        # exit 0: the hashes checked on the way match, so the view left the simulation alone
        assert main(["replay", str(rec), "--out", str(out), "--every", "6", "--size", "64x36",
                     "--verify", *extra]) == 0
    a, b = _frames(own), _frames(named)
    assert len(a) == len(b) == 2
    assert np.abs(a[1].astype(int) - b[1].astype(int)).mean() > 5


@pytest.mark.gl
def test_a_rendered_video_plays_at_the_simulations_speed(tmp_path, capsys):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio

    video = tmp_path / "r.mp4"
    assert main(["render", "--scene", "mesh", "--frames", "3", "--ticks-per-frame", "20",
                 "--size", "64x36", "--out", str(video), "--no-entry-point-mods"]) == 0
    with imageio.get_reader(video) as reader:  # 60 ticks a second, 20 ticks a frame
        assert reader.get_meta_data()["fps"] == 3
        assert sum(1 for _ in reader) == 3


def test_frames_of_one_instant_play_at_30_frames_a_second():
    from game.commands.render import video_rate

    assert video_rate(60.0, 10) == 6.0 and video_rate(60.0, 1) == 60.0
    assert video_rate(60.0, 0) == 30.0
