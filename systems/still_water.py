"""Still water: the lakes' and the river's surfaces, and the water material they share with
the sea (`shaders/water/material.frag`).

`StillWater` holds a triangle mesh in world space built from a level map (`still_water_mesh`:
every grid cell with a water level at one of its corners, each corner at its level, or at
the cell's highest level where it has none, so the surface runs under the shore and the
depth test against the terrain clips it to the basin). The `water.still` pass draws it over
the lit scene in TRANSLUCENT: it reads `hdr` and `depth` and writes `hdr`'s next version
(a copy of the scene, then the surfaces with their own depth buffer, `still_zbuf`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import esper
import moderngl
import numpy as np

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.handles import DEPTH, HDR
from engine.gpu.pass_context import PassContext
from engine.gpu.program import load_program
from engine.gpu.resources import OPAQUE, Stage, Target, TranslucentSlot
from engine.schedule import Phase, System
from systems.sky import ENVIRONMENT
from systems.water import WaterSettings

__all__ = ["StillWater", "still_water_mesh", "StillWaterSystem", "WaterMaterial", "still_water"]


@dataclass(slots=True)
class StillWater:
    """Water surfaces as one triangle mesh: vertices (n, 3) world x, y (level), z; indices."""

    vertices: np.ndarray
    indices: np.ndarray

    def level_at(self, x: float, z: float, spacing: float) -> float | None:
        """The surface height of the vertex nearest (x, z) within half a cell, if any."""
        d = np.abs(self.vertices[:, 0] - x) + np.abs(self.vertices[:, 2] - z)
        if not len(d) or d.min() > spacing:
            return None
        return float(self.vertices[int(np.argmin(d)), 1])


def still_water_mesh(level: np.ndarray, spacing: float,
                     origin: tuple[float, float] = (0.0, 0.0)) -> StillWater:
    """Triangles over every cell of level map `level` ([z, x], NaN: dry) with a level at one
    of its corners; world x = origin[0] + col * spacing, z = origin[1] + row * spacing."""
    wet = np.isfinite(level)
    corners = np.stack([level[:-1, :-1], level[:-1, 1:], level[1:, :-1], level[1:, 1:]], -1)
    cell = wet[:-1, :-1] | wet[:-1, 1:] | wet[1:, :-1] | wet[1:, 1:]
    zs, xs = np.nonzero(cell)
    c = corners[zs, xs]
    top = np.nanmax(np.where(np.isfinite(c), c, -np.inf), axis=1)
    c = np.where(np.isfinite(c), c, top[:, None]).astype(np.float32)
    dz = np.array([0, 0, 1, 1])
    dx = np.array([0, 1, 0, 1])
    vx = origin[0] + (xs[:, None] + dx[None, :]) * spacing
    vz = origin[1] + (zs[:, None] + dz[None, :]) * spacing
    verts = np.stack([vx, c, vz], -1).reshape(-1, 3).astype(np.float32)
    base = (np.arange(len(zs), dtype=np.uint32) * 4)[:, None]
    idx = (base + np.array([0, 2, 1, 1, 2, 3], np.uint32)[None, :]).reshape(-1)
    return StillWater(verts, idx.astype(np.uint32))


class WaterMaterial:
    """The shared water shader on one kind of geometry, plus the scene copy before it."""

    def __init__(self, gl: moderngl.Context, vertex: str, settings: WaterSettings) -> None:
        self.program = load_program(gl, vertex, "water/material.frag")
        self.copy = FullscreenProgram(gl, "water/copy.frag")
        self.settings = settings

    def begin(self, ctx: PassContext) -> None:
        """Copy the scene into the pass's fresh HDR texture, bind the program's inputs."""
        self.copy.draw(ctx)
        s = self.settings
        ctx.bind(self.program)
        ctx.require_frame().apply(self.program)
        values = {"u_absorption": s.absorption(), "u_scatter": s.colour(),
                  "u_refraction": s.refraction, "u_shore": s.shore, "u_waves": s.waves,
                  "u_debug": int(s.debug == "fresnel")}
        for name, value in values.items():
            if self.program.get(name, None) is not None:
                self.program[name].value = value

    def release(self) -> None:
        """Free the programs."""
        self.copy.release()
        self.program.release()


class StillWaterSystem(System):
    """Hands the `StillWater` meshes to the `water.still` pass (uploaded once each)."""

    name = "still_water"
    phase = Phase.RENDER
    reads = (StillWater,)
    before = ("present",)

    def __init__(self, settings: WaterSettings) -> None:
        self.settings = settings
        self.meshes: list[StillWater] = []
        self.material: WaterMaterial | None = None
        self.vaos: dict[int, tuple[Any, Any, Any]] = {}

    def run(self, app: App, dt: float) -> None:
        """Take this frame's surfaces."""
        self.meshes = [m for _, m in esper.get_component(StillWater)]

    def prepare(self, gl: moderngl.Context) -> None:
        """The material's programs."""
        self.material = WaterMaterial(gl, "water/surface.vert", self.settings)

    def draw(self, ctx: PassContext) -> None:
        """The scene, then every still-water surface over it."""
        assert self.material is not None
        if ctx.frame is None:
            return
        self.material.begin(ctx)
        for mesh in self.meshes:
            if not len(mesh.indices):
                continue
            if id(mesh) not in self.vaos:
                vbo = ctx.gl.buffer(mesh.vertices.astype(np.float32).tobytes())
                ibo = ctx.gl.buffer(mesh.indices.astype(np.uint32).tobytes())
                vao = self.material.program.vertex_array([(vbo, "3f", "in_pos")],
                                                         index_buffer=ibo, index_element_size=4)
                self.vaos[id(mesh)] = (vao, vbo, ibo)
            self.vaos[id(mesh)][0].render()

    def teardown(self, app: App) -> None:
        """Free the meshes' buffers and the programs."""
        for objs in self.vaos.values():
            for o in objs:
                o.release()
        self.vaos.clear()
        if self.material is not None:
            self.material.release()
            self.material = None


def still_water(app: App) -> None:
    """Feature: the lakes' and the river's water surfaces (`water.still`)."""
    settings = app.settings.add(WaterSettings)
    system = app.add_system(StillWaterSystem(settings))
    assert isinstance(system, StillWaterSystem)
    app.graph.add_pass("water.still", system.draw, stage=Stage.TRANSLUCENT, feature="water",
                       prepare=system.prepare, state=OPAQUE, slot=TranslucentSlot.SURFACE,
                       reads=(HDR, DEPTH, ENVIRONMENT),
                       writes=(HDR, Target("still_zbuf", "depth24", clear=1.0)))
