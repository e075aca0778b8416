"""Outputs are written to a temporary name and renamed: a failed write leaves no partial file."""

from __future__ import annotations

import errno

import numpy as np
import pytest

from engine.atomic import atomic_path, atomic_write_bytes
from engine.replay import Recording
from game.headless import write_outputs


def _full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "a.txt"
    out.write_text("old")
    with pytest.raises(OSError), atomic_path(out) as tmp:
        tmp.write_text("half")
        _full()
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_png_write_failing_leaves_nothing(tmp_path, monkeypatch):
    from PIL import Image

    monkeypatch.setattr(Image.Image, "save", _full)
    with pytest.raises(OSError, match="No space"):
        write_outputs([np.zeros((4, 4, 3), np.uint8)], tmp_path / "f.png")
    assert list(tmp_path.iterdir()) == []


def test_replay_save_is_atomic(tmp_path, monkeypatch):
    out = tmp_path / "r.replay"
    rec = Recording(seed=1, config={}, ticks=0)
    rec.save(out)
    before = out.read_bytes()
    monkeypatch.setattr("os.fsync", _full)
    with pytest.raises(OSError):
        Recording(seed=2, config={}, ticks=0).save(out)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.replay"]


def test_atomic_write_gives_the_usual_file_mode(tmp_path):
    import os

    path = tmp_path / "m.txt"
    atomic_write_bytes(path, b"x")
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_video_write_failing_is_an_error_and_leaves_nothing(tmp_path, monkeypatch):
    """A full disk under ffmpeg used to leave a 0-byte .mp4 and exit 0."""
    pytest.importorskip("imageio_ffmpeg")
    from engine.errors import TerraError
    from engine.video import VideoError, VideoWriter

    def full(self, img):
        raise VideoError("No space left on device")

    monkeypatch.setattr(VideoWriter, "append", full)
    with pytest.raises(TerraError, match="cannot write the video.*No space"):
        write_outputs([np.zeros((4, 4, 3), np.uint8)], tmp_path / "v.mp4")
    assert list(tmp_path.iterdir()) == []
