"""Hostile mods: loops that swallow every interrupt, a disarmed or ignored alarm, loops in
calls that had no budget, threads that never end, `SystemExit` and friends, writes that
break the camera or the sun, and attempts to lower the watchdog's limits.

The cases that used to hang run as subprocesses with a generous timeout; each prints its
elapsed time (`pytest -s`), never asserted: the watchdog's hard limit is 1 s here."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import esper
import pytest

from engine.components import Camera, Sun
from game.cli import main
from game.scene import build_app

ROOT = Path(__file__).resolve().parents[1]
LIMITS = ("--set", "mods.budget_ms=50", "--set", "mods.hard_limit_s=1")

MOD = """
import math, os, signal, sys, threading, time

import esper

from engine.components import Camera, Sun
from engine.gpu.resources import Stage, Target
from engine.schedule import Phase, System


def swallow():
    while True:
        try:
            while True:
                pass
        except BaseException:
            pass


def spin():
    while True:
        pass


class Hostile(System):
    name = "hostile"
    phase = Phase.SIM
    writes = {writes}
    after = {after}

    def setup(self, app):
        {setup}

    def run(self, app, dt):
        {run}

    def state_hash(self, app):
        {state_hash}
        return None

    def teardown(self, app):
        {teardown}

    def mod_dropped(self, app, mod):
        {mod_dropped}


def prepare(gl):
    {prepare}


def mod(app):
    {register}
    app.add_system(Hostile())
    {add_pass}
"""

PASS = ('app.graph.add_pass("hostile.pass", lambda ctx: None, stage=Stage.UI, reads=("ldr",), '
        'writes=(Target("hostile_out", "rgba8"),), side_effect=True, prepare=prepare)')


def _mod(tmp_path: Path, name: str = "hostile", **parts: str) -> Path:
    body = {k: "pass" for k in ("setup", "run", "state_hash", "teardown", "mod_dropped",
                                "prepare", "register")}
    body.update(writes="()", after="()")
    body["add_pass"] = PASS if "prepare" in parts else ""
    body.update(parts)
    path = tmp_path / f"{name}.py"
    path.write_text(textwrap.dedent(MOD).format(**body))
    return path


def _terra(*args: str, timeout: float = 120) -> tuple[subprocess.CompletedProcess[str], float]:
    start = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "game.cli", *args], capture_output=True,
                         text=True, timeout=timeout, cwd=ROOT)
    elapsed = time.perf_counter() - start
    print(f"terra {args[0]}: exit {res.returncode} after {elapsed:.1f} s")
    return res, elapsed


def _render(tmp_path: Path, mod: Path, *extra: str) -> tuple[subprocess.CompletedProcess[str], float]:
    return _terra("render", "--scene", "mesh", "--size", "32x18", "--frames", "2",
                  "--ticks-per-frame", "1", "--script", "idle", "--no-entry-point-mods",
                  "--mod", str(mod), "--out", str(tmp_path / "out"), *LIMITS, *extra)


def _record(tmp_path: Path, mod: Path, *extra: str) -> tuple[subprocess.CompletedProcess[str], float]:
    return _terra("record", "--ticks", "2", "--scene", "mesh", "--input-script", "idle",
                  "--no-entry-point-mods", "--mod", str(mod), "--out", str(tmp_path / "r.replay"),
                  *LIMITS, *extra)


def _mod_lines(res: subprocess.CompletedProcess[str]) -> list[str]:
    return [ln for ln in res.stderr.splitlines() if "mod 'hostile'" in ln]


# --- a mod that will not stop ends the process: exit 3, one line ----------------------

HUNG = [
    ("render", {"register": "swallow()"}, "mod 'hostile' registration"),
    ("render", {"run": "swallow()"}, "system 'hostile'"),
    ("render", {"setup": "swallow()"}, "setup of 'hostile'"),
    ("render", {"teardown": "swallow()"}, "teardown of 'hostile'"),
    ("render", {"prepare": "swallow()"}, "building pass 'hostile.pass'"),
    ("record", {"state_hash": "swallow()"}, "state hash of 'hostile'"),
]


@pytest.mark.parametrize("command, parts, call", HUNG, ids=[c[2] for c in HUNG])
def test_a_mod_swallowing_every_interrupt_ends_the_process(tmp_path, command, parts, call):
    mod = _mod(tmp_path, **parts)
    res, _ = (_render if command == "render" else _record)(tmp_path, mod)
    assert res.returncode == 3, res.stderr
    (line,) = _mod_lines(res)
    assert line.startswith(f"terra: mod 'hostile' did not stop: {call} still running after ")
    assert "hard limit of 1 s" in line and f"{mod}:" in line  # the stack names the mod's file
    assert "Traceback" not in res.stderr


def test_a_thread_a_mod_leaves_running_does_not_keep_the_process_alive(tmp_path):
    mod = _mod(tmp_path, setup="threading.Thread(target=lambda: time.sleep(3600), "
                               "name='forever').start()")
    res, _ = _render(tmp_path, mod)
    assert res.returncode == 3, res.stderr
    assert _mod_lines(res) == ["terra: mod 'hostile' left thread 'forever' running (started in "
                               "setup of 'hostile'); exiting without it"]
    assert len(list((tmp_path / "out").glob("*.png"))) == 2  # the render itself finished


# --- interrupted at the budget although it tried not to be: dropped, the run goes on ----

EVADED = [
    ("render", {"run": "signal.setitimer(signal.ITIMER_REAL, 0)\n        spin()"},
     "system 'hostile'"),
    ("render", {"run": "signal.signal(signal.SIGALRM, signal.SIG_IGN)\n        spin()"},
     "system 'hostile'"),
    ("render", {"register": "app.settings.set('mods.budget_ms', 0)",
                "run": "signal.setitimer(signal.ITIMER_REAL, 0)\n        spin()"},
     "system 'hostile'"),
    ("render", {"prepare": "signal.setitimer(signal.ITIMER_REAL, 0)\n    spin()"},
     "pass 'hostile.pass'"),
    ("record", {"state_hash": "signal.setitimer(signal.ITIMER_REAL, 0)\n        spin()"},
     "state hash of 'hostile'"),
]


@pytest.mark.parametrize("command, parts, stage", EVADED,
                         ids=["disarmed alarm", "ignored alarm", "budget 0 from mod(app)",
                              "loop in prepare", "loop in state_hash"])
def test_a_loop_that_escapes_the_alarm_is_still_interrupted(tmp_path, command, parts, stage):
    mod = _mod(tmp_path, **parts)
    res, _ = (_render if command == "render" else _record)(tmp_path, mod)
    assert res.returncode == 0, res.stderr
    (line,) = _mod_lines(res)
    assert line.startswith(f"terra: mod 'hostile' failed at {stage}: BudgetExceeded: ")
    assert "ms budget" in line and "Traceback" not in res.stderr


def test_a_loop_in_teardown_is_interrupted_and_reported(tmp_path):
    res, _ = _render(tmp_path, _mod(tmp_path, teardown="spin()"))
    assert res.returncode == 0, res.stderr
    (line,) = _mod_lines(res)
    assert line.startswith("terra: mod 'hostile' failed at teardown of 'hostile': BudgetExceeded")
