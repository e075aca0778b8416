"""Signals end worldgen cleanly: SIGTERM (or the parent dying) leaves no worker processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest


def _children(pid: int) -> set[int]:
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _start(tmp_path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "game", "worldgen", "--size", "4097", "--out",
         str(tmp_path / "w.terra"), "--workers", "2", "--block-size", "64", "--tile-blocks", "2",
         "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_workers(proc: subprocess.Popen) -> set[int]:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        kids = _children(proc.pid)
        if len(kids) >= 2:  # the spawn helper and at least one worker
            time.sleep(1.0)
            return _children(proc.pid)
        time.sleep(0.1)
    raise AssertionError("worldgen never started its workers")


def _gone(pids: set[int], within: float = 20.0) -> set[int]:
    deadline = time.monotonic() + within
    left = pids
    while left and time.monotonic() < deadline:
        left = {p for p in left if _alive(p)}
        time.sleep(0.1)
    return left


@pytest.mark.slow
@pytest.mark.parametrize("how", ["sigterm", "sigkill"])
def test_no_orphan_workers(tmp_path, how):
    proc = _start(tmp_path)
    try:
        workers = _wait_for_workers(proc)
        proc.send_signal(signal.SIGTERM if how == "sigterm" else signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
        assert not _gone(workers), "worker processes outlived worldgen"
        if how == "sigterm":
            assert proc.returncode == 130 and "Traceback" not in err
            assert err.strip().splitlines()[-1] == "terra worldgen: interrupted"
    finally:
        if proc.poll() is None:
            proc.kill()
        for pid in _children(proc.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
