"""Quality presets: listed by `terra settings`, applied under `--set`, switched at run time,
chosen from the renderer for `terra play`, and every one renders."""

from __future__ import annotations

import json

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
