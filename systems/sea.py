"""The sea feature: a flat water surface at sea level, drawn over the lit scene.

The `water.sea` pass (TRANSLUCENT) draws a grid at sea level around the camera with the
water material the lakes and the river share (`systems/still_water.py`): the sea bed
shows through shallow water and fades into the shore, deep water is dark, the sky is
reflected by Fresnel. `SeaSystem.run` hands the `Sea` entity's level to the pass once per
frame. (Particle water is the SPH system's.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import esper
import moderngl
import numpy as np

from engine.app import App
from engine.gpu.handles import DEPTH, HDR
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import Stage, TranslucentSlot
from engine.schedule import Phase, System
from engine.settings import SettingsGroup, setting
from systems.sky import ENVIRONMENT
from systems.still_water import WaterMaterial
from systems.water import WaterSettings

__all__ = ["Sea", "SeaSystem", "SeaSettings", "sea"]


@dataclass(slots=True)
class Sea:
    """The sea surface: its height in metres and its colour (sRGB; the water material's
    colour is the `water.colour_*` setting)."""

    level: float = 0.0
    colour: tuple[float, float, float] = (0.08, 0.22, 0.32)


@dataclass(slots=True)
class SeaSettings(SettingsGroup):
    """The sea surface."""

    group = "sea"
    enabled: bool = setting(True, "draw the sea surface at sea level")
    radius: float = setting(4000.0, "metres of sea drawn around the camera", range=(10.0, 1e5))


class SeaSystem(System):
    """Hands the first `Sea`'s level and colour to the sea pass every frame."""

    name = "sea"
    phase = Phase.RENDER
    reads = (Sea,)
    before = ("present",)

    def __init__(self, settings: SeaSettings, water: WaterSettings) -> None:
        self.settings = settings
        self.water = water
        self.surface: Sea | None = None
        self.material: Any = None
        self.vao: Any = None
        self.buffers: list[Any] = []

    def run(self, app: App, dt: float) -> None:
        """Take this frame's sea surface (none: nothing is drawn)."""
        seas = esper.get_component(Sea)
        self.surface = seas[0][1] if seas else None

    def prepare(self, gl: moderngl.Context) -> None:
        """The grid, denser near the centre so depth stays accurate close by, and its program."""
        self.material = WaterMaterial(gl, "water/sea.vert", self.water)
        n = 64  # cells per side
        u = np.linspace(-1.0, 1.0, n + 1, dtype=np.float32)
        u = np.sign(u) * u * u
        gx, gz = np.meshgrid(u, u)
        verts = np.stack([gx, gz], axis=-1).reshape(-1, 2)
        i = np.arange((n + 1) ** 2, dtype=np.uint32).reshape(n + 1, n + 1)
        a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
        idx = np.stack([a, c, b, b, c, d], axis=-1).reshape(-1)
        self.buffers = [gl.buffer(verts.tobytes()), gl.buffer(idx.tobytes())]
        self.vao = self.material.program.vertex_array([(self.buffers[0], "2f", "in_xz")],
                                                      index_buffer=self.buffers[1],
                                                      index_element_size=4)

    def draw(self, ctx: PassContext) -> None:
        """Copy the scene, then draw the sea over it (depth-tested per texel in the shader)."""
        surface = self.surface
        if ctx.frame is None or self.vao is None:
            return
        self.material.begin(ctx)
        if surface is None:
            return
        program = self.material.program
        program["u_sea_level"].value = surface.level
        program["u_radius"].value = self.settings.radius
        self.vao.render()

    def teardown(self, app: App) -> None:
        """Free the grid and program."""
        for obj in (self.vao, *self.buffers, self.material):
            if obj is not None:
                obj.release()
        self.vao = self.material = None
        self.buffers = []


def sea(app: App) -> None:
    """Feature: the sea system and its `water.sea` pass."""
    system = app.add_system(SeaSystem(app.settings.add(SeaSettings),
                                      app.settings.add(WaterSettings)))
    assert isinstance(system, SeaSystem)
    app.graph.add_pass("water.sea", system.draw, stage=Stage.TRANSLUCENT,
                       slot=TranslucentSlot.SEA, reads=(HDR, DEPTH, ENVIRONMENT),
                       writes=(HDR,), feature="sea", prepare=system.prepare)
