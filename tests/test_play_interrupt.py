"""Ctrl-C in a window: `terra play --record` still writes a replay that verifies, and
`terra demo --frames N` stops after N frames (needs Xvfb for a display)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.skipif(shutil.which("Xvfb") is None,
                                                   reason="needs Xvfb (apt-get install xvfb)")]


def _terra(display, *args, **kw) -> subprocess.Popen:
    env = {**os.environ, "DISPLAY": display}
    env.pop("WAYLAND_DISPLAY", None)
    return subprocess.Popen([sys.executable, "-m", "game", *args], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


@pytest.mark.parametrize("second", [None, 0.05], ids=["once", "twice 50 ms apart"])
def test_ctrl_c_during_play_record_keeps_the_recording(display, tmp_path, second):
    out = tmp_path / "live.replay"
    proc = _terra(display, "play", "--size", "160x90", "--scene", "mesh", "--record", str(out))
    assert proc.stdout is not None
    start = proc.stdout.readline()  # the start line: the app runs
    assert start.startswith("terra play:"), (start, proc.communicate())
    time.sleep(1.5)  # some frames; no timing is asserted
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    if second is not None:  # a second Ctrl-C while the first one's recording is saved
        time.sleep(second)
        proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in stderr, stderr
    assert "Abort" not in stderr and "recorded" in stdout and out.exists()
    res = subprocess.run([sys.executable, "-m", "game", "replay", str(out), "--verify"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "verified" in res.stdout, res.stderr


def test_demo_frames_is_honoured_in_a_window(display):
    proc = _terra(display, "demo", "--frames", "3", "--size", "160x90", "--scene", "mesh")
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
