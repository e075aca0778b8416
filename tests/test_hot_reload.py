"""Hot reload while playing: the frame loop `terra play` runs (App.frame with a file watch)
rebuilds a mod's shader, or any engine program (terrain, vegetation, shadow casters), and
swaps in an edited mod file at the next frame; a broken edit keeps the previous picture and
puts `file:line` in the HUD's errors; fixing the file recovers. Recordings note reloads; a
replay refuses a mod's live edit."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from engine.hot_reload import FileWatch, HotReload, python_error
from engine.replay import Recording, ReplayError, verify
from game.scene import build_app
from systems.menu import reload_errors

ROOT = Path(__file__).resolve().parents[1]

# An LDR effect painting the picture `u_colour` times `tint.strength`, from tint.frag.
TINT_PY = """
    from dataclasses import dataclass
    from pathlib import Path

    from engine.gpu.handles import LDR
    from engine.gpu.resources import LdrSlot, Stage
    from engine.settings import SettingsGroup, setting
    from systems.post import fullscreen_effect

    COLOUR = {colour}


    @dataclass(slots=True)
    class TintSettings(SettingsGroup):
        group = "tint"
        strength: float = setting(1.0, "how bright", range=(0.0, 1.0))


    def mod(app):
        s = app.settings.add(TintSettings)
        {extra}
        fullscreen_effect(app, "tint", "tint.frag", stage=Stage.LDR_POST, slot=LdrSlot.GRADE,
                          source=LDR, root=Path(__file__).parent,
                          uniforms=lambda: {{"u_colour": COLOUR, "u_strength": s.strength}})
"""

TINT_FRAG = """in vec2 v_uv;
uniform sampler2D t_source;
uniform vec3 u_colour;
uniform float u_strength;
out vec4 o_colour;

void main() {
    vec4 c = texture(t_source, v_uv);
    o_colour = vec4(u_colour * u_strength * WEIGHT + 0.0 * c.rgb, 1.0);
}
"""


def _write(path: Path, text: str) -> None:
    """Write a new version; a coarse file clock must still see a new time."""
    before = path.stat().st_mtime_ns if path.exists() else 0
    path.write_text(text)
    if path.stat().st_mtime_ns <= before:
        os.utime(path, ns=(before + 1_000_000, before + 1_000_000))


def _mod_source(colour: str = "(1.0, 0.0, 0.0)", extra: str = "pass") -> str:
    return textwrap.dedent(TINT_PY).format(colour=colour, extra=extra)


def _frag(weight: str = "1.0") -> str:
    return TINT_FRAG.replace("WEIGHT", weight)


@pytest.fixture
def tint(tmp_path):
    py, frag = tmp_path / "tint.py", tmp_path / "tint.frag"
    _write(py, _mod_source())
    _write(frag, _frag())
    return py, frag


def _app(gl_ctx, py: Path):
    app = build_app(gl=gl_ctx, size=(64, 36), mods=[py], use_entry_points=False,
                    script="idle", config={"scene": "mesh"})
    app.hot_reload = HotReload(interval=0.0)  # look every frame
    return app


def _picture(app) -> np.ndarray:
    app.frame(1 / 60)
    return app.runtime.read_output()[..., :3].astype(np.float32)


def _mean(app) -> np.ndarray:
    return _picture(app).reshape(-1, 3).mean(axis=0)


def _within_two_frames(app, wanted) -> np.ndarray:
    for _ in range(2):
        colour = _mean(app)
        if wanted(colour):
            return colour
    raise AssertionError(f"two frames after the edit the picture is still {colour}")


@pytest.mark.gl
def test_an_edited_shader_changes_the_next_frames_and_a_broken_edit_keeps_the_old_one(
        gl_ctx, tint):
    py, frag = tint
    app = _app(gl_ctx, py)
    try:
        red = _mean(app)
        assert red[0] > 200 and red[1] < 30 and red[2] < 30
        _write(frag, _frag("0.5"))  # half as bright
        half = _within_two_frames(app, lambda c: abs(c[0] - red[0] / 2) < 20)
        assert not reload_errors(app)

        broken = _frag("0.5").replace("vec4 c = texture(t_source, v_uv);",
                                      "vec4 c = texture(t_source, v_uv);\n    not glsl here;")
        _write(frag, broken)
        for _ in range(3):
            assert np.allclose(_mean(app), half, atol=2)  # the previous program still runs
        (error,) = reload_errors(app)
        line = broken.splitlines().index("    not glsl here;") + 1
        assert f"{frag.resolve().as_posix()}:{line}:" in error, error
        assert not app.mod_reports  # not dropped: the old version is running
        events = app.hot_reload.events
        assert events[0].error is None and events[-1].error is not None

        _write(frag, _frag("1.0"))  # fixed
        _within_two_frames(app, lambda c: abs(c[0] - red[0]) < 5)
        assert not reload_errors(app)
    finally:
        app.close()


@pytest.mark.gl
def test_an_edited_mod_file_is_swapped_in_with_its_setting_value_kept(gl_ctx, tint):
    py, _ = tint
    app = _app(gl_ctx, py)
    try:
        app.settings.set("tint.strength", 0.5)
        dim_red = _mean(app)
        assert 100 < dim_red[0] < 160 and dim_red[2] < 30

        _write(py, _mod_source(colour="(0.0, 0.0, 1.0)"))  # blue now
        dim_blue = _within_two_frames(app, lambda c: c[2] > 100 and c[0] < 30)
        assert abs(dim_blue[2] - dim_red[0]) < 5  # still at strength 0.5
        assert app.settings.value("tint.strength") == 0.5
        assert [s for s in app.graph.passes if s.owner == "tint"][0].name == "tint"
        assert len([p for p in app.graph.passes if p.name == "tint"]) == 1

        source = _mod_source(colour="(0.0, 1.0, 0.0)", extra="raise RuntimeError('half way')")
        _write(py, source)
        for _ in range(3):
            assert np.allclose(_mean(app), dim_blue, atol=2)  # the previous version runs
        (error,) = reload_errors(app)
        line = source.splitlines().index("    raise RuntimeError('half way')") + 1
        assert f"{py.resolve()}:{line}: RuntimeError: half way" in error, error
        assert app.settings.value("tint.strength") == 0.5 and not app.mod_reports

        _write(py, _mod_source(colour="(0.0, 1.0, 0.0)", extra="x = (")) # a syntax error
        _mean(app)
        (error,) = reload_errors(app)
        assert f"{py.resolve()}:" in error and "SyntaxError" in error, error

        _write(py, _mod_source(colour="(0.0, 1.0, 0.0)"))  # fixed: green, same strength
        green = _within_two_frames(app, lambda c: c[1] > 100 and c[2] < 30)
        assert abs(green[1] - dim_red[0]) < 5 and not reload_errors(app)
    finally:
        app.close()


# A mod with a system that logs its set-up and teardown, by version, beside itself.
COUNTER_PY = """
    from pathlib import Path

    from engine.schedule import Phase, System

    LOG = Path(__file__).with_name("log.txt")
    VERSION = {version}


    class Counter(System):
        name = "counter"
        phase = Phase.SIM

        def setup(self, app):
            with LOG.open("a") as f:
                f.write(f"up {{VERSION}}\\n")

        def teardown(self, app):
            with LOG.open("a") as f:
                f.write(f"down {{VERSION}}\\n")


    def mod(app):
        app.add_system(Counter())
        {extra}
"""


@pytest.mark.gl
def test_a_swapped_mod_tears_its_old_systems_down_and_sets_the_new_ones_up(gl_ctx, tmp_path):
    py = tmp_path / "counter.py"
    _write(py, textwrap.dedent(COUNTER_PY).format(version=1, extra="pass"))
    app = _app(gl_ctx, py)
    log = tmp_path / "log.txt"
    try:
        _mean(app)
        _write(py, textwrap.dedent(COUNTER_PY).format(version=2, extra="pass"))
        _mean(app)
        assert log.read_text().split("\n")[:-1] == ["up 1", "up 2", "down 1"]
        _write(py, textwrap.dedent(COUNTER_PY).format(version=3, extra="app.add_system(None)"))
        _mean(app)  # fails after registering its system: version 2 stays, set up once
        assert log.read_text().split("\n")[:-1] == ["up 1", "up 2", "down 1"]
        assert [s.name for s in app.order].count("counter") == 1 and reload_errors(app)
        ticks = app.clock.tick
        _mean(app)
        assert app.clock.tick > ticks and not app.mod_reports  # version 2 still ticks
    finally:
        app.close()
    assert log.read_text().split("\n")[:-1] == ["up 1", "up 2", "down 1", "down 2"]


@pytest.mark.gl
def test_a_mod_edit_that_breaks_its_shader_keeps_the_old_version(gl_ctx, tint):
    py, _ = tint
    app = _app(gl_ctx, py)
    try:
        red = _mean(app)
        _write(py, _mod_source().replace('"tint.frag", stage', '"missing.frag", stage'))
        for _ in range(2):
            assert np.allclose(_mean(app), red, atol=2)
        (error,) = reload_errors(app)
        assert "missing.frag" in error and not app.mod_reports
        assert [p.name for p in app.graph.passes if p.owner == "tint"] == ["tint"]
        assert app.settings.value("tint.strength") == 1.0

        _write(py.with_name("missing.frag"), _frag("0.0"))  # the shader it wants: now there
        _within_two_frames(app, lambda c: c.max() < 5)
        assert not reload_errors(app)
    finally:
        app.close()


@pytest.mark.gl
def test_a_mod_dropped_for_its_shader_at_start_loads_once_the_shader_is_fixed(gl_ctx, tint):
    py, frag = tint
    _write(frag, _frag().replace("void main() {", "void main() {\n    not glsl;"))
    app = _app(gl_ctx, py)
    try:
        _mean(app)
        (report,) = app.mod_reports
        assert report.name == "tint" and "tint.frag:8:" in report.message, report
        _write(frag, _frag())
        _within_two_frames(app, lambda c: c[0] > 200 and c[1] < 30)
        assert "tint" not in app.dropped and not reload_errors(app)
    finally:
        app.close()


@pytest.mark.gl
def test_the_hud_and_the_menu_draw_the_reload_errors(gl_ctx, tint):
    py, frag = tint
    _write(frag, _frag("0.0"))  # a black picture: red pixels are the errors' text
    app = build_app(gl=gl_ctx, size=(320, 180), mods=[py], use_entry_points=False,
                    script="idle", config={"scene": "mesh",
                                           "settings": {"hud.enabled": "true"}})
    app.hot_reload = HotReload(interval=0.0)

    def red_pixels() -> int:
        rgb = _picture(app)
        return int(((rgb[..., 0] > 120) & (rgb[..., 0] > rgb[..., 1] + 60)).sum())

    try:
        assert red_pixels() == 0
        _write(frag, _frag("0.0").replace("void main() {", "void main() {\n    not glsl;"))
        assert red_pixels() > 20  # the HUD's error line
        app.settings.set("hud.enabled", False)
        app.settings.set("menu.enabled", True)
        assert red_pixels() > 20  # the menu's
        _write(frag, _frag("0.0"))
        assert red_pixels() == 0
    finally:
        app.close()


@pytest.mark.gl
def test_a_mod_dropped_at_start_loads_once_its_file_is_fixed(gl_ctx, tint):
    py, _ = tint
    _write(py, _mod_source(extra="raise RuntimeError('not yet')"))
    app = _app(gl_ctx, py)
    try:
        before = _mean(app)
        assert [r.name for r in app.mod_reports] == ["tint"]
        _write(py, _mod_source())
        _within_two_frames(app, lambda c: c[0] > 200 and c[1] < 30)
        assert not np.allclose(before, _mean(app), atol=2)
        assert "tint" not in app.dropped
    finally:
        app.close()


@pytest.mark.gl
def test_an_edited_include_rebuilds_the_programs_that_include_it(gl_ctx, tint):
    py, frag = tint
    include = frag.with_name("weight.glsl")
    _write(include, "const float WEIGHT_OF_INCLUDE = 1.0;\n")
    _write(frag, '#include "weight.glsl"\n' + _frag("WEIGHT_OF_INCLUDE"))
    app = _app(gl_ctx, py)
    try:
        red = _mean(app)
        assert red[0] > 200
        _write(include, "const float WEIGHT_OF_INCLUDE = 0.0;\n")
        _within_two_frames(app, lambda c: c.max() < 5)
    finally:
        app.close()


@pytest.mark.gl
def test_an_edit_between_the_start_and_the_first_frame_is_seen(gl_ctx, tint):
    py, frag = tint
    app = _app(gl_ctx, py)
    try:
        app.start()  # builds the program; the watch first looks in the first frame
        _write(frag, _frag("0.0"))
        _within_two_frames(app, lambda c: c.max() < 5)
    finally:
        app.close()


# Edits of the engine's geometry shaders that paint what they draw magenta.
MAGENTA = {
    "clipmap": ("clipmap/clipmap.frag", "o_albedo = vec4(albedo, 1.0);",
                "o_albedo = vec4(albedo * vec3(1.0, 0.0, 1.0), 1.0);"),
    "vegetation": ("vegetation/gbuffer.frag", "o_albedo = vec4(texel.rgb * u_kd, 1.0);",
                   "o_albedo = vec4(1.0, 0.0, 1.0, 1.0);"),
}


@pytest.fixture
def engine_shaders(tmp_path, monkeypatch):
    """A copy of shaders/ that the engine's programs are built and rebuilt from."""
    import engine.gpu.shaders

    copy = tmp_path / "shaders"
    shutil.copytree(engine.gpu.shaders.SHADERS, copy)
    monkeypatch.setattr(engine.gpu.shaders, "SHADERS", copy)
    return copy


def _demo(gl_ctx, config):
    app = build_app(gl=gl_ctx, size=(64, 36), use_entry_points=False, script="idle",
                    config=config)
    app.hot_reload = HotReload(interval=0.0)
    return app


def _until(app, wanted, measure=_picture):
    """The first of the next two frames' `measure` that is `wanted`."""
    for _ in range(2):
        value = measure(app)
        if wanted(value):
            return value
    raise AssertionError(f"two frames after the edit it is still {np.mean(value)}")


def _magenta(picture: np.ndarray, before: np.ndarray) -> int:
    """Pixels that turned magenta since `before`."""
    def tint(p: np.ndarray) -> np.ndarray:
        return p[..., 0] + p[..., 2] - 2 * p[..., 1]
    return int((tint(picture) - tint(before) > 60).sum())


@pytest.mark.gl
@pytest.mark.parametrize("edit", list(MAGENTA))
def test_an_edited_engine_geometry_shader_changes_the_next_frames_and_a_broken_edit_keeps_them(
        gl_ctx, engine_shaders, edit):
    rel, line, magenta = MAGENTA[edit]
    frag = engine_shaders / rel
    source = frag.read_text()
    assert line in source
    app = _demo(gl_ctx, {"scene": "world"})
    try:
        _picture(app)
        before = _picture(app)
        _write(frag, source.replace(line, magenta))
        edited = _until(app, lambda p: _magenta(p, before) > 50)
        assert not reload_errors(app)

        broken = source.replace(line, magenta).replace("void main() {",
                                                       "void main() {\n    not glsl here;")
        _write(frag, broken)
        for _ in range(3):
            assert np.abs(_picture(app) - edited).mean() < 1  # the edited program still runs
        (error,) = reload_errors(app)
        number = broken.splitlines().index("    not glsl here;") + 1
        assert f"{frag.resolve().as_posix()}:{number}:" in error, error
        assert not app.mod_reports

        _write(frag, source)  # fixed: the first picture again
        _until(app, lambda p: np.abs(p - before).mean() < 1)
        assert not reload_errors(app)
    finally:
        app.close()


@pytest.mark.gl
def test_an_edited_depth_only_shader_redraws_the_kept_shadow_tiles(gl_ctx, engine_shaders):
    frag = engine_shaders / "common" / "depth_only.frag"
    source = frag.read_text()
    app = _demo(gl_ctx, {"scene": "mesh", "settings": {
        "shadow.resolution": "128", "shadow.cascades": "1", "shadow.distance": "150"}})

    def cast(app) -> float:  # the share of the shadow atlas something was drawn into
        app.frame(1 / 60)
        depth = np.frombuffer(app.runtime.texture("shadow_map").read(), np.float32)
        return float((depth < 1.0).mean())

    try:
        cast(app)
        before = cast(app)
        assert cast(app) == before  # kept: the same tile
        _write(frag, source.replace("void main() {", "void main() {\n    discard;"))
        _until(app, lambda c: c < before / 2, cast)  # the terrain casts nothing now
        _write(frag, source)
        _until(app, lambda c: abs(c - before) < 0.005, cast)
    finally:
        app.close()


@pytest.mark.gl
@pytest.mark.parametrize("scene", ["world", "mesh"])
def test_every_program_the_demo_builds_is_watched(gl_ctx, monkeypatch, scene):
    from engine.gpu.program import ReloadableProgram

    made: list[ReloadableProgram] = []
    init = ReloadableProgram.__init__

    def recording(self, *args, **kwargs):
        init(self, *args, **kwargs)
        made.append(self)

    monkeypatch.setattr(ReloadableProgram, "__init__", recording)
    app = _demo(gl_ctx, {"scene": scene})
    try:
        _picture(app)
        watched = {id(obj) for _, obj in app.reloadables}
        labels = {obj.label for _, obj in app.reloadables}
        assert len(made) > 10 and [p.label for p in made if id(p) not in watched] == []
        geometry = {"world": {"clipmap/clipmap.frag", "vegetation/gbuffer.frag",
                              "vegetation/impostor.frag", "water/material.frag"},
                    "mesh": {"terrain_mesh/mesh.frag"}}[scene]
        depth = {"common/depth_only.frag", "vegetation/shadow.frag",
                 "vegetation/impostor_depth.frag", "water/depth.frag"}
        assert geometry | depth <= labels, (geometry | depth) - labels
    finally:
        app.close()


def test_the_watch_looks_at_most_once_per_interval(tmp_path):
    path = tmp_path / "a.frag"
    path.write_text("one")
    now = [0.0]
    watch = FileWatch(interval=1.0, clock=lambda: now[0])
    watch.watch(path)
    assert watch.changed() == []
    path.write_text("three")  # another size: a change even on a coarse file clock
    now[0] = 0.5
    assert watch.changed() == []  # too soon: not even a stat
    now[0] = 1.5
    assert watch.changed() == [path]
    now[0] = 3.0
    assert watch.changed() == []
    path.unlink()  # an editor saving by rename: gone for a moment is a change too
    now[0] = 4.5
    assert watch.changed() == [path]


def test_one_file_behind_two_programs_is_one_reload_failing_if_either_fails(tmp_path):
    from types import SimpleNamespace

    path = tmp_path / "x.frag"
    path.write_text("v1")

    class Program:
        label = "x.frag"
        files = [path]

        def __init__(self, fails_on: str) -> None:
            self.fails_on = fails_on

        def reload(self) -> None:
            if path.read_text() == self.fails_on:
                raise ValueError(f"variant fails on {self.fails_on}")

    app = SimpleNamespace(reloadables=[(None, Program("v2")), (None, Program("v3"))],
                          mod_files={}, read_files={}, retry_files={}, dropped=set(),
                          clock=SimpleNamespace(tick=0))
    watch = HotReload(interval=0.0)
    assert watch.poll(app) == []
    for text, error in (("v2", "fails on v2"), ("v3", "fails on v3"), ("v4", None)):
        _write(path, text)
        (event,) = watch.poll(app)
        assert event.name == "x.frag" and (event.error is None) == (error is None)
        assert (error or "-") in (event.error or "-")
        assert bool(watch.errors) == (error is not None)


def test_python_errors_name_the_line_in_the_mod_file(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("x = 1\ny = (\n")
    try:
        compile(path.read_text(), str(path), "exec")
    except SyntaxError as exc:
        assert python_error(exc, path).startswith(f"{path}:2: SyntaxError: ")
    try:
        exec(compile("def f():\n    raise ValueError('no')\nf()\n", str(path), "exec"), {})
    except ValueError as exc:
        assert python_error(exc, path) == f"{path}:2: ValueError: no"
    assert python_error(KeyError("k"), path) == f"{path}: KeyError: 'k'"
    inside = ROOT / "game" / "mods" / "vignette.py"
    assert python_error(KeyError("k"), inside) == "game/mods/vignette.py: KeyError: 'k'"


def _recording(reloads: list[tuple[int, str, str]]) -> Recording:
    rec = Recording(seed=3, config={"scene": "mesh"}, ticks=4, hash_every=4, reloads=reloads)
    rec.hashes = {3: {"camera": "00ff"}}
    return rec


def test_recordings_keep_their_reloads_and_a_replay_refuses_a_mods_edit(tmp_path):
    rec = _recording([(1, "shader", "post/tint.frag"), (2, "mod", "tint")])
    again = Recording.loads(rec.dumps())
    assert again.reloads == rec.reloads and not again.modified
    with pytest.raises(ReplayError, match=r"mod 'tint' was reloaded .* before tick 2"):
        verify(again, lambda r: pytest.fail("no app is built"))


@pytest.mark.gl
def test_a_recording_notes_reloads_replays_shader_ones_and_refuses_a_mods(gl_ctx, tint,
                                                                          tmp_path):
    from engine.input import InputSource
    from engine.replay import Recorder
    from game.commands.replay import _make_app

    py, frag = tint

    def record(edit) -> Recording:
        app = _app(gl_ctx, py)
        try:
            app.start()
            recorder = Recorder(app, app.resources[InputSource])  # as terra play --record
            for _ in range(2):
                _mean(app)
            edit()
            for _ in range(2):
                _mean(app)
            return recorder.finish(app)
        finally:
            app.close()

    shader_only = record(lambda: _write(frag, _frag("0.5")))
    with_mod = record(lambda: _write(py, _mod_source(colour="(0.0, 0.0, 1.0)")))
    assert [r[1:] for r in shader_only.reloads] == [("shader", "tint.frag")]
    assert [r[1:] for r in with_mod.reloads] == [("mod", "tint")]
    assert 0 < with_mod.reloads[0][0] < with_mod.ticks
    for rec, name in ((shader_only, "shader.replay"), (with_mod, "mod.replay")):
        rec.save(tmp_path / name)
    divergence, checks = verify(Recording.load(tmp_path / "shader.replay"),
                                lambda rec: _make_app(rec, [py]))
    assert divergence is None and checks > 0
    with pytest.raises(ReplayError, match=r"mod 'tint' was reloaded from its edited file"):
        verify(Recording.load(tmp_path / "mod.replay"), lambda rec: _make_app(rec, [py]))
    res = subprocess.run([sys.executable, "-m", "game.cli", "replay", str(tmp_path / "mod.replay"),
                          "--verify"], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    (line,) = res.stderr.strip().splitlines()
    assert line.startswith("terra replay: error: mod 'tint' was reloaded"), line


@pytest.mark.parametrize("line", ["r 9 mod tint", "r 1 texture a.png", "r 1 mod", "r x mod a"])
def test_malformed_reload_lines_are_refused_with_their_line(line):
    text = _recording([]).dumps().replace("ticks 4\n", f"ticks 4\n{line}\n")
    with pytest.raises(ReplayError, match=r"replay:\d+: malformed line"):
        Recording.loads(text)


class _Lines:
    """The lines a process writes to one of its pipes, read as they come."""

    def __init__(self, pipe) -> None:
        self.lines: list[str] = []
        self.thread = threading.Thread(target=lambda: self.lines.extend(pipe), daemon=True)
        self.thread.start()

    def wait_for(self, proc, text: str, timeout: float = 120) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and proc.poll() is None:
            if any(text in line for line in self.lines):
                return True
            time.sleep(0.1)
        return any(text in line for line in self.lines)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="needs Xvfb (apt-get install xvfb)")
@pytest.mark.parametrize("watch", [True, False], ids=["watching", "--no-watch"])
def test_terra_play_reloads_an_edited_shader_unless_told_not_to(display, tint, watch):
    py, frag = tint
    env = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(ROOT)}
    env.pop("WAYLAND_DISPLAY", None)
    proc = subprocess.Popen([sys.executable, "-m", "game.cli", "play", "--size", "96x54",
                             "--scene", "mesh", "--no-entry-point-mods", "--mod", str(py),
                             *([] if watch else ["--no-watch"])],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=env)
    out, err = _Lines(proc.stdout), _Lines(proc.stderr)
    try:
        assert out.wait_for(proc, "terra play: 96x54"), err.lines
        assert any("reloading shaders" in line for line in out.lines) == watch
        broken = _frag().replace("void main() {", "void main() {\n    not glsl;")
        _write(frag, broken)
        line = broken.splitlines().index("    not glsl;") + 1
        if watch:  # the error, with file and line, on stderr; then the fix is reloaded
            assert err.wait_for(proc, f"{frag.resolve().as_posix()}:{line}:"), err.lines
            _write(frag, _frag("0.5"))
            assert out.wait_for(proc, "terra: reloaded shader tint.frag"), out.lines
        else:  # eight looks of the watcher later (one per 0.25 s), nothing was reloaded
            time.sleep(2)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        proc.wait(60)
    out.thread.join(10)
    err.thread.join(10)
    assert proc.returncode == 130 and not any("Traceback" in ln for ln in err.lines), err.lines
    assert any("frames" in line for line in out.lines), out.lines
    if not watch:
        assert not [ln for ln in out.lines + err.lines if "reload" in ln and "terra:" in ln]
