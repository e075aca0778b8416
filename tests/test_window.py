"""The GLFW window path (same render code as headless), under a virtual X display."""

import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

pytestmark = [pytest.mark.gl, pytest.mark.slow]


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="needs xvfb-run (apt-get install xvfb)")
def test_play_in_a_window_shows_sky_and_terrain(tmp_path):
    shot, replay = tmp_path / "play.png", tmp_path / "live.replay"
    res = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 640x480x24", sys.executable, "-m", "game.cli", "play",
         "--frames", "10", "--size", "160x100", "--screenshot", str(shot), "--record", str(replay),
         "--snapshot-every", "4", "--no-entry-point-mods", "--set", "sph.enabled=false"],
        capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "preset low (llvmpipe is a software renderer; --preset to choose)" in res.stdout or \
        "llvmpipe" not in res.stdout, res.stdout  # chosen from the renderer
    ticks = int(re.search(r"recorded (\d+) ticks", res.stdout).group(1))  # type: ignore[union-attr]
    assert ticks >= 8 and f", {ticks // 4} snapshots of " in res.stdout, res.stdout
    res = subprocess.run([sys.executable, "-m", "game.cli", "replay", str(replay), "--verify"],
                         capture_output=True, text=True)
    assert res.returncode == 0 and "verified" in res.stdout, res.stderr
    # a live recording seeks like a scripted one: from its last snapshot, to the same state
    last = ticks - 1
    seek = _replay_state(replay, last)
    snapshots = replay.with_name(replay.name + ".snapshots")
    snapshots.rename(tmp_path / "moved")
    full = _replay_state(replay, last)
    start = int(re.search(r"from the snapshot of tick (\d+)", seek[0]).group(1))  # type: ignore[union-attr]
    assert last - 4 <= start < last, seek[0]
    assert "from the first tick" in full[0] and seek[1] == full[1]
    img = np.asarray(Image.open(shot)).astype(float)
    top, bottom = img[:10].mean(axis=(0, 1)), img[-10:].mean(axis=(0, 1))
    assert top[2] > top[0] + 10, "sky (bluish) at the top"
    assert abs(bottom - top).sum() > 30, "terrain differs from sky at the bottom"


def _replay_state(replay, tick):  # type: ignore[no-untyped-def]
    """`terra replay --to TICK`'s first line and its state line."""
    res = subprocess.run([sys.executable, "-m", "game.cli", "replay", str(replay), "--to",
                          str(tick)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    return lines[0], next(ln for ln in lines if ln.startswith("state "))


def test_play_without_display_is_one_clear_line():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    res = subprocess.run([sys.executable, "-m", "game.cli", "play"], capture_output=True,
                         text=True, env=env)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "no display" in res.stderr and "terra render" in res.stderr
