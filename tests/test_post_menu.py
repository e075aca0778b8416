"""The graphics menu: its model drives settings and the recompiled graph; the overlay draws
headless; F1/F2 toggle; the scene controls reach the sun and the camera."""

from __future__ import annotations

import numpy as np
import pytest

from engine.components import Camera, Sun
from engine.input import InputSource, ScriptedInput, key
from game.scene import build_app
from systems.menu import MenuModel


def mesh_app(gl=None, settings=None, size=(160, 90)):
    return build_app(0, {"scene": "mesh", "mesh_size": 65, "settings": settings or {}}, gl=gl,
                     size=size, script=None, use_entry_points=False)


def test_menu_model_has_a_section_per_feature_with_widgets_from_the_registry():
    app = mesh_app()
    with app:
        app.start()
        model = app.resources[MenuModel]
        sections = dict(model.sections())
        assert {"ssao", "god_rays", "bloom", "tonemap", "exposure", "shadow"} <= set(sections)
        assert "menu" not in sections and "hud" not in sections
        assert sections["bloom"][0].key == "bloom.enabled" and sections["bloom"][0].kind == "toggle"
        radius = model.widget("ssao.radius")
        assert radius.kind == "float" and radius.range == (0.1, 50.0)
        assert model.widget("ssao.samples").kind == "int"
        method = model.widget("bloom.method")
        assert method.kind == "choice" and method.choices == ("report", "pyramid")


def test_driving_the_model_changes_settings_and_recompiles_the_graph():
    app = mesh_app()
    with app:
        app.start()
        model = app.resources[MenuModel]
        before = {p.name for p in app.graph.compile((64, 48)).passes}
        assert "ssao" not in before
        model.set("ssao.enabled", True)  # the toggle
        model.set("ssao.radius", 2.5)  # a slider
        model.set("bloom.enabled", True)
        model.set("bloom.method", "report")  # a choice box
        assert app.settings.value("ssao.radius") == 2.5
        assert model.widget("ssao.enabled").value is True
        after = {p.name for p in app.graph.compile((64, 48)).passes}
        assert {"ssao", "ssao.blur", "bloom.bright", "bloom.apply_report"} <= after - before
        with pytest.raises(Exception, match="out of range"):
            model.set("ssao.radius", 500.0)
        model.set("bloom.method", "pyramid")
        now = {p.name for p in app.graph.compile((64, 48)).passes}
        assert "bloom.apply" in now and "bloom.apply_report" not in now


@pytest.mark.gl
def test_menu_draws_headless_and_a_change_recompiles_live(gl_ctx):
    app = mesh_app(gl_ctx, size=(320, 180))
    try:
        app.start()
        app.frame(1 / 60)
        app.frame(1 / 60)  # the first frame differs (streamed plants arrive)
        plain = app.runtime.read_output()[..., :3].astype(np.int16)
        model = app.resources[MenuModel]
        model.set("menu.enabled", True)
        app.frame(1 / 60)
        with_menu = app.runtime.read_output()[..., :3].astype(np.int16)
        assert "ui.menu" in [p.name for p in app.compiled.passes]
        diff = np.abs(with_menu - plain).sum(axis=-1) > 30
        assert diff[:, :160].mean() > 0.5  # the window covers the left part
        assert diff[:, 260:].mean() < 0.05  # and not the right edge
        compiled = app.compiled
        model.set("ssao.enabled", True)
        app.frame(1 / 60)
        assert app.compiled is not compiled and "ssao" in [p.name for p in app.compiled.passes]
        # the buffer-view tab: any resource of the graph, picked live
        assert {"ao", "depth", "hdr", "ldr"} <= set(model.resources())
        model.show(["ldr", "ao"])
        app.frame(1 / 60)
        io = app.compiled.io["ui.buffer_view"]
        assert io.reads["ao"] == "ao" and "ui.buffer_view" in [p.name for p in app.compiled.passes]
        model.toggle_buffer("ao")
        model.toggle_buffer("ldr")
        app.frame(1 / 60)
        assert "ui.buffer_view" not in [p.name for p in app.compiled.passes]
    finally:
        app.close()


def test_f1_f2_toggle_and_scene_controls_reach_sun_and_camera():
    import esper

    app = mesh_app()
    events = {2: [key("F1", "press")], 3: [key("F1", "release")], 4: [key("F2", "press")]}
    app.resources[InputSource] = ScriptedInput(lambda t: events.get(t, []), "test")
    with app:
        app.start()
        model = app.resources[MenuModel]
        model.set_time_of_day(0.7)
        model.set_camera_speed(55.0)
        app.run_ticks(6)
        assert app.settings.value("menu.enabled") is True
        assert app.settings.value("hud.enabled") is True
        sun = esper.get_component(Sun)[0][1]
        cam = esper.get_component(Camera)[0][1]
        assert abs(sun.time_of_day - 0.7) < 0.01 and cam.speed == 55.0
        assert abs(model.scene.time_of_day - sun.time_of_day) < 1e-3  # shown one tick behind


def test_play_start_line_and_exit_summary():
    from game.commands.play import exit_summary, start_line

    class FakeGl:
        info = {"GL_RENDERER": "llvmpipe (LLVM 19.1.7, 256 bits)"}

    class FakeSettings:
        def value(self, key):  # type: ignore[no-untyped-def]
            return {"graphics.preset": "low"}[key]

    class FakeApp:
        seed = 3
        settings = FakeSettings()

    line = start_line(FakeApp(), FakeGl(), (1280, 720), {"scene": "world"},
                      "llvmpipe is a software renderer")
    assert line.startswith("terra play: 1280x720, GL llvmpipe") and "OpenCL " in line
    assert "generated demo world (seed 3)" in line and "\n" not in line
    assert line.endswith("preset low (llvmpipe is a software renderer; --preset to choose)")
    summary = exit_summary([0.010] * 98 + [0.020, 0.050])
    assert summary.startswith("terra play: 101 frames, mean 10.50 ms")
    assert "p99 20.30 ms" in summary
    assert exit_summary([]) == "terra play: 0 frames"
