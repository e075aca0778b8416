"""Reloadable programs: a reload swaps the program under the vertex arrays made through it,
keeps uniform values, and leaves everything as it was when the new version fails."""

from __future__ import annotations

import moderngl
import numpy as np
import pytest

from engine.gpu.program import ReloadableProgram, load_program
from engine.gpu.shaders import ShaderError
from engine.hot_reload import collecting

pytestmark = pytest.mark.gl

VERT = """in vec2 in_pos;
in float in_shade;
out float v_shade;
void main() {
    v_shade = SHADE;
    gl_Position = vec4(in_pos, 0.0, 1.0);
}
"""

FRAG = """in float v_shade;
uniform vec3 u_colour;
out vec4 o_colour;
void main() {
    o_colour = vec4(u_colour * WEIGHT * v_shade, 1.0);
}
"""

SIZE = (4, 4)


def shaders(tmp_path, weight: str = "1.0", shade: str = "in_shade") -> None:
    (tmp_path / "t.vert").write_text(VERT.replace("SHADE", shade))
    (tmp_path / "t.frag").write_text(FRAG.replace("WEIGHT", weight))


@pytest.fixture
def target(gl_ctx):
    tex = gl_ctx.texture(SIZE, 4)
    fbo = gl_ctx.framebuffer(color_attachments=[tex])
    triangle = gl_ctx.buffer(np.array([-1, -1, 1, 3, -1, 1, -1, 3, 1], np.float32).tobytes())
    yield fbo, triangle
    for obj in (fbo, tex, triangle):
        obj.release()


def draw(gl, fbo, vao) -> np.ndarray:
    """The mean rgb of the target after drawing `vao` over all of it."""
    fbo.use()
    fbo.clear(0.0, 0.0, 0.0, 1.0)
    gl.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
    vao.render()
    rgb = np.frombuffer(fbo.read(components=3), np.uint8).reshape(-1, 3)
    return rgb.mean(axis=0)


def test_a_reloaded_program_draws_its_vertex_arrays_with_the_new_shader(gl_ctx, tmp_path,
                                                                        target):
    fbo, triangle = target
    shaders(tmp_path)
    prog = ReloadableProgram(gl_ctx, "t.vert", "t.frag", root=tmp_path)
    try:
        vao = prog.vertex_array([(triangle, "2f 1f", "in_pos", "in_shade")])
        prog["u_colour"].value = (1.0, 0.5, 0.0)
        assert np.allclose(draw(gl_ctx, fbo, vao), (255, 128, 0), atol=1)
        old = prog.program
        shaders(tmp_path, weight="0.5")
        prog.reload()
        assert prog.program is not old and isinstance(old.mglo, moderngl.InvalidObject)
        assert prog["u_colour"].value == pytest.approx((1.0, 0.5, 0.0))  # kept
        assert vao.vao.program is prog.program
        other = ReloadableProgram(gl_ctx, "t.vert", "t.frag", root=tmp_path)
        other["u_colour"].value = (0.0, 0.0, 1.0)
        assert np.allclose(draw(gl_ctx, fbo, other.vertex_array(
            [(triangle, "2f 1f", "in_pos", "in_shade")])), (0, 0, 128), atol=1)
        assert np.allclose(draw(gl_ctx, fbo, vao), (128, 64, 0), atol=1)  # same handle
        other.release()
    finally:
        prog.release()


def test_a_failed_reload_keeps_the_program_and_its_vertex_arrays(gl_ctx, tmp_path, target):
    fbo, triangle = target
    shaders(tmp_path)
    prog = ReloadableProgram(gl_ctx, "t.vert", "t.frag", root=tmp_path)
    try:
        vao = prog.vertex_array([(triangle, "2f 1f", "in_pos", "in_shade")])
        prog["u_colour"].value = (0.0, 1.0, 0.0)
        before, array = prog.program, vao.vao
        (tmp_path / "t.frag").write_text(FRAG.replace("WEIGHT", "1.0").replace(
            "void main() {", "void main() {\n    not glsl;"))
        with pytest.raises(ShaderError, match=f"{tmp_path.resolve().as_posix()}/t.frag:5:"):
            prog.reload()
        assert prog.program is before and vao.vao is array
        assert np.allclose(draw(gl_ctx, fbo, vao), (0, 255, 0), atol=1)
    finally:
        prog.release()


def test_an_attribute_the_edit_stops_reading_does_not_fail_the_reload(gl_ctx, tmp_path,
                                                                      target):
    fbo, triangle = target
    shaders(tmp_path)
    prog = ReloadableProgram(gl_ctx, "t.vert", "t.frag", root=tmp_path)
    try:
        vao = prog.vertex_array([(triangle, "2f 1f", "in_pos", "in_shade")])
        prog["u_colour"].value = (1.0, 1.0, 1.0)
        shaders(tmp_path, shade="0.25")  # in_shade is gone from the program
        prog.reload()
        assert "in_shade" not in prog
        assert np.allclose(draw(gl_ctx, fbo, vao), (64, 64, 64), atol=1)
    finally:
        prog.release()


def test_released_arrays_and_arrays_over_released_buffers_are_not_rebuilt(gl_ctx, tmp_path,
                                                                         target):
    _, triangle = target
    shaders(tmp_path)
    prog = ReloadableProgram(gl_ctx, "t.vert", "t.frag", root=tmp_path)
    gone = gl_ctx.buffer(reserve=36)
    try:
        kept = prog.vertex_array([(triangle, "2f 1f", "in_pos", "in_shade")])
        released = prog.vertex_array([(triangle, "2f 1f", "in_pos", "in_shade")])
        stale = prog.vertex_array([(gone, "2f 1f", "in_pos", "in_shade")])
        released.release()
        gone.release()  # its owner makes a new array over the new buffer before drawing
        assert prog.arrays == [kept, stale] and stale.stale and not kept.stale
        prog.reload()
        assert prog.arrays == [kept]
    finally:
        prog.release()
    assert isinstance(kept.vao.mglo, moderngl.InvalidObject)  # released with its program


def test_it_reads_like_a_moderngl_program_and_announces_itself(gl_ctx, tmp_path):
    shaders(tmp_path)
    with collecting() as found:
        prog = load_program(gl_ctx, "t.vert", "t.frag", root=tmp_path)
    try:
        assert found == [prog] and prog.label == "t.frag"
        assert prog.files == [(tmp_path / "t.vert").resolve(), (tmp_path / "t.frag").resolve()]
        assert list(prog) == list(prog.program) and "u_colour" in prog and "u_nope" not in prog
        assert prog.get("u_nope") is None and isinstance(prog["u_colour"], moderngl.Uniform)
        prog["u_colour"] = (0.25, 0.5, 1.0)
        assert prog.program["u_colour"].value == pytest.approx((0.25, 0.5, 1.0))
    finally:
        prog.release()


def test_a_uniform_set_once_survives_a_version_that_does_not_read_it(gl_ctx, tmp_path,
                                                                     target):
    fbo, triangle = target
    shaders(tmp_path)
    prog = ReloadableProgram(gl_ctx, "t.vert", "t.frag", root=tmp_path)
    try:
        vao = prog.vertex_array([(triangle, "2f 1f", "in_pos", "in_shade")])
        prog["u_colour"].value = (0.0, 0.5, 1.0)
        (tmp_path / "t.frag").write_text(FRAG.replace("u_colour * WEIGHT * v_shade",
                                                      "vec3(1.0, 0.0, 0.0)"))  # unread
        prog.reload()
        assert "u_colour" not in prog
        shaders(tmp_path)  # reads it again
        prog.reload()
        assert np.allclose(draw(gl_ctx, fbo, vao), (0, 128, 255), atol=1)
    finally:
        prog.release()
