"""The graph runtime on a real GL context: declared state, versions in ping-pong textures,
optional inputs, arrays and buffers."""

from __future__ import annotations

import numpy as np
import pytest

from engine.gpu.framegraph import FrameGraph
from engine.gpu.graph_runtime import GraphRuntime
from engine.gpu.resources import Buffer, FrameGraphError, PassState, Read, Stage, Target

pytestmark = pytest.mark.gl

CONSTANT = """
out vec4 o_colour;
uniform float u_value;
void main() { o_colour = vec4(u_value); }
"""
COPY_PLUS = """
in vec2 v_uv;
out vec4 o_colour;
uniform sampler2D t_source;
uniform sampler2D t_shadow;
uniform int u_has_shadow;
void main() {
    o_colour = texture(t_source, v_uv) + vec4(0.125) + vec4(texture(t_shadow, v_uv).r * 0.0625);
}
"""


def programs(gl, tmp_path):
    import shutil

    from engine.gpu.fullscreen import FullscreenProgram
    from engine.paths import SHADERS

    (tmp_path / "common").mkdir()
    shutil.copy(SHADERS / "common" / "fullscreen.vert", tmp_path / "common")
    out = {}
    for name, text in (("constant", CONSTANT), ("copy_plus", COPY_PLUS)):
        (tmp_path / f"{name}.frag").write_text(text)
        out[name] = FullscreenProgram(gl, f"{name}.frag", root=tmp_path)
    return out


def run(gl, graph):
    compiled = graph.compile((8, 8), int(gl.info["GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS"]))
    runtime = GraphRuntime(gl, graph, compiled)
    runtime.execute()
    data = np.frombuffer(runtime.texture(compiled.output).read(), np.float32)
    runtime.release()
    return compiled, data.reshape(8, 8, 4)


def test_declared_blend_state_adds_and_the_default_replaces(gl_ctx, tmp_path):
    prog = programs(gl_ctx, tmp_path)
    for blend, expected in (("additive", 0.75), ("none", 0.25)):
        g = FrameGraph()
        g.add_pass("a", lambda ctx: prog["constant"].draw(ctx, u_value=0.5), stage=Stage.HDR_POST,
                   writes=(Target("ldr", "rgba32f"),))
        g.add_pass("b", lambda ctx: prog["constant"].draw(ctx, u_value=0.25),
                   stage=Stage.HDR_POST, after=("a",), writes=("ldr",),
                   state=PassState(blend=blend))
        _, out = run(gl_ctx, g)
        assert np.allclose(out, expected), (blend, out[0, 0])
    for p in prog.values():
        p.release()


def test_ping_pong_versions_and_optional_default(gl_ctx, tmp_path):
    prog = programs(gl_ctx, tmp_path)
    seen = {}

    def step(ctx):
        seen[ctx.pass_decl.name] = ctx.has("shadow")
        prog["copy_plus"].draw(ctx, aliases={"ldr": "t_source"})

    g = FrameGraph()
    g.add_pass("base", lambda ctx: prog["constant"].draw(ctx, u_value=0.5), stage=Stage.LIGHTING,
               writes=(Target("ldr", "rgba32f", clear=None),))
    for i, name in enumerate(("fx1", "fx2", "fx3")):
        g.add_pass(name, step, stage=Stage.HDR_POST, after=(f"fx{i}",) if i else (),
                   reads=("ldr", Read("shadow", optional=True, default=(0.0, 0, 0, 0))),
                   writes=("ldr",))
    compiled, out = run(gl_ctx, g)
    assert compiled.io["fx3"].writes["ldr"] == "ldr#4"
    assert np.allclose(out, 0.5 + 3 * 0.125) and seen == {"fx1": False, "fx2": False, "fx3": False}
    # with a producer the same passes sample it
    g.add_pass("shadow", lambda ctx: prog["constant"].draw(ctx, u_value=1.0), stage=Stage.SHADOW,
               writes=(Target("shadow", "r32f", clear=None),))
    compiled, out = run(gl_ctx, g)
    assert np.allclose(out, 0.5 + 3 * (0.125 + 0.0625)) and all(seen.values())
    for p in prog.values():
        p.release()


def test_arrays_cubes_and_buffers_are_allocated(gl_ctx):
    import moderngl

    got = {}

    def look(ctx):
        got["array"] = ctx.texture("cascades")
        got["cube"] = ctx.texture("env")
        got["buffer"] = ctx.buffer("particles").size

    g = FrameGraph()
    g.add_pass("make", lambda ctx: None, stage=Stage.SHADOW,
               writes=(Target("cascades", "r32f", (32, 32), layers=3),
                       Target("env", "rgba16f", (16, 16), cube=True), Buffer("particles", 4096)))
    g.add_pass("use", look, stage=Stage.LIGHTING, reads=("cascades", "env", "particles"),
               writes=(Target("ldr", "rgba32f"),))
    run(gl_ctx, g)
    assert isinstance(got["array"], moderngl.TextureArray) and got["array"].layers == 3
    assert isinstance(got["cube"], moderngl.TextureCube)
    assert got["buffer"] == 4096
    g = FrameGraph()
    g.add_pass("make", lambda ctx: None, stage=Stage.SHADOW,
               writes=(Target("cascades", "depth24", (32, 32), layers=3),))
    g.add_pass("use", look, stage=Stage.LIGHTING, reads=("cascades",),
               writes=(Target("ldr", "rgba32f"),))
    with pytest.raises(FrameGraphError, match="cascades: moderngl has no depth texture arrays"):
        run(gl_ctx, g)
