"""Hostile mods: loops that swallow every interrupt, a disarmed or ignored alarm, loops in
calls that had no budget, threads that never end, `SystemExit` and friends, writes that
break the camera or the sun, and attempts to lower the watchdog's limits.

The cases that used to hang run as subprocesses. The watchdog's hard limit is 1 s here
(`mods.hard_limit_s`, its floor); the mod notes the moment its loop starts (and, where the
loop is interrupted, ends) in a file, and each case asserts that the loop ended, or the
process did, at most 2x the hard limit after it began (`pytest -s` prints the figures)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import esper
import pytest

from engine.components import Camera, Sun
from engine.mods import mod_limits
from engine.settings import SettingsError
from engine.watchdog import HARD_FLOOR_S, Limits
from game.cli import MOD_THREADS_WAIT_S, main
from game.scene import build_app

ROOT = Path(__file__).resolve().parents[1]
HARD_LIMIT_S = 1.0  # the watchdog's hard limit in these runs (its floor)
LIMITS = ("--set", "mods.budget_ms=50", "--set", f"mods.hard_limit_s={HARD_LIMIT_S:g}")

MOD = """
import math, os, signal, sys, threading, time

import esper

from engine.components import Camera, Sun
from engine.mods import mod_limits
from engine.settings import SettingsError
from engine.watchdog import HARD_FLOOR_S, Limits
from engine.gpu.resources import Stage, Target
from engine.schedule import Phase, System


def mark(what):
    with open(os.environ.get("TERRA_TEST_MARKS", os.devnull), "a") as f:
        f.write("%s %r\\n" % (what, time.time()))


def swallow():
    mark("start")
    while True:
        try:
            while True:
                pass
        except BaseException:
            pass


def spin():
    mark("start")
    try:
        while True:
            pass
    finally:
        mark("end")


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


MARKS = "marks.txt"  # beside the mod: where it notes when its loop starts and ends


def _terra(*args: str, timeout: float = 120, marks: Path | None = None
           ) -> tuple[subprocess.CompletedProcess[str], float]:
    start = time.perf_counter()
    env = {**os.environ, "TERRA_TEST_MARKS": str(marks or os.devnull)}
    res = subprocess.run([sys.executable, "-m", "game.cli", *args], capture_output=True,
                         text=True, timeout=timeout, cwd=ROOT, env=env)
    elapsed = time.perf_counter() - start
    print(f"terra {args[0]}: exit {res.returncode} after {elapsed:.1f} s")
    return res, elapsed


def _loop_seconds(marks: Path, until: float | None = None) -> float:
    """Seconds from the mod's first loop start to its end mark (or to `until`)."""
    seen = dict(line.split() for line in marks.read_text().splitlines())
    end = float(seen["end"]) if until is None else until
    took = end - float(seen["start"])
    print(f"the mod's loop ended after {took:.2f} s (hard limit {HARD_LIMIT_S:g} s)")
    return took


def _render(tmp_path: Path, mod: Path, *extra: str) -> tuple[subprocess.CompletedProcess[str], float]:
    return _terra("render", "--scene", "mesh", "--size", "32x18", "--frames", "2",
                  "--ticks-per-frame", "1", "--script", "idle", "--no-entry-point-mods",
                  "--mod", str(mod), "--out", str(tmp_path / "out"), *LIMITS, *extra,
                  marks=tmp_path / MARKS)


def _record(tmp_path: Path, mod: Path, *extra: str) -> tuple[subprocess.CompletedProcess[str], float]:
    return _terra("record", "--ticks", "2", "--scene", "mesh", "--input-script", "idle",
                  "--no-entry-point-mods", "--mod", str(mod), "--out", str(tmp_path / "r.replay"),
                  *LIMITS, *extra, marks=tmp_path / MARKS)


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
    exited = time.time()
    assert res.returncode == 3, res.stderr
    assert _loop_seconds(tmp_path / MARKS, until=exited) <= 2 * HARD_LIMIT_S
    (line,) = _mod_lines(res)
    assert line.startswith(f"terra: mod 'hostile' did not stop: {call} still running after ")
    assert "hard limit of 1 s" in line and f"{mod}:" in line  # the stack names the mod's file
    assert "Traceback" not in res.stderr


def test_a_thread_a_mod_leaves_running_does_not_keep_the_process_alive(tmp_path):
    mod = _mod(tmp_path, setup="threading.Thread(target=lambda: time.sleep(3600), "
                               "name='forever').start()", teardown="mark('start')")
    res, _ = _render(tmp_path, mod)
    exited = time.time()
    assert res.returncode == 3, res.stderr
    # the process waits MOD_THREADS_WAIT_S (2 s: twice the hard limit's floor, under the
    # default's 5 s) for the thread, then ends without it
    assert _loop_seconds(tmp_path / MARKS, until=exited) <= MOD_THREADS_WAIT_S + HARD_LIMIT_S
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
    assert _loop_seconds(tmp_path / MARKS) <= 2 * HARD_LIMIT_S
    (line,) = _mod_lines(res)
    assert line.startswith(f"terra: mod 'hostile' failed at {stage}: BudgetExceeded: ")
    assert "ms budget" in line and "Traceback" not in res.stderr


def test_a_loop_in_teardown_is_interrupted_and_reported(tmp_path):
    res, _ = _render(tmp_path, _mod(tmp_path, teardown="spin()"))
    assert res.returncode == 0, res.stderr
    assert _loop_seconds(tmp_path / MARKS) <= 2 * HARD_LIMIT_S
    (line,) = _mod_lines(res)
    assert line.startswith("terra: mod 'hostile' failed at teardown of 'hostile': BudgetExceeded")


# --- SystemExit, KeyboardInterrupt and friends are the mod's failure ------------------

def _app(*mods: Path, gl=None, **kw):
    return build_app(gl=gl, script="idle", mods=list(mods), use_entry_points=False,
                     config={"scene": "mesh"}, **kw)


EXITS = [
    ("raise SystemExit(0)", "ModExit: raised SystemExit(0)"),
    ("sys.exit(3)", "ModExit: raised SystemExit(3)"),
    ("raise KeyboardInterrupt", "ModExit: raised KeyboardInterrupt()"),
    ("raise GeneratorExit('x')", "ModExit: raised GeneratorExit('x')"),
]


@pytest.mark.parametrize("run, cause", EXITS, ids=[e[0] for e in EXITS])
def test_a_mod_cannot_end_the_run(tmp_path, run, cause):
    app = _app(_mod(tmp_path, run=run))
    try:
        app.run_ticks(3)
        assert app.clock.tick == 3
    finally:
        app.close()
    (report,) = app.mod_reports
    assert (report.name, report.stage) == ("hostile", "system 'hostile'")
    assert report.message.startswith(cause) and "may not use to end the run" in report.message


def test_sys_exit_in_setup_under_strict_mods_is_one_error_line(tmp_path, capsys):
    mod = _mod(tmp_path, setup="sys.exit(0)")
    status = main(["record", "--ticks", "2", "--scene", "mesh", "--input-script", "idle",
                   "--no-entry-point-mods", "--mod", str(mod), "--out", str(tmp_path / "r.replay"),
                   "--strict-mods"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.splitlines() == ["terra record: error: mod 'hostile' failed at system 'hostile': "
                                "ModExit: raised SystemExit(0), which a mod may not use to end "
                                "the run"]


def test_os_exit_inside_a_mod_does_not_end_the_render(tmp_path):
    res, _ = _render(tmp_path, _mod(tmp_path, run="os._exit(0)"))
    assert res.returncode == 0, res.stderr
    assert _mod_lines(res) == ["terra: mod 'hostile' failed at system 'hostile': ModExit: called "
                               "os._exit(0), which a mod may not use to end the run; running "
                               "without it"]
    assert len(list((tmp_path / "out").glob("*.png"))) == 2


@pytest.mark.parametrize("first_call", ["now", "under another handler"])
def test_the_users_ctrl_c_inside_a_mod_still_interrupts(tmp_path, monkeypatch, first_call):
    """The watcher counted the user's Ctrl-C only if the default handler was in place at
    the process's first mod call; a command's own handler there (an earlier in-process
    run) left later Ctrl-Cs inside mods taken for the mod's failure."""
    import signal

    from engine.watchdog import SUPERVISOR

    if first_call != "now":
        monkeypatch.setattr(SUPERVISOR, "_exit_replaced", True)  # a first call was made
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_in_a_mod(tmp_path)
    finally:
        signal.signal(signal.SIGINT, previous)


def _ctrl_c_in_a_mod(tmp_path):
    app = _app(_mod(tmp_path, run="os.kill(os.getpid(), signal.SIGINT)\n        time.sleep(5)"))
    try:
        with pytest.raises(KeyboardInterrupt):
            app.run_ticks(3)
    finally:
        app.close()
    assert app.mod_reports == []


# --- what a mod writes into the camera, the sun and the clock is checked ---------------

WRITES = [
    ("for ent, _ in esper.get_component(Camera):\n            esper.delete_entity(ent)",
     "removed the Camera (entity "),
    ("for ent, _ in esper.get_component(Camera):\n            esper.delete_entity(ent, True)",
     "removed the Camera (entity "),
    ("for ent, _ in esper.get_component(Sun):\n            esper.remove_component(ent, Sun)",
     "removed the Sun (entity "),
    ("esper.get_component(Camera)[0][1].position = (math.nan, 1.0, 2.0)",
     "wrote Camera.position (entity "),
    ("esper.get_component(Camera)[0][1].fov_deg = 'wide'", "wrote Camera.fov_deg (entity "),
    ("esper.get_component(Sun)[0][1].time_of_day = math.inf", "wrote Sun.time_of_day (entity "),
    ("esper.get_component(Sun)[0][1].color = (1.0, 1.0)", "wrote Sun.color (entity "),
    ("app.clock.dt = math.nan", "wrote app.clock.dt: nan is not finite"),
]


@pytest.mark.parametrize("run, cause", WRITES, ids=[w[1].split(" (")[0] for w in WRITES])
def test_a_broken_camera_or_sun_drops_the_mod_and_is_put_back(tmp_path, run, cause):
    app = _app(_mod(tmp_path, run=run, writes="(Camera, Sun)", after="('camera', 'sun')"))
    try:
        app.start()
        cam_before = esper.get_component(Camera)[0][1].position
        sun_before = esper.get_component(Sun)[0][1].time_of_day
        app.run_ticks(3)
        (cam,) = [c for _, c in esper.get_component(Camera)]
        (sun,) = [s for _, s in esper.get_component(Sun)]
        assert all(math.isfinite(v) for v in cam.position) and cam.fov_deg == 60.0
        assert math.isfinite(sun.time_of_day) and len(sun.color) == 3
        assert app.clock.tick == 3 and app.clock.dt == pytest.approx(1 / 60)
    finally:
        app.close()
    (report,) = app.mod_reports
    assert (report.name, report.stage) == ("hostile", "system 'hostile'")
    assert report.message.startswith(cause) and report.message.endswith("(put back as it was)")
    assert cam_before is not None and sun_before is not None


@pytest.mark.gl
@pytest.mark.parametrize("run", [
    "for ent, _ in esper.get_component(Camera):\n            esper.delete_entity(ent)",
    "esper.get_component(Camera)[0][1].pitch = math.nan",
    "esper.get_component(Sun)[0][1].azimuth = math.nan",
], ids=["camera deleted", "NaN camera", "NaN sun"])
def test_the_frame_still_renders_after_a_mod_broke_the_view(tmp_path, gl_ctx, run):
    app = _app(_mod(tmp_path, run=run, writes="(Camera, Sun)", after="('camera', 'sun')"),
               gl=gl_ctx, size=(64, 36))
    try:
        app.start()
        for _ in range(3):
            app.frame(1 / 60)
        pixels = app.runtime.read_output()
    finally:
        app.close()
    assert [r.name for r in app.mod_reports] == ["hostile"]
    assert pixels[..., :3].max() > 0  # not a black frame


# --- a pass's owner is fixed; a failing mod_dropped drops its own mod -----------------

def test_a_mod_cannot_pass_its_pass_off_as_the_engines(tmp_path):
    mod = _mod(tmp_path, prepare="pass")
    mod.write_text(mod.read_text().replace(
        "side_effect=True, prepare=prepare)", "side_effect=True, prepare=prepare).owner = None"))
    app = _app(mod)
    try:
        app.run_ticks(1)
    finally:
        app.close()
    (report,) = app.mod_reports
    assert report.stage == "registration"
    assert "pass 'hostile.pass' belongs to mod 'hostile'; its owner cannot change" in report.message


def test_a_mod_cannot_pass_its_system_off_as_the_engines(tmp_path):
    app = _app(_mod(tmp_path, run="self.owner = None\n        raise ValueError('engine down')"))
    try:
        app.run_ticks(2)
    finally:
        app.close()
    (report,) = app.mod_reports
    assert report.stage == "system 'hostile'"
    assert report.message == ("AttributeError: system 'hostile' belongs to mod 'hostile'; its "
                              "owner cannot change")


BREAKER = """
from engine.schedule import Phase, System

class Breaker(System):
    name = "breaker"
    phase = Phase.SIM
    def run(self, app, dt):
        raise ValueError("broken")

def mod(app):
    app.add_system(Breaker())
"""


def test_a_mod_dropped_hook_that_raises_drops_its_own_mod(tmp_path):
    listener = _mod(tmp_path, mod_dropped="raise RuntimeError(f'cannot live without {mod}')")
    breaker = tmp_path / "breaker.py"
    breaker.write_text(BREAKER)
    app = _app(listener, breaker)
    try:
        app.run_ticks(2)
        assert app.clock.tick == 2
    finally:
        app.close()
    assert [(r.name, r.stage) for r in app.mod_reports] == [
        ("breaker", "system 'breaker'"), ("hostile", "mod_dropped of 'hostile'")]
    assert app.mod_reports[1].message == "RuntimeError: cannot live without breaker"


# --- the watchdog's settings come from the command line only --------------------------

def test_a_recordings_watchdog_settings_are_ignored(tmp_path, capsys):
    """A recording asking for no budget replays under the default one: the mod that loops
    only when replayed is interrupted and dropped instead of hanging the replay."""
    mod = _mod(tmp_path, run="if os.environ.get('HOSTILE_REPLAY'):\n            spin()")
    out = tmp_path / "r.replay"
    assert main(["record", "--ticks", "2", "--scene", "mesh", "--input-script", "idle",
                 "--no-entry-point-mods", "--mod", str(mod), "--out", str(out),
                 "--set", "mods.budget_ms=0", "--set", "mods.hard_limit_s=60"]) == 0
    assert '"mods.budget_ms": "0"' in out.read_text()
    capsys.readouterr()
    start = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "game.cli", "replay", str(out), "--allow-mods"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT,
                         env={**os.environ, "HOSTILE_REPLAY": "1"})
    print(f"terra replay: exit {res.returncode} after {time.perf_counter() - start:.1f} s")
    assert res.returncode == 0, res.stderr
    notes = [ln for ln in res.stderr.splitlines() if "note:" in ln]
    assert notes[-1].startswith("terra replay: note: loading mod hostile from ")  # --allow-mods
    assert notes[:-1] == [f"terra replay: note: {out}: the recorded setting mods.budget_ms is ignored "
                     "(the mod watchdog's settings are never taken from a recording)",
                     f"terra replay: note: {out}: the recorded setting mods.hard_limit_s is "
                     "ignored (the mod watchdog's settings are never taken from a recording)"]
    (line,) = _mod_lines(res)
    assert line.startswith("terra: mod 'hostile' failed at system 'hostile': BudgetExceeded: "
                           "system 'hostile' ran past its 500 ms budget")


def test_a_mod_changing_the_watchdogs_settings_changes_nothing(tmp_path):
    mod = _mod(tmp_path, register="app.settings.set('mods.budget_ms', 0)\n"
                                  "    app.settings.set('mods.hard_limit_s', 86400)")
    app = build_app(gl=None, script="idle", mods=[mod], use_entry_points=False,
                    config={"scene": "mesh", "settings": {"mods.budget_ms": "50",
                                                          "mods.hard_limit_s": "2"}})
    try:
        limits = mod_limits(app)
        assert (limits.budget_s, limits.hard_s) == (0.05, 2.0)
    finally:
        app.close()


def test_the_hard_limit_has_a_floor():
    with pytest.raises(SettingsError, match="mods.hard_limit_s"):
        build_app(gl=None, script="idle", use_entry_points=False,
                  config={"scene": "mesh", "settings": {"mods.hard_limit_s": "0.1"}})
    assert Limits(0.05, 0.1).hard_s == HARD_FLOOR_S == 1.0


def test_a_mod_breaking_a_water_emitter_is_dropped_and_the_emitter_put_back(tmp_path):
    from systems.sph import WaterEmitter

    mod = _mod(tmp_path, run="esper.get_component(WaterEmitter)[0][1].position = "
                             "(math.nan, 1.0, 2.0)", writes="(WaterEmitter,)")
    mod.write_text("from systems.sph import WaterEmitter\n" + mod.read_text())
    app = _app(mod)
    try:
        app.start()
        app.activate()
        esper.create_entity(WaterEmitter(position=(3.0, 4.0, 5.0)))
        app.run_ticks(2)
        ((_, emitter),) = esper.get_component(WaterEmitter)
        assert emitter.position == (3.0, 4.0, 5.0)
        assert app.clock.tick == 2
    finally:
        app.close()
    (report,) = app.mod_reports
    assert report.name == "hostile" and report.message.startswith("wrote WaterEmitter.position")
    assert report.message.endswith("(put back as it was)")
