"""Mods under a watchdog: an endless loop at import, registration or in a system is cut off
by the `mods.budget_ms` budget and reported; failures in state hashing, teardown and the
frame graph drop the mod, never the run; every command prints the reports."""

from __future__ import annotations

import textwrap

import pytest

from game.cli import main
from game.scene import build_app

SYSTEM = """
    from engine.schedule import Phase, System

    class Loopy(System):
        name = "loopy"
        phase = Phase.SIM
        def run(self, app, dt):
            {run}
        def state_hash(self, app):
            {state_hash}
        def teardown(self, app):
            {teardown}

    def mod(app):
        app.add_system(Loopy())
"""


def _mod(tmp_path, name: str, body: str):
    path = tmp_path / f"{name}.py"
    path.write_text(textwrap.dedent(body))
    return path


def _system(run="pass", state_hash="return None", teardown="pass") -> str:
    return SYSTEM.format(run=run, state_hash=state_hash, teardown=teardown)


CASES = [
    ("while True:\n    pass\ndef mod(app): pass\n", "import", "budget"),
    ("def mod(app):\n    while True:\n        pass\n", "registration", "budget"),
    (_system(run="while True: pass"), "system 'loopy'", "budget"),
    (_system(state_hash="raise ValueError('no hash')"), "state hash of 'loopy'", "no hash"),
    (_system(teardown="raise RuntimeError('stuck')"), "teardown of 'loopy'", "stuck"),
]


@pytest.mark.parametrize("body, stage, message", CASES, ids=[c[1] for c in CASES])
def test_mod_failure_is_reported_and_the_run_goes_on(tmp_path, body, stage, message):
    app = build_app(gl=None, script="idle", mods=[_mod(tmp_path, "bad", body)],
                    use_entry_points=False, config={"scene": "mesh", "settings": {"mods.budget_ms": "50"}})
    try:
        app.run_ticks(3)
        app.state_hashes()
        assert app.clock.tick == 3
    finally:
        app.close()
    reports = [r for r in app.mod_reports if r.name == "bad"]
    assert len(reports) == 1, app.mod_reports
    assert reports[0].stage == stage and message in reports[0].message
    assert "loopy" not in [s.name for s in app.order] or stage.startswith("teardown")


def test_record_prints_mod_failures(tmp_path, capsys):
    mod = _mod(tmp_path, "bad", _system(run="raise ValueError('tick failed')"))
    assert main(["record", "--ticks", "3", "--scene", "mesh", "--mod", str(mod),
                 "--out", str(tmp_path / "r.replay")]) == 0
    err = capsys.readouterr().err
    assert "mod 'bad' failed at system 'loopy': ValueError: tick failed" in err


PASS = """
    from engine.gpu.resources import Stage, Target

    def mod(app):
        app.graph.add_pass("mod.reader", lambda ctx: None, stage=Stage.UI, reads=("no_such_target",),
                           writes=(Target("mod_out", "rgba8"),), side_effect=True)
"""


@pytest.mark.gl
def test_pass_with_unknown_input_drops_the_mod_not_the_render(tmp_path, gl_ctx):
    app = build_app(gl=gl_ctx, size=(64, 40), mods=[_mod(tmp_path, "reader", PASS)],
                    use_entry_points=False, config={"scene": "mesh"})
    try:
        app.start()
        app.frame(1 / 60)
        assert app.runtime.read_output().shape[:2] == (40, 64)
    finally:
        app.close()
    assert [(r.name, r.stage) for r in app.mod_reports] == [("reader", "frame graph (pass 'mod.reader')")]
    assert "no_such_target" in app.mod_reports[0].message


SLOW_PASS = """
    from engine.gpu.resources import Stage, Target

    def spin(ctx):
        while True:
            pass

    def mod(app):
        app.graph.add_pass("mod.spin", spin, stage=Stage.UI, reads=("ldr",),
                           writes=(Target("spun", "rgba8"),), side_effect=True)
"""


@pytest.mark.gl
def test_pass_past_its_budget_is_dropped(tmp_path, gl_ctx):
    app = build_app(gl=gl_ctx, size=(64, 40), mods=[_mod(tmp_path, "spinner", SLOW_PASS)],
                    use_entry_points=False, config={"scene": "mesh", "settings": {"mods.budget_ms": "50"}})
    try:
        app.start()
        app.frame(1 / 60)
        app.frame(1 / 60)
        assert "mod.spin" not in [p.name for p in app.graph.passes]
    finally:
        app.close()
    (report,) = app.mod_reports
    assert report.name == "spinner" and report.stage == "pass 'mod.spin'"
    assert "budget" in report.message
