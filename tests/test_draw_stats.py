"""What a frame submits: draw calls, instances, triangles, state changes and binds, per pass
and per frame, in the profile's summary, its trace and the HUD."""

from __future__ import annotations

import json

import moderngl
import numpy as np
import pytest

from engine.gpu.draw_stats import COUNTER, COUNTS, DrawCounts, note_draw, triangles
from game.commands.profile import profile_app
from game.scene import build_app


def test_triangles_follow_the_primitive_mode():
    assert triangles(moderngl.TRIANGLES, 6) == 2
    assert triangles(moderngl.TRIANGLE_STRIP, 4) == 2
    assert triangles(moderngl.TRIANGLE_FAN, 5) == 3
    assert triangles(moderngl.TRIANGLE_STRIP, 1) == 0
    assert triangles(moderngl.TRIANGLES_ADJACENCY, 12) == 2
    assert triangles(moderngl.POINTS, 100) == triangles(moderngl.LINES, 100) == 0


@pytest.mark.gl
def test_a_draw_counts_its_instances_triangles_and_a_program_change(gl_ctx):
    vert = "#version 330\nin vec2 a; void main() { gl_Position = vec4(a, 0.0, 1.0); }"
    frag = "#version 330\nout vec4 c; void main() { c = vec4(1.0); }"
    one, two = (gl_ctx.program(vertex_shader=vert, fragment_shader=frag) for _ in range(2))
    buf = gl_ctx.buffer(np.zeros(12, np.float32).tobytes())  # six vertices: two triangles
    a, b = gl_ctx.vertex_array(one, [(buf, "2f", "a")]), gl_ctx.vertex_array(two, [(buf, "2f", "a")])
    before = COUNTER.totals.copy()
    note_draw(a)  # uncounted: no frame is being profiled
    assert COUNTER.totals.minus(before).draws == 0
    COUNTER.enabled = True  # as the graph sets it for a profiled frame
    try:
        for vao, instances in ((a, -1), (a, 5), (b, -1), (a, 1)):
            note_draw(vao, instances=instances)
        got = COUNTER.totals.minus(before)
        assert (got.draws, got.instances, got.triangles) == (4, 1 + 5 + 1 + 1, 2 * 8)
        assert got.program_binds in (3, 4)  # a, b, a (and a again if something drew in between)
        note_draw(a, moderngl.TRIANGLE_STRIP, vertices=4)
        assert COUNTER.totals.minus(before).triangles == 16 + 2
    finally:
        COUNTER.enabled = False
    for obj in (a, b, buf, one, two):
        obj.release()


def _profile(gl_ctx, tmp_path, **settings):  # type: ignore[no-untyped-def]
    app = build_app(gl=gl_ctx, size=(64, 36), profile=True, use_entry_points=False)
    for key, value in settings.items():
        app.settings.set(key.replace("__", "."), value)
    try:
        paths = profile_app(app, 3, tmp_path)
        units = {p.name: len(app.compiled.units[p.name]) for p in app.compiled.passes}
        passes = [p.name for p in app.compiled.passes]
    finally:
        app.close()
    return app.profiler, paths, units, passes


@pytest.mark.gl
def test_the_profile_counts_what_each_pass_submits(gl_ctx, tmp_path):
    prof, paths, units, passes = _profile(gl_ctx, tmp_path)
    by_pass: dict[tuple[int, str], DrawCounts] = {(f, n): c for f, n, c in prof.counts}
    frames = sorted({f for f, _ in by_pass})
    assert len(frames) == 3 and {n for _, n in by_pass} == set(passes)
    for f in frames:
        light = by_pass[(f, "lighting")]  # one full-screen triangle over its declared inputs
        assert (light.draws, light.triangles, light.texture_binds) == (1, 1, units["lighting"])
        terrain = by_pass[(f, "gbuffer.clipmap")]
        assert terrain.draws > 10 and terrain.triangles > 10 * terrain.draws
        plants = by_pass[(f, "gbuffer.vegetation")]
        assert plants.instances > plants.draws > 0
        total = prof.frame_counts()[f]
        for key in COUNTS:
            assert getattr(total, key) == sum(getattr(by_pass[(f, n)], key) for n in passes)
        assert total.state_changes >= len({n.split(".")[0] for n in passes}) // 2
    trace = json.loads(paths["trace"].read_text())
    counters = [e for e in trace["traceEvents"] if e["ph"] == "C" and e["name"] == "draws"]
    assert [e["args"]["draws"] for e in counters] == [prof.frame_counts()[f].draws for f in frames]
    clipmap = [e for e in trace["traceEvents"] if e["ph"] == "X" and e["cat"] == "pass"
               and e["name"] == "gbuffer.clipmap"]
    assert [e["args"]["triangles"] for e in clipmap] == [
        by_pass[(f, "gbuffer.clipmap")].triangles for f in frames]
    summary = paths["summary"].read_text()
    table = summary[summary.index("submitted per frame"):]
    assert "gbuffer.clipmap" in table and table.splitlines()[-1].startswith("frame")


@pytest.mark.gl
def test_switching_plants_off_removes_their_draws_from_the_frame(gl_ctx, tmp_path):
    with_plants = _profile(gl_ctx, tmp_path / "on")[0]
    without = _profile(gl_ctx, tmp_path / "off", vegetation__enabled=False)[0]
    on = with_plants.last_frame_counts()
    off = without.last_frame_counts()
    assert on is not None and off is not None
    plant_draws = sum(c.draws for f, n, c in with_plants.counts
                      if f == with_plants.frame - 1 and "vegetation" in n)
    assert plant_draws > 0 and on.draws - off.draws == plant_draws
    assert off.instances < on.instances and off.triangles < on.triangles


@pytest.mark.gl
def test_the_hud_shows_the_last_frames_draws(gl_ctx):
    from systems.menu import submitted_lines

    app = build_app(gl=gl_ctx, size=(160, 90), profile=True, use_entry_points=False)
    try:
        app.profiler.enabled = True
        app.start()
        app.settings.set("hud.enabled", True)
        assert submitted_lines(app.profiler.last_frame_counts()) == []  # nothing counted yet
        for _ in range(2):  # the second frame's HUD draws the first frame's counts
            app.frame(app.clock.dt)
        counts = app.profiler.last_frame_counts()
        assert counts is not None and counts.draws > 0
        lines = submitted_lines(counts)
        assert lines[0].startswith(f"{counts.draws} draws") and "k tris" in lines[0]
        hud = [c for f, n, c in app.profiler.counts if n == "ui.hud" and f == app.profiler.frame - 1]
        assert hud and hud[0].draws > 0  # the HUD itself is drawn, and counted
    finally:
        app.close()


def test_the_hud_shows_dashes_until_a_frame_time_was_measured():
    from systems.menu import FrameStats, rate_line

    stats = FrameStats()
    stats.tick(10.0)  # the first frame ends: no frame time yet
    assert rate_line(stats).split() == ["-", "fps", "-", "ms"]
    stats.tick(10.25)
    assert rate_line(stats).split() == ["4.0", "fps", "250.00", "ms"]
