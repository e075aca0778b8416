"""Mods never take the engine down: a mod whose pass conflicts, whose shader fails to compile,
whose system raises on frame 3, or whose setting change at run time breaks the graph is
dropped with one report and the frame goes on; `--strict-mods` makes each an error."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from game.scene import build_app
from systems.menu import MenuModel

pytestmark = pytest.mark.gl

ROOT = Path(__file__).resolve().parents[1]

# A pass creating the target bloom's pyramid creates: fine while bloom is off (its
# default), a conflict naming both passes once it is on.
GLOW = """
    from engine.gpu.handles import HDR
    from engine.gpu.resources import HdrSlot, Relative, Stage, Target

    def mod(app):
        app.graph.add_pass("glow.down", lambda ctx: None, stage=Stage.HDR_POST,
                           slot=HdrSlot.LENS, reads=(HDR,), side_effect=True,
                           writes=(Target("bloom_down1", "rgba16f", Relative(0.5)),))
"""

# The same, and a system that switches bloom on in its second frame through the menu's
# model, as the F1 menu's toggle does.
TOGGLER = GLOW + """
    from engine.schedule import Phase, System
    from systems.menu import MenuModel

    class BloomSwitch(System):
        name = "bloom_switch"
        phase = Phase.RENDER
        reads = (MenuModel,)
        frames = 0

        def run(self, app, dt):
            self.frames += 1
            if self.frames == 2:
                app.resources[MenuModel].set("bloom.enabled", True)

    _mod = mod

    def mod(app):
        _mod(app)
        app.add_system(BloomSwitch())
"""

BROKEN_SHADER = """
    from pathlib import Path

    from engine.gpu.resources import HdrSlot
    from systems.post import fullscreen_effect

    def mod(app):
        Path(__file__).with_name("broken.frag").write_text("void main() { this is not GLSL }")
        fullscreen_effect(app, "broken.effect", "broken.frag", slot=HdrSlot.LENS,
                          root=Path(__file__).parent)
"""

THIRD_FRAME = """
    from engine.schedule import Phase, System

    class Fragile(System):
        name = "fragile"
        phase = Phase.RENDER
        frames = 0

        def run(self, app, dt):
            self.frames += 1
            if self.frames == 3:
                raise RuntimeError("frame three")

    def mod(app):
        app.add_system(Fragile())
"""

# name, source, settings, frames, the stage its report names, a word of its cause
CASES = [
    ("glow", GLOW, {"bloom.enabled": "true"}, 2, "frame graph (pass 'glow.down')", "bloom_down1"),
    ("broken", BROKEN_SHADER, {}, 2, "pass 'broken.effect'", "broken.frag"),
    ("fragile", THIRD_FRAME, {}, 4, "system 'fragile'", "frame three"),
    ("glow", TOGGLER, {}, 4, "frame graph (pass 'glow.down')", "bloom_down1"),
]
IDS = ["conflicting pass", "shader error", "raises on frame 3", "setting change at run time"]


def _mod_file(tmp_path: Path, name: str, source: str) -> Path:
    path = tmp_path / f"{name}.py"
    path.write_text(textwrap.dedent(source))
    return path


@pytest.mark.parametrize("name, source, settings, frames, stage, cause", CASES, ids=IDS)
def test_a_failing_mod_is_dropped_and_the_frames_go_on(tmp_path, gl_ctx, name, source, settings,
                                                       frames, stage, cause):
    app = build_app(gl=gl_ctx, size=(64, 36), mods=[_mod_file(tmp_path, name, source)],
                    use_entry_points=False, script="idle",
                    config={"scene": "mesh", "settings": settings})
    try:
        for _ in range(frames):
            app.frame(1 / 60)
            assert app.runtime.read_output().shape[:2] == (36, 64)  # every frame is drawn
        (report,) = app.mod_reports
        assert (report.name, report.stage) == (name, stage) and cause in report.message
        assert not [s for s in app.systems if s.owner == name]
        assert not [p for p in app.graph.passes if p.owner == name]
        assert app.frame_index == frames
    finally:
        app.close()


def test_the_menu_switching_bloom_on_drops_the_conflicting_mod_not_bloom(tmp_path, gl_ctx):
    app = build_app(gl=gl_ctx, size=(64, 36), mods=[_mod_file(tmp_path, "glow", GLOW)],
                    use_entry_points=False, script="idle", config={"scene": "mesh"})
    try:
        app.frame(1 / 60)
        assert not app.mod_reports and "glow.down" in [p.name for p in app.compiled.passes]
        app.resources[MenuModel].set("bloom.enabled", True)
        app.frame(1 / 60)
        app.frame(1 / 60)
        assert [r.name for r in app.mod_reports] == ["glow"]
        live = [p.name for p in app.compiled.passes]
        assert "bloom.apply" in live and "glow.down" not in live
    finally:
        app.close()


def _terra(*args: str, timeout: float = 180) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "game.cli", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def _render_args(tmp_path: Path, mod: Path, settings: dict[str, str], frames: int) -> list[str]:
    sets = [a for k, v in settings.items() for a in ("--set", f"{k}={v}")]
    return ["render", "--scene", "mesh", "--size", "64x36", "--frames", str(frames),
            "--ticks-per-frame", "1", "--script", "idle", "--no-entry-point-mods",
            "--mod", str(mod), "--out", str(tmp_path / "out"), *sets]


@pytest.mark.parametrize("name, source, settings, frames, stage, cause", CASES, ids=IDS)
def test_strict_mods_make_each_failure_one_error_line(tmp_path, name, source, settings, frames,
                                                      stage, cause):
    mod = _mod_file(tmp_path, name, source)
    res = _terra(*_render_args(tmp_path, mod, settings, frames), "--strict-mods")
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip() and "render:" in ln]
    assert lines == [ln for ln in res.stderr.splitlines() if ln.startswith("terra render: error:")]
    (line,) = lines
    assert line.startswith(f"terra render: error: mod {name!r} failed at {stage}: ")
    assert cause in line and "Traceback" not in res.stderr


def test_without_strict_mods_the_render_warns_once_and_finishes(tmp_path):
    mod = _mod_file(tmp_path, "glow", TOGGLER)
    res = _terra(*_render_args(tmp_path, mod, {}, 3))
    assert res.returncode == 0, res.stderr
    warnings = [ln for ln in res.stderr.splitlines() if "mod 'glow'" in ln]
    assert len(warnings) == 1, res.stderr
    assert warnings[0].startswith("terra: mod 'glow' failed at frame graph (pass 'glow.down'): ")
    assert warnings[0].endswith("; running without it")
    assert len(list((tmp_path / "out").glob("*.png"))) == 3


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="needs xvfb-run (apt-get install xvfb)")
def test_play_in_a_window_survives_the_menu_breaking_a_mod(tmp_path):
    mod = _mod_file(tmp_path, "glow", TOGGLER)
    res = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 640x480x24", sys.executable, "-m", "game.cli", "play",
         "--frames", "5", "--size", "160x100", "--scene", "mesh", "--no-entry-point-mods",
         "--mod", str(mod)],
        capture_output=True, text=True, timeout=180, cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 0, res.stderr
    assert "terra play: 5 frames" in res.stdout
    warnings = [ln for ln in res.stderr.splitlines() if "mod 'glow'" in ln]
    assert len(warnings) == 1 and "frame graph (pass 'glow.down')" in warnings[0], res.stderr
