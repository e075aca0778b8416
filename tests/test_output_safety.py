"""Every output is whole or absent: a full disk, an encoder failure or a signal leaves the
previous file byte-identical and says why in one line."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from game.cli import main


@pytest.fixture
def ffmpeg():
    return pytest.importorskip("imageio_ffmpeg")


def _full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def _temporaries_on_a_full_disk(monkeypatch):
    """Make atomic_path's temporary file a link to /dev/full: the writer (ffmpeg too) gets ENOSPC."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    real = tempfile.mkstemp

    def mkstemp(*args, **kwargs):
        fd, name = real(*args, **kwargs)
        os.close(fd)
        os.unlink(name)
        os.symlink("/dev/full", name)
        return os.open(os.devnull, os.O_RDONLY), name

    monkeypatch.setattr("engine.atomic.tempfile.mkstemp", mkstemp)


def _one_error_line(err: str, cmd: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith(f"terra {cmd}: error:")]
    assert len(errors) == 1, err
    assert "Traceback" not in err and "Broken pipe" not in err, err
    return errors[0]


# -- render --out x.mp4 -----------------------------------------------------------------

@pytest.mark.gl
def test_render_video_on_a_full_disk_is_one_line_and_keeps_the_old_file(tmp_path, monkeypatch,
                                                                      capsys, ffmpeg):
    out = tmp_path / "x.mp4"
    out.write_bytes(b"the previous video")
    _temporaries_on_a_full_disk(monkeypatch)
    assert main(["render", "--scene", "mesh", "--size", "32x18", "--frames", "2",
                 "--out", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err, "render")
    assert "No space left on device" in line and "unchanged" in line
    assert out.read_bytes() == b"the previous video"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mp4"]


@pytest.mark.gl
def test_odd_render_size_is_padded_to_a_playable_video(tmp_path, capsys, ffmpeg):
    import imageio.v3 as iio

    out = tmp_path / "odd.mp4"
    assert main(["render", "--scene", "mesh", "--size", "33x17", "--frames", "2",
                 "--out", str(out)]) == 0
    assert "padding the 33x17 frames to 34x18" in capsys.readouterr().err
    frames = iio.imread(out)
    assert frames.shape == (2, 18, 34, 3)


def test_a_video_without_its_index_is_not_renamed_into_place(tmp_path, monkeypatch, ffmpeg):
    """ffmpeg exiting 0 over a cut-short file (its write error swallowed) is still a failure."""
    from engine.errors import TerraError
    from engine.video import VideoWriter
    from game.headless import write_outputs

    real_close = VideoWriter.close

    def close_then_cut(self):
        real_close(self)
        data = self.path.read_bytes()
        moov = data.find(b"moov") - 4
        self.path.write_bytes(data[:moov] if moov > 0 else data[: len(data) // 2])
        from engine.video import check_mp4

        check_mp4(self.path)

    monkeypatch.setattr(VideoWriter, "close", close_then_cut)
    out = tmp_path / "v.mp4"
    out.write_bytes(b"old")
    with pytest.raises(TerraError, match="incomplete video"):
        write_outputs([np.zeros((16, 16, 3), np.uint8)] * 2, out)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]


def test_check_mp4_refuses_a_cut_file_and_accepts_a_whole_one(tmp_path, ffmpeg):
    from engine.errors import TerraError
    from engine.video import check_mp4
    from game.headless import write_outputs

    out = tmp_path / "w.mp4"
    write_outputs([np.full((16, 16, 3), 40 * i, np.uint8) for i in range(3)], out)
    check_mp4(out)
    data = out.read_bytes()
    for cut in (len(data) - 1, len(data) // 2, 7, 0):
        (tmp_path / "c.mp4").write_bytes(data[:cut])
        with pytest.raises(TerraError, match="incomplete video"):
            check_mp4(tmp_path / "c.mp4")


def test_ffmpeg_failing_mid_write_names_its_cause_not_the_pipe(tmp_path, monkeypatch, ffmpeg):
    """A broken pipe to ffmpeg is reported as ffmpeg's own reason."""
    from engine.errors import TerraError
    from game.headless import write_outputs

    _temporaries_on_a_full_disk(monkeypatch)
    frames = [np.random.default_rng(i).integers(0, 255, (64, 64, 3), np.uint8) for i in range(60)]
    with pytest.raises(TerraError) as info:
        write_outputs(frames, tmp_path / "v.mp4")
    text = str(info.value)
    assert "No space left on device" in text and "\n" not in text and "pipe" not in text.lower()
    assert list(tmp_path.iterdir()) == []


# -- sph --video --------------------------------------------------------------------------

@pytest.mark.opencl
def test_sph_video_on_a_full_disk_is_one_line_naming_enospc(tmp_path, monkeypatch, capfd, ffmpeg):
    """It used to be 11 lines of ffmpeg output and a broken pipe."""
    video = tmp_path / "db.mp4"
    video.write_bytes(b"the previous video")
    _temporaries_on_a_full_disk(monkeypatch)
    assert main(["sph", "scene", "dambreak", "--steps", "3", "--video", str(video)]) == 2
    captured = capfd.readouterr()
    line = _one_error_line(captured.err, "sph scene")
    assert "No space left on device" in line and "unchanged" in line
    assert "ffmpeg" not in captured.err.replace(line, "")  # nothing of ffmpeg's own output
    assert video.read_bytes() == b"the previous video"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["db.mp4"]


# -- play --screenshot --------------------------------------------------------------------

class _Window:
    """What _screenshot reads of a window: its size and its framebuffer."""

    size = (8, 4)

    class screen:  # noqa: N801 - the attribute name of a moderngl window
        @staticmethod
        def read(viewport, components):
            return bytes(range(8 * 4 * 3))


def test_screenshot_on_a_full_disk_keeps_the_old_png(tmp_path, monkeypatch):
    from PIL import Image

    from engine.errors import TerraError
    from game.commands.play import _screenshot

    out = tmp_path / "shot.png"
    Image.new("RGB", (3, 3), "red").save(out)
    before = out.read_bytes()
    real_save = Image.Image.save

    def half_then_full(self, fp, *args, **kwargs):  # writes a little, then the disk is full
        real_save(self, fp, *args, **kwargs)
        if hasattr(fp, "truncate"):
            fp.truncate(10)
        _full()

    monkeypatch.setattr(Image.Image, "save", half_then_full)
    with pytest.raises(TerraError) as info:
        _screenshot(_Window(), out)
    assert "No space left on device" in str(info.value) and "\n" not in str(info.value)
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot.png"]
    monkeypatch.undo()
    _screenshot(_Window(), out)  # and a working disk replaces it
    assert Image.open(out).size == (8, 4)


# -- a replay's text after `end` ----------------------------------------------------------

@pytest.mark.parametrize("tail", ["h 3 world=0\n", "\n\nanything\n", "end 0 0\n"])
def test_text_after_a_replays_end_line_is_refused_naming_its_line(tmp_path, tail, capsys):
    from engine.replay import Recording, ReplayError

    path = tmp_path / "r.replay"
    Recording(seed=1, config={}, ticks=0).save(path)
    end_line = path.read_text().splitlines().index(next(
        line for line in path.read_text().splitlines() if line.startswith("end ")))
    Recording.load(path)  # whole, it loads
    path.write_text(path.read_text() + tail)
    extra = end_line + 2 + next(i for i, line in enumerate(tail.splitlines()) if line.strip())
    with pytest.raises(ReplayError, match=rf"r.replay:{extra}: text after the 'end' line"):
        Recording.load(path)
    assert main(["replay", str(path), "--verify"]) == 2
    _one_error_line(capsys.readouterr().err, "replay")


def test_blank_lines_after_end_are_not_content(tmp_path):
    from engine.replay import Recording

    path = tmp_path / "r.replay"
    Recording(seed=1, config={}, ticks=0).save(path)
    path.write_text(path.read_text() + "\n  \n")
    assert not Recording.load(path).modified


# -- assets build under SIGTERM -----------------------------------------------------------

_KILLED_BUILD = r"""
import os, signal, sys

import numpy as np
from PIL import Image

where = sys.argv.pop(1)


def stop():  # SIGTERM to this process in the middle of a file's write
    os.kill(os.getpid(), signal.SIGTERM)


real_savetxt, calls = np.savetxt, []


def savetxt(f, *args, **kwargs):
    real_savetxt(f, *args, **kwargs)
    calls.append(1)
    if where == "obj" and len(calls) == 2:  # the fir's OBJ, after its first vertices
        f.flush()
        stop()


np.savetxt = savetxt
Image.init()
real_png = Image.SAVE["PNG"]


def save_png(im, fp, filename, *args):
    if where == "png":  # the first texture, after its PNG signature
        fp.write(b"\x89PNG\r\n\x1a\n")
        fp.flush()
        stop()
    real_png(im, fp, filename, *args)


Image.SAVE["PNG"] = save_png
from game.cli import main

sys.exit(main())
"""


@pytest.mark.parametrize("where", ["obj", "png"])
def test_sigterm_during_assets_build_leaves_only_whole_files(tmp_path, where):
    """A kill mid-write used to leave a truncated OBJ or PNG under the model's name."""
    import shutil
    import subprocess
    import sys

    from engine.paths import ASSETS

    models = ASSETS / "models"
    out = tmp_path / "models"
    for name in ("fir", "bush"):  # the previous build, which the interrupted one rewrites
        shutil.copytree(models / name, out / name)
    (out / "fir" / "needles.png").unlink()  # one the build writes anew
    script = tmp_path / "killed_build.py"
    script.write_text(_KILLED_BUILD)
    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, str(script), where, "assets", "build", "--out",
                           str(out), "--only", "fir", "bush"], capture_output=True, text=True,
                          timeout=120, cwd=root, env=env)
    assert proc.returncode == 130, proc.stderr
    assert "Traceback" not in proc.stderr
    written = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
    assert all(not p.name.startswith(".") for p in written), written  # no temporaries left
    for rel in written:  # the same seed: a complete new version is the same bytes
        assert (out / rel).read_bytes() == (models / rel).read_bytes(), rel
    assert len(written) >= 7


# -- obj info --root: no file contents in warnings, nothing outside the root ---------------

_TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def test_obj_warnings_never_echo_a_non_obj_files_lines(tmp_path, capsys):
    """`mtllib` naming a system file under a wide --root printed that file line by line."""
    secret = tmp_path / "etc" / "passwd"
    secret.parent.mkdir()
    secret.write_text("".join(f"user{i}:hunter2:{i}:{i}:Some One:/home/u{i}:/bin/sh\n"
                              for i in range(30)))
    model = tmp_path / "m" / "m.obj"
    model.parent.mkdir()
    model.write_text("mtllib ../etc/passwd\n" + _TRIANGLE + "token:hunter2:zz\n")
    assert main(["obj", "info", str(model), "--root", str(tmp_path)]) == 0
    out = capsys.readouterr()
    text = out.out + out.err
    assert "hunter2" not in text and "user1" not in text and "/bin/sh" not in text, text
    assert "passwd:1: a line that is not MTL syntax skipped" in text
    assert "m.obj:6: a line that is not OBJ syntax skipped" in text
    assert len(text.splitlines()) < 15  # the rest counted, not listed


def test_a_model_outside_its_root_is_refused(tmp_path, capsys):
    model = tmp_path / "m.obj"
    model.write_text(_TRIANGLE)
    (tmp_path / "root").mkdir()
    assert main(["obj", "info", str(model), "--root", str(tmp_path / "root")]) == 2
    line = _one_error_line(capsys.readouterr().err, "obj info")
    assert "not under its asset root" in line


def test_a_link_inside_the_root_cannot_reach_outside_it(tmp_path, capsys):
    outside = tmp_path / "outside.mtl"
    outside.write_text("newmtl secret\nKd 1 0 0\n")
    root = tmp_path / "root"
    root.mkdir()
    (root / "lib.mtl").symlink_to(outside)
    (root / "m.obj").write_text("mtllib lib.mtl\n" + _TRIANGLE)
    assert main(["obj", "info", str(root / "m.obj"), "--root", str(root)]) == 2
    assert "leaves the asset root" in _one_error_line(capsys.readouterr().err, "obj info")


# -- two Ctrl-C during record ---------------------------------------------------------------

_TWICE_INTERRUPTED_RECORD = r"""
import os, signal, sys

import engine.app
import engine.replay
import game.scene

second = sys.argv.pop(1)


def ctrl_c():
    os.kill(os.getpid(), signal.SIGINT)


real_build = game.scene.build_app


def build_app(*args, **kwargs):  # the first Ctrl-C at tick 30
    app = real_build(*args, **kwargs)
    app.tick_hooks.append(lambda app: ctrl_c() if app.clock.tick == 30 else None)
    return app


game.scene.build_app = build_app
# the second lands while the app closes (a Ctrl-C about 20 ms after the first) or while the
# recording is written (about 150 ms after)
# recording is written (about 150 ms after); "marker": the test sends both, once a file
# says the recording runs
if second == "marker":
    marker = sys.argv.pop(1)

    def build_app(*args, **kwargs):
        app = real_build(*args, **kwargs)
        app.tick_hooks.append(lambda app: open(marker, "a").close() if app.clock.tick == 10
                              else None)
        return app

    game.scene.build_app = build_app
else:
    where = {"close": (engine.app.App, "close"), "save": (engine.replay.Recording, "save")}
    real = getattr(*where[second])

    def interrupted_again(*args, **kwargs):
        ctrl_c()
        return real(*args, **kwargs)

    setattr(*where[second], interrupted_again)
from game.cli import main

sys.exit(main())
"""


def _record_interrupted_twice(tmp_path, second: str, gap_s: float = 0.0):
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "twice.py"
    script.write_text(_TWICE_INTERRUPTED_RECORD)
    out, marker = tmp_path / "r.replay", tmp_path / "recording"
    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    extra = [str(marker)] if second == "marker" else []
    proc = subprocess.Popen([sys.executable, str(script), second, *extra, "record", "--ticks",
                             "100000", "--scene", "mesh", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=root,
                            env=env)
    if second == "marker":
        for _ in range(1200):  # the app is built and ticking
            if marker.exists() or proc.poll() is not None:
                break
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        time.sleep(gap_s)
        proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=300)
    return proc.returncode, stdout, stderr, out, root, env


@pytest.mark.parametrize("second", ["close", "save"])
def test_a_second_ctrl_c_while_recording_stops_loses_nothing(tmp_path, second):
    _check_interrupted_record(*_record_interrupted_twice(tmp_path, second))


@pytest.mark.slow
@pytest.mark.parametrize("gap_s", [0.02, 0.15])
def test_two_ctrl_c_apart_during_record_keep_a_verifying_recording(tmp_path, gap_s):
    _check_interrupted_record(*_record_interrupted_twice(tmp_path, "marker", gap_s))


def _check_interrupted_record(returncode, stdout, stderr, out, root, env):
    import subprocess
    import sys

    proc = subprocess.CompletedProcess([], returncode, stdout, stderr)
    assert proc.returncode == 130, proc.stderr
    assert "Traceback" not in proc.stderr and "Abort" not in proc.stderr, proc.stderr
    assert "before the interruption" in proc.stdout
    assert out.exists()
    check = subprocess.run([sys.executable, "-m", "game", "replay", str(out), "--verify"],
                           capture_output=True, text=True, timeout=300, cwd=root, env=env)
    assert check.returncode == 0, check.stdout + check.stderr


def test_a_failing_release_does_not_stop_the_others(tmp_path):
    from engine.app import App

    released = []
    app = App()
    app.on_close(lambda: released.append("first registered"))
    app.on_close(lambda: (_ for _ in ()).throw(RuntimeError("GL context lost")))
    app.on_close(lambda: released.append("last registered"))
    with pytest.raises(RuntimeError, match="GL context lost"):
        app.close()
    assert released == ["last registered", "first registered"]
    assert not app.closers
