"""Quality presets: listed by `terra settings`, applied under `--set`, switched at run time,
chosen from the renderer for `terra play`, and every one renders."""

from __future__ import annotations

import json

import esper
import numpy as np
import pytest

from game.cli import main
from game.presets import PRESETS, choose_preset
from game.scene import build_app


def test_settings_json_lists_the_presets_and_what_each_sets(capsys):
    assert main(["settings", "--json"]) == 0
    entries = {e["key"]: e for e in json.loads(capsys.readouterr().out)}
    preset = entries["graphics.preset"]
    assert preset["choices"] == ["low", "medium", "high", "report"]
    assert preset["presets"] == PRESETS
    for values in PRESETS.values():  # every key a preset sets is a real setting, in range
        for key, value in values.items():
            info = entries[key]
            assert info["choices"] is None or value in info["choices"], key
            assert info["range"] is None or info["range"][0] <= value <= info["range"][1], key


@pytest.mark.parametrize("renderer, preset", [
    ("llvmpipe (LLVM 15.0.6, 256 bits)", "low"),
    ("softpipe", "low"),
    ("SwiftShader Device (Subzero)", "low"),
    ("NVIDIA GeForce RTX 4090/PCIe/SSE2", "high"),
    ("Mesa Intel(R) UHD Graphics 620 (KBL GT2)", "high"),
    ("AMD Radeon RX 6800 (radeonsi, navi21, LLVM 15.0.6, DRM 3.49)", "high"),
])
def test_a_window_gets_low_on_a_software_renderer_and_high_on_a_gpu(renderer, preset):
    chosen, why = choose_preset(renderer)
    assert chosen == preset
    assert ("software renderer" in why) == (preset == "low")


@pytest.mark.gl
@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_renders_with_its_settings(gl_ctx, name):
    app = build_app(gl=gl_ctx, size=(48, 27), config={"settings": {"graphics.preset": name}},
                    use_entry_points=False)
    try:
        app.start()
        for key, value in PRESETS[name].items():
            assert app.settings.value(key) == value, key
        app.frame(app.clock.dt)
        img = app.runtime.read_output()
    finally:
        app.close()
    rgb = np.asarray(img)[..., :3].astype(float)
    assert rgb.mean() > 20 and rgb.std() > 5  # a picture, not a cleared target


@pytest.mark.gl
def test_set_applies_on_top_of_the_preset_and_a_switch_applies_a_preset_whole(gl_ctx):
    app = build_app(gl=gl_ctx, size=(48, 27), use_entry_points=False, config={
        "settings": {"graphics.preset": "low", "ssao.enabled": "true"}})
    try:
        app.start()
        assert app.settings.value("ssao.enabled") is True  # --set wins
        assert app.settings.value("shadow.resolution") == 512  # the rest is low's
        app.settings.set("graphics.preset", "high")  # the menu switches the preset
        assert app.settings.value("bloom.enabled") is True
        assert app.settings.value("shadow.resolution") == 1024  # low's value went back
        app.frame(app.clock.dt)
        app.settings.set("graphics.preset", "medium")
        defaults = {i.key: i.default for i in app.settings.describe()}
        for key in {k for p in PRESETS.values() for k in p}:
            assert app.settings.value(key) == defaults[key], key
    finally:
        app.close()


def test_an_unknown_or_contradictory_preset_is_one_error_line(capsys):
    assert main(["render", "--set", "graphics.preset=ultra", "--frames", "1",
                 "--size", "32x18", "--scene", "mesh", "--out", "unused.png"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown preset 'ultra' (presets: low, medium, high, report)" in err[0]
    assert main(["render", "--preset", "low", "--set", "graphics.preset=high", "--frames", "1",
                 "--size", "32x18", "--scene", "mesh", "--out", "unused.png"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--preset low and --set graphics.preset=high" in err[0]


@pytest.mark.gl
def test_headless_render_uses_high_unless_told(tmp_path, monkeypatch):
    seen: list[str] = []
    from game.commands import render

    real = render.render_headless

    def spy(args, config, *rest, **kw):  # type: ignore[no-untyped-def]
        seen.append(config["settings"]["graphics.preset"])
        return real(args, config, *rest, **kw)

    monkeypatch.setattr(render, "render_headless", spy)
    for extra in ([], ["--preset", "low"]):
        assert main(["render", "--scene", "mesh", "--frames", "1", "--size", "32x18",
                     "--no-entry-point-mods", "--out", str(tmp_path / "f.png"), *extra]) == 0
    assert seen == ["high", "low"]


def test_the_scene_follows_the_render_scale_and_the_tone_mapped_image_the_output():
    app = build_app(size=(640, 360), use_entry_points=False,
                    config={"settings": {"graphics.render_scale": 0.5}})
    compiled = app.compile_graph()
    sizes = {n: r.size for n, r in compiled.resources.items()}
    assert app.scene_size == (320, 180) and compiled.scene_size == (320, 180)
    for name in ("albedo", "normal", "depth", "hdr", "fluid_depth"):
        assert sizes[name] == (320, 180), name
    assert sizes["ldr"] == (640, 360) and compiled.output_size == (640, 360)
    assert "the scene at 320x180" in compiled.describe().splitlines()[0]
    app.settings.set("graphics.render_scale", 1.0)  # the menu, or a preset switch
    assert app.compile_graph().resources["hdr"].size == (640, 360)
    app.settings.set("graphics.preset", "low")
    assert app.compile_graph().resources["hdr"].size == (320, 180)


@pytest.mark.gl
@pytest.mark.parametrize("operator", ["aces", "report"])
def test_a_scene_drawn_at_half_resolution_fills_the_whole_output(gl_ctx, operator):
    """Scaled up once by the tone mapping: the whole view at the output's size, close to
    the full-resolution frame (a tone mapping that read its input by window pixel would
    show the scene's corner, a quarter of the view, blown up)."""
    frames = {}
    for scale in (1.0, 0.5):
        app = build_app(gl=gl_ctx, size=(96, 54), use_entry_points=False, config={"settings": {
            "graphics.render_scale": scale, "tonemap.operator": operator,
            "sky.day_length": 0}})
        try:
            app.start()
            app.frame(app.clock.dt)
            frames[scale] = np.asarray(app.runtime.read_output())[..., :3].astype(float)
        finally:
            app.close()
    full, half = frames[1.0], frames[0.5]
    assert half.shape == full.shape == (54, 96, 3)
    mae = np.abs(half - full).mean()
    corner = np.abs(half - np.kron(full[:27, :48], np.ones((2, 2, 1)))).mean()
    assert mae < 0.5 * corner, (mae, corner)
    rows = half.mean(axis=(1, 2))
    assert rows[:8].mean() > rows[-8:].mean() - 60  # sky on top, over the whole width
    assert half[:10, :].std(axis=(0, 2)).max() < 60 and half[:10, :, 2].min() > 40


def test_low_builds_a_lighter_clipmap_unless_the_config_says_otherwise():
    from game.presets import PRESET_SCENE
    from systems.clipmap_levels import Clipmap

    def clipmap_of(config):
        app = build_app(size=(48, 27), use_entry_points=False, config=config)
        app.activate()
        ((_, clip),) = esper.get_component(Clipmap)
        return clip, app.config
    low = {"settings": {"graphics.preset": "low"}}
    clip, cfg = clipmap_of(low)
    assert (clip.config.n, clip.config.levels) == (63, 6) == tuple(PRESET_SCENE["low"].values())
    assert cfg["clipmap_n"] == 63  # recorded with the rest of the config: replays match
    clip, _ = clipmap_of({**low, "clipmap_n": 127, "clipmap_levels": 5})
    assert (clip.config.n, clip.config.levels) == (127, 5)
    clip, _ = clipmap_of({"settings": {"graphics.preset": "high"}})
    assert (clip.config.n, clip.config.levels) == (127, 5)
