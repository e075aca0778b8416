"""A small moderngl renderer for Dear ImGui's draw data (imgui-bundle 1.6.x, Dear ImGui 1.91).

It uploads the font atlas once as an RGBA texture, then per frame draws every command
list: vertices (pos, uv, packed colour: `imgui.VERTEX_SIZE` bytes) and indices
(`imgui.INDEX_SIZE` bytes) copied from ImGui's buffers, one draw call per command with
its clip rectangle as the scissor box, premultiplied-free alpha blending. It draws into
whatever framebuffer is bound (the menu pass's `ldr`), so it works headless on EGL.
"""

from __future__ import annotations

import ctypes
from typing import Any

import moderngl
import numpy as np
from imgui_bundle import imgui
from pyglm import glm

from engine.gpu.draw_stats import note_draw, note_textures

__all__ = ["ImGuiRenderer"]

_VERTEX = """
#version 330
uniform mat4 u_proj;
in vec2 in_pos;
in vec2 in_uv;
in vec4 in_colour;
out vec2 v_uv;
out vec4 v_colour;
void main() {
    v_uv = in_uv;
    v_colour = in_colour;
    gl_Position = u_proj * vec4(in_pos, 0.0, 1.0);
}
"""
_FRAGMENT = """
#version 330
uniform sampler2D u_font;
in vec2 v_uv;
in vec4 v_colour;
out vec4 o_colour;
void main() {
    o_colour = v_colour * texture(u_font, v_uv);
}
"""


class ImGuiRenderer:
    """Draws `imgui.get_draw_data()` with moderngl; owns the font texture and buffers."""

    def __init__(self, gl: moderngl.Context) -> None:
        self.gl = gl
        self.imgui = imgui
        io = imgui.get_io()
        pixels = np.ascontiguousarray(io.fonts.get_tex_data_as_rgba32())
        h, w = pixels.shape[:2]
        self.font = gl.texture((w, h), 4, pixels.tobytes())
        self.font.filter = (moderngl.LINEAR, moderngl.LINEAR)
        io.fonts.tex_id = self.font.glo
        self.program = gl.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
        self.vbo = gl.buffer(reserve=1 << 16, dynamic=True)
        self.ibo = gl.buffer(reserve=1 << 16, dynamic=True)
        self.vao = gl.vertex_array(self.program, [(self.vbo, "2f 2f 4f1", "in_pos", "in_uv",
                                                    "in_colour")],
                                   index_buffer=self.ibo, index_element_size=imgui.INDEX_SIZE)

    def render(self, draw_data: Any, fbo: Any, size: tuple[int, int]) -> None:
        """Draw the frame's command lists into `fbo` (of `size`), scissored per command."""
        imgui = self.imgui
        w, h = size
        proj, font = self.program["u_proj"], self.program["u_font"]
        if isinstance(proj, moderngl.Uniform) and isinstance(font, moderngl.Uniform):
            proj.write(glm.ortho(0.0, float(w), float(h), 0.0, -1.0, 1.0))
            font.value = 0
        self.gl.enable_only(moderngl.BLEND)
        self.gl.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        fbo.viewport = (0, 0, w, h)
        try:
            for commands in draw_data.cmd_lists:
                vsize = commands.vtx_buffer.size() * imgui.VERTEX_SIZE
                isize = commands.idx_buffer.size() * imgui.INDEX_SIZE
                self._upload(self.vbo, commands.vtx_buffer.data_address(), vsize)
                self._upload(self.ibo, commands.idx_buffer.data_address(), isize)
                for i in range(commands.cmd_buffer.size()):
                    cmd = commands.cmd_buffer[i]
                    x0, y0, x1, y1 = (cmd.clip_rect.x, cmd.clip_rect.y, cmd.clip_rect.z,
                                      cmd.clip_rect.w)
                    if x1 <= x0 or y1 <= y0:
                        continue
                    fbo.scissor = (int(x0), int(h - y1), int(x1 - x0), int(y1 - y0))
                    self.font.use(0)
                    self.vao.render(moderngl.TRIANGLES, vertices=cmd.elem_count,
                                    first=cmd.idx_offset)
                    note_textures()
                    note_draw(self.vao, moderngl.TRIANGLES, cmd.elem_count)
        finally:
            fbo.scissor = None

    def _upload(self, buffer: Any, address: int, nbytes: int) -> None:
        """Copy `nbytes` from ImGui's memory at `address` into `buffer` (grown as needed)."""
        if nbytes > buffer.size:
            buffer.orphan(max(nbytes, buffer.size * 2))
        buffer.write(ctypes.string_at(address, nbytes))

    def release(self) -> None:
        """Free the GL objects."""
        for obj in (self.vao, self.vbo, self.ibo, self.program, self.font):
            obj.release()
