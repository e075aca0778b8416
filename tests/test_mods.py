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
        assert order.index("camera") < order.index("wind") == order.index("sun") - 1
        assert app.system("wind").ticks == 3 and not app.mod_reports
    finally:
        app.close()


@pytest.mark.parametrize("body, stage", [
    ("import no_such_module_xyz\ndef mod(app): pass\n", "import"),
    ("def something_else(app): pass\n", "import"),
    ("def mod(app):\n    raise RuntimeError('boom')\n", "registration"),
    (GOOD.replace('after = ("camera",)', 'after = ("sun",)'), "schedule"),  # sun -> wind -> sun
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
    def render(mods):
        app = build_app(gl=gl_ctx, size=(96, 64), mods=mods, use_entry_points=False,
                        config={"time_of_day": 0.5})
        try:
            app.start()
            app.frame(1 / 60)
            return app, app.runtime.read_output()[..., :3].astype(float)
        finally:
            app.close()

    app, hazy = render([MODS])
    order = names(app)
    assert order.index("sun") < order.index("heat_haze")
    passes = [p.name for p in app.compiled.passes]
    assert passes.index("lighting") < passes.index("heat_haze") < passes.index("tonemap")
    # the effect reads the HDR image the water passes (TRANSLUCENT) left and writes the next
    io = app.compiled.io
    assert io["heat_haze"].reads["hdr"] == io["water.composite"].writes["hdr"]
    assert io["heat_haze"].writes["hdr"] == f"hdr#{int(io['heat_haze'].reads['hdr'][4:]) + 1}"
    assert not app.mod_reports
    assert app.settings.value("heat_haze.strength") == 1.0
    _, clear = render([])
    lower, upper = slice(40, 64), slice(0, 16)
    assert np.abs(hazy[lower] - clear[lower]).mean() > 0.5  # the shimmer moves pixels
    assert np.abs(hazy[upper] - clear[upper]).mean() < 0.5  # only in the lower part


PASS_MOD = """
    from engine.gpu.resources import Stage, Target

    calls = []

    def overlay(ctx):
        calls.append(1)
        raise RuntimeError("pass exploded")

    def mod(app):
        app.graph.add_pass("mod.overlay", overlay, stage=Stage.UI, reads=("ldr",),
                           writes=(Target("overlay", "rgba8"),), side_effect=True)
"""


@pytest.mark.gl
def test_mod_pass_that_raises_is_dropped_and_frames_go_on(gl_ctx, tmp_path):
    app = build_app(gl=gl_ctx, size=(48, 32), mods=[write_mod(tmp_path, "passmod", PASS_MOD)],
                    use_entry_points=False)
    try:
        app.start()
        assert "mod.overlay" in [p.name for p in app.compiled.passes]
        for _ in range(3):
            app.frame(1 / 60)
        assert [(r.name, r.stage) for r in app.mod_reports] == [("passmod", "pass 'mod.overlay'")]
        assert "mod.overlay" not in [p.name for p in app.compiled.passes]
        import sys
        assert len(sys.modules["terra_mod_passmod"].calls) == 1  # never ran again
    finally:
        app.close()


def test_dropped_mod_stops_at_once_and_is_reported_once(tmp_path):
    body = """
        from engine.schedule import Phase, System
        ran = []
        class Boom(System):
            name = "boom"
            def run(self, app, dt):
                raise RuntimeError("first")
        class Boom2(System):
            name = "boom2"
            after = ("boom",)
            def run(self, app, dt):
                ran.append(app.clock.tick)
        def mod(app):
            app.add_system(Boom())
            app.add_system(Boom2())
    """
    app = build_app(gl=None, script=None, mods=[write_mod(tmp_path, "m", body)],
                    use_entry_points=False)
    try:
        app.run_ticks(3)
        import sys
        assert sys.modules["terra_mod_m"].ran == []
        assert len(app.mod_reports) == 1 and app.mod_reports[0].stage == "system 'boom'"
        assert app.mod_reports[0].tick == 1  # it failed in tick 0: tick 1 is the first without it
    finally:
        app.close()


def test_mod_reusing_a_core_system_name_is_dropped_not_the_core(tmp_path):
    body = GOOD.replace('"wind"', '"camera"')
    app = build_app(gl=None, script="flyover", mods=[write_mod(tmp_path, "dup", body)],
                    use_entry_points=False)
    try:
        app.run_ticks(5)
        assert app.mod_reports[0].name == "dup" and "two systems" in app.mod_reports[0].message
        assert type(app.system("camera")).__name__ == "CameraSystem"
    finally:
        app.close()


@pytest.mark.gl
def test_mod_effect_with_a_broken_shader_is_dropped(gl_ctx, tmp_path):
    body = """
        from systems.post import fullscreen_effect
        def mod(app):
            fullscreen_effect(app, "bad", "mods/does_not_exist.frag")
    """
    app = build_app(gl=gl_ctx, size=(48, 32), mods=[write_mod(tmp_path, "badfx", body)],
                    use_entry_points=False)
    try:
        app.start()
        app.frame(1 / 60)
        assert app.mod_reports[0].name == "badfx" and "does_not_exist" in app.mod_reports[0].message
        assert "bad" not in [p.name for p in app.compiled.passes]
    finally:
        app.close()


def test_mod_with_an_ambiguous_order_is_dropped_at_start(tmp_path):
    """A mod system writing Camera without saying where it runs against the camera system."""
    body = GOOD.replace('after = ("camera",)\n        before = ("sun",)',
                        'writes = (Camera,)').replace(
        "from engine.schedule", "from engine.components import Camera\n    from engine.schedule")
    app = build_app(gl=None, script="idle", mods=[write_mod(tmp_path, "gusty", body)],
                    use_entry_points=False)
    try:
        app.run_ticks(2)
        (report,) = app.mod_reports
        assert (report.name, report.stage) == ("gusty", "schedule")
        assert "ambiguous order: systems" in report.message and "'wind'" in report.message
        assert "wind" not in names(app) and "camera" in names(app)
    finally:
        app.close()


def test_a_graph_error_naming_two_passes_drops_the_mod_not_the_run(tmp_path):
    """'unordered writers: passes 'a' and 'b'' names no `pass 'x'`: the mod is found from the
    error's `passes`, never from its text."""
    from engine.app import App
    from engine.gpu.handles import HDR
    from engine.gpu.resources import Stage, Target
    from engine.mods import apply_mod

    app = App()
    app.graph.add_pass("lighting", lambda ctx: None, stage=Stage.LIGHTING,
                       writes=(Target("hdr", "rgba16f"),))
    app.graph.add_pass("tonemap", lambda ctx: None, stage=Stage.TONEMAP, reads=(HDR,),
                       writes=(Target("ldr", "rgba8"),))
    app.graph.add_pass("core.fx", lambda ctx: None, stage=Stage.HDR_POST, reads=(HDR,),
                       writes=(HDR,), feature="fx")

    def rival(app):  # joins feature fx without ordering itself against its pass
        app.graph.add_pass("rival.fx", lambda ctx: None, stage=Stage.HDR_POST, reads=(HDR,),
                           writes=(HDR,), feature="fx")

    with app:
        assert apply_mod(app, "rival", rival)
        app.start()
        (report,) = app.mod_reports
        assert report.name == "rival" and "passes 'core.fx' and 'rival.fx'" in report.message
        assert "core.fx" in [p.name for p in app.compiled.passes]
