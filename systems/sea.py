"""The sea: a flat water surface at sea level drawn into the G-buffer.

The terrain below sea level shows through nowhere: the sea is opaque, lit
by the lighting pass like any surface, with wave normals and a strong
specular highlight. (Particle water is the SPH system's.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import esper
import numpy as np

from engine.gpu.shaders import load_program
from engine.schedule import Phase, System
from engine.frame_data import FrameData
from systems.gbuffer import GBUFFER_TARGETS

__all__ = ["Sea", "SeaSystem", "WATER_MATERIAL_ID"]

WATER_MATERIAL_ID = 16  # G-buffer material id of water (terrain materials use 0..15)


@dataclass(slots=True)
class Sea:
    """The sea surface: its height in metres and its colour (sRGB)."""

    level: float = 0.0
    colour: tuple[float, float, float] = (0.08, 0.22, 0.32)
    gpu: dict[str, Any] = field(default_factory=dict)


class SeaSystem(System):
    """Declares the `gbuffer.sea` pass and draws every `Sea` around the camera."""

    name = "sea"
    phase = Phase.RENDER
    reads = (Sea,)
    after = ("gbuffer",)

    def setup(self, app: Any) -> None:
        """Declare the pass; build the grid and program when there is a GL context."""
        self.program = self.vao = None
        if app.gl is not None:
            self.program = load_program(app.gl, "sea/sea.vert", "sea/sea.frag",
                                        {"WATER_ID": float(WATER_MATERIAL_ID)})
            n = 64  # cells per side; denser near the centre so depth stays accurate close by
            u = np.linspace(-1.0, 1.0, n + 1, dtype=np.float32)
            u = np.sign(u) * u * u
            gx, gz = np.meshgrid(u, u)
            verts = np.stack([gx, gz], axis=-1).reshape(-1, 2)
            i = np.arange((n + 1) ** 2, dtype=np.uint32).reshape(n + 1, n + 1)
            a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
            idx = np.stack([a, c, b, b, c, d], axis=-1).reshape(-1)
            self.vbo = app.gl.buffer(verts.tobytes())
            self.ibo = app.gl.buffer(idx.tobytes())
            self.vao = app.gl.vertex_array(self.program, [(self.vbo, "2f", "in_xz")],
                                           index_buffer=self.ibo, index_element_size=4)
        app.graph.add_pass("gbuffer.sea", lambda ctx: self.draw(app, ctx), writes=GBUFFER_TARGETS)

    def draw(self, app: Any, ctx: Any) -> None:
        """Draw the sea with depth testing."""
        frame = app.resources.get(FrameData)
        seas = esper.get_component(Sea)
        if frame is None or self.vao is None or not seas:
            return
        sea = seas[0][1]
        gl = ctx.gl
        gl.enable(gl.DEPTH_TEST)
        gl.disable(gl.CULL_FACE)
        frame.apply(self.program)
        self.program["u_sea_level"].value = sea.level
        self.program["u_radius"].value = 4000.0
        self.program["u_colour"].value = sea.colour
        self.vao.render()

    def teardown(self, app: Any) -> None:
        """Free the grid and program."""
        for obj in (self.vao, getattr(self, "vbo", None), getattr(self, "ibo", None), self.program):
            if obj is not None:
                obj.release()
