"""Mods: inserted at the right place, broken ones reported by name and skipped."""

import textwrap

import numpy as np
import pytest

from engine.mods import load_mods
from game.scene import build_app

MODS = "game/mods/heat_haze.py"


def write_mod(tmp_path, name, body):
    path = tmp_path / f"{name}.py"
    path.write_text(textwrap.dedent(body))
    return path


GOOD = """
    from engine.schedule import Phase, System

    class Wind(System):
        name = "wind"
        phase = Phase.SIM
        after = ("camera",)
        before = ("sun",)
        ticks = 0
        def run(self, app, dt):
            Wind.ticks += 1

    def mod(app):
        app.add_system(Wind())
"""


def names(app):
    return [s.name for s in app.order]


def test_mod_inserts_system_where_it_asks(tmp_path):
    app = build_app(gl=None, script="idle", mods=[write_mod(tmp_path, "wind", GOOD)],
                    use_entry_points=False)
    try:
        app.run_ticks(3)
        order = names(app)
        assert order.index("camera") + 1 == order.index("wind") == order.index("sun") - 1
        assert app.system("wind").ticks == 3 and not app.mod_reports
    finally:
        app.close()


@pytest.mark.parametrize("body, stage", [
    ("import no_such_module_xyz\ndef mod(app): pass\n", "import"),
    ("def something_else(app): pass\n", "import"),
    ("def mod(app):\n    raise RuntimeError('boom')\n", "registration"),
    (GOOD.replace('after = ("camera",)', 'after = ("no_such_system",)'), "schedule"),
    (GOOD.replace("Wind.ticks += 1", "raise ValueError('bad tick')"), "system 'wind'"),
])
def test_broken_mod_is_reported_and_skipped(tmp_path, body, stage):
    bad = write_mod(tmp_path, "broken", body)
    good = write_mod(tmp_path, "wind2", GOOD.replace('"wind"', '"wind2"'))
    app = build_app(gl=None, script="flyover", mods=[bad, good], use_entry_points=False)
    try:
        app.run_ticks(5)
        reports = [r for r in app.mod_reports if r.name == "broken"]
        assert len(reports) == 1 and reports[0].stage == stage
        assert "broken" in str(reports[0]) and "running without it" in str(reports[0])
        assert "wind" not in names(app)
        assert "wind2" in names(app) and app.clock.tick == 5  # engine kept going
    finally:
        app.close()


def test_missing_mod_file_is_reported(tmp_path):
    app = build_app(gl=None, script=None, use_entry_points=False)
    load_mods(app, [tmp_path / "nope.py"], use_entry_points=False)
    assert app.mod_reports[0].name == "nope" and "no mod file" in app.mod_reports[0].message
    app.close()


def test_entry_point_mods_are_loaded(monkeypatch):
    import engine.mods as mods

    class EP:
        name = "ep_wind"

        def load(self):
            ns = {}
            exec(textwrap.dedent(GOOD), ns)
            return ns["mod"]

    monkeypatch.setattr(mods, "entry_points", lambda group: [EP()] if group == "terra.mods" else [])
    app = build_app(gl=None, script=None, use_entry_points=True)
    try:
        app.run_ticks(1)
        assert "wind" in names(app)
    finally:
        app.close()


@pytest.mark.gl
def test_example_mod_adds_system_and_pass(gl_ctx):
    app = build_app(gl=gl_ctx, size=(64, 40), mods=[MODS], use_entry_points=False,
                    config={"time_of_day": 0.5})
    try:
        app.start()
        order = names(app)
        assert order.index("sun") < order.index("heat_haze")
        passes = [p.name for p in app.compiled.passes]
        assert passes.index("lighting") < passes.index("post.heat_haze") < passes.index("post.tonemap")
        app.frame(1 / 60)
        assert app.resources["heat_haze.effect"].uniforms["u_strength"] > 0
        assert np.isfinite(app.runtime.read_output()).all() and not app.mod_reports
    finally:
        app.close()
