"""Screen-space fluid rendering of the SPH particles (report chapter 4, with better filters).

Passes in TRANSLUCENT, all of the `water` feature (and `sph`: no particles, no passes):

* `fluid.depth`: each particle of buffer `sph.particles` as a sphere impostor, ray-cast per
  texel; eye depth into `fluid_depth` (r32f) with the sphere's own gl_FragDepth into
  `fluid_zbuf`, so the nearest sphere wins; spheres behind the scene's `depth` are dropped.
* `fluid.thickness`: the view ray's length inside each sphere, added up (`GL_ONE, GL_ONE`).
* `fluid.filter_x`, `fluid.filter_y`: the separable depth filter (`water.filter`):
  `gaussian` (the report's blur), `narrow-range` (Truong & Yuksel 2018) or `bilateral`.
* `fluid.low`: a quarter-resolution copy of the smoothed depth; with the Gaussian the
  normals pass blends it in near the camera (the report's two-resolution interpolation).
* `fluid.normals`: normals from the smoothed depth (world space, eye depth in w).
* `water.composite`: reads `hdr`, writes its next version: a per-texel depth test against
  the scene, Fresnel between sky reflection and refraction, absorption by thickness, sun
  specular.

`water.resolution=half` draws depth, thickness and the filter at half of `hdr`'s size.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import moderngl
import numpy as np

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.handles import DEPTH, HDR
from engine.gpu.pass_context import PassContext
from engine.gpu.program import load_program
from engine.gpu.resources import (
    OPAQUE,
    FrameGraphError,
    PassState,
    Relative,
    Stage,
    Target,
    TranslucentSlot,
)
from engine.settings import SettingsGroup, setting
from engine.sph.demo import DEMO_WATER
from systems.sky import ENVIRONMENT

__all__ = ["WaterSettings", "SphSettings", "fluid", "FILTER_MODES", "PARTICLES"]

PARTICLES = "sph.particles"
FILTER_MODES = {"gaussian": 0, "narrow-range": 1, "bilateral": 2}
FEATURE = ("water", "sph")


@dataclass(slots=True)
class WaterSettings(SettingsGroup):
    """Water rendering: the SPH fluid's screen-space surface and the still-water material."""

    group = "water"
    enabled: bool = setting(True, "draw water (the SPH fluid surface and still water)")
    filter: str = setting("narrow-range", "fluid depth smoothing",
                          choices=tuple(FILTER_MODES))
    resolution: str = setting("full", "fluid buffers at full or half of the HDR size",
                              choices=("full", "half"))
    particle_radius: float = setting(0.5, "sphere radius of one particle, metres",
                                     range=(0.01, 10.0))
    filter_radius: float = setting(2.0, "smoothing radius in particle radii",
                                   range=(0.0, 16.0))
    filter_range: float = setting(4.0, "depth range of the narrow-range and bilateral "
                                  "filters, in particle radii", range=(0.1, 64.0))
    max_filter_px: float = setting(24.0, "largest smoothing radius on screen, texels",
                                   range=(1.0, 64.0))
    absorption_r: float = setting(0.45, "absorption of red light, 1/m", range=(0.0, 100.0))
    absorption_g: float = setting(0.12, "absorption of green light, 1/m", range=(0.0, 100.0))
    absorption_b: float = setting(0.07, "absorption of blue light, 1/m", range=(0.0, 100.0))
    colour_r: float = setting(0.02, "red of deep water (linear)", range=(0.0, 1.0))
    colour_g: float = setting(0.07, "green of deep water (linear)", range=(0.0, 1.0))
    colour_b: float = setting(0.10, "blue of deep water (linear)", range=(0.0, 1.0))
    refraction: float = setting(0.02, "screen offset of the refracted scene per unit normal",
                                range=(0.0, 0.2))
    foam: float = setting(0.0, "fluid thinner than this (metres) shows as foam; 0: none",
                          range=(0.0, 10.0))
    shore: float = setting(0.4, "metres of water over which still water fades into the shore",
                           range=(0.0, 20.0))
    waves: float = setting(0.04, "wave slope of still water", range=(0.0, 0.5))
    debug: str = setting("none", "water output: shaded, or the Fresnel reflectance (grey) of "
                                 "every water surface over the scene", choices=("none", "fresnel"))

    def absorption(self) -> tuple[float, float, float]:
        """Absorption per metre, rgb."""
        return (self.absorption_r, self.absorption_g, self.absorption_b)

    def colour(self) -> tuple[float, float, float]:
        """Scattering colour of deep water, linear rgb."""
        return (self.colour_r, self.colour_g, self.colour_b)


@dataclass(slots=True)
class SphSettings(SettingsGroup):
    """The SPH water simulation."""

    group = "sph"
    enabled: bool = setting(True, "simulate and draw the SPH water")
    particles: int = setting(DEMO_WATER.particles, "SPH particle slots of the demo's river "
                             "(the emitter's lifetime follows)", range=(64, 4_000_000))
    solver: str = setting(DEMO_WATER.solver, "pressure solver of the demo's river: "
                          "divergence-free (Bender & Koschier 2015) or weakly compressible "
                          "(Müller 2003)", choices=("dfsph", "wcsph"))


class FluidRenderer:
    """GL objects of the fluid passes and their draw callbacks (no ECS data)."""

    def __init__(self, settings: WaterSettings) -> None:
        self.s = settings
        self.sphere_depth: Any = None
        self.sphere_thickness: Any = None
        self.filter: FullscreenProgram | None = None
        self.low: FullscreenProgram | None = None
        self.normals: FullscreenProgram | None = None
        self.composite: FullscreenProgram | None = None
        self.corners: Any = None
        self.vaos: dict[tuple[str, int], Any] = {}

    def prepare(self, gl: moderngl.Context) -> None:
        """Programs and the quad's corners (once)."""
        if self.filter is not None:
            return
        self.sphere_depth = load_program(gl, "water/sphere.vert", "water/depth.frag")
        self.sphere_thickness = load_program(gl, "water/sphere.vert", "water/thickness.frag")
        self.filter = FullscreenProgram(gl, "water/filter.frag")
        self.low = FullscreenProgram(gl, "water/low.frag")
        self.normals = FullscreenProgram(gl, "water/normals.frag")
        self.composite = FullscreenProgram(gl, "water/composite.frag")
        corners = np.array([-1, -1, 1, -1, -1, 1, 1, 1], np.float32)
        self.corners = gl.buffer(corners.tobytes())

    def _particles(self, ctx: PassContext) -> tuple[Any, int]:
        """The particle buffer and its count; (None, 0) when no simulation fills it."""
        try:
            buf = ctx.buffer(PARTICLES)
        except FrameGraphError:
            return None, 0
        return buf, buf.size // 16

    def _vao(self, which: str, program: Any, buf: Any) -> Any:
        key = (which, buf.glo)
        vao = self.vaos.get(key)
        if vao is None:
            for k in [k for k in self.vaos if k[0] == which]:
                self.vaos.pop(k).release()
            vao = program.vertex_array([(self.corners, "2f", "in_corner"),
                                        (buf, "4f/i", "in_particle")])
            self.vaos[key] = vao
        return vao

    def _spheres(self, ctx: PassContext, which: str, program: Any) -> None:
        buf, n = self._particles(ctx)
        if ctx.frame is None or n == 0:
            return
        ctx.bind(program)
        ctx.frame.apply(program)
        program["u_radius"].value = self.s.particle_radius
        program["u_target_size"].value = tuple(float(v) for v in ctx.size)

        self._vao(which, program, buf).render(moderngl.TRIANGLE_STRIP, vertices=4, instances=n)

    def draw_depth(self, ctx: PassContext) -> None:
        """Nearest sphere surface per texel."""
        self._spheres(ctx, "depth", self.sphere_depth)

    def draw_thickness(self, ctx: PassContext) -> None:
        """Summed ray lengths inside the spheres."""
        self._spheres(ctx, "thickness", self.sphere_thickness)

    def _focal(self, ctx: PassContext) -> float:
        """Texels per metre at unit eye depth in this pass's target."""
        return float(ctx.frame.proj[1][1]) * ctx.size[1] / 2.0 if ctx.frame is not None else 1.0

    def draw_filter(self, ctx: PassContext, direction: tuple[int, int]) -> None:
        """One direction of the separable filter."""
        assert self.filter is not None
        r = self.s.particle_radius
        self.filter.draw_source(ctx, u_dir=direction, u_mode=FILTER_MODES[self.s.filter],
                                u_world_radius=self.s.filter_radius * r, u_focal=self._focal(ctx),
                                u_max_px=self.s.max_filter_px, u_range=self.s.filter_range * r)

    def draw_low(self, ctx: PassContext) -> None:
        """Quarter-resolution mean of the smoothed depth."""
        assert self.low is not None
        self.low.draw(ctx, u_factor=4)

    def draw_normals(self, ctx: PassContext) -> None:
        """Normals and eye depth of the smoothed surface."""
        assert self.normals is not None
        r = self.s.particle_radius
        self.normals.draw(ctx, u_interpolate=int(self.s.filter == "gaussian" and self.s.filter_radius > 0),
                          u_blend=(20.0 * r, 80.0 * r))

    def draw_composite(self, ctx: PassContext) -> None:
        """Shade the fluid over the scene."""
        assert self.composite is not None
        self.composite.draw(ctx, u_absorption=self.s.absorption(), u_scatter=self.s.colour(),
                            u_refraction=self.s.refraction, u_foam=self.s.foam,
                            u_debug=int(self.s.debug == "fresnel"))

    def release(self) -> None:
        """Free every GL object."""
        for vao in self.vaos.values():
            vao.release()
        self.vaos.clear()
        for prog in (self.filter, self.low, self.normals, self.composite):
            if prog is not None:
                prog.release()
        for obj in (self.sphere_depth, self.sphere_thickness, self.corners):
            if obj is not None:
                obj.release()
        self.filter = None


def fluid(app: App) -> None:
    """Feature: the screen-space fluid surface of the SPH particles (see the module doc)."""
    s = app.settings.add(WaterSettings)
    app.settings.add(SphSettings)
    r = FluidRenderer(s)
    app.on_close(r.release)
    if PARTICLES not in app.graph.imports:
        app.graph.import_buffer(PARTICLES, None)  # filled by the SPH hand-off when there is one

    size = _fluid_size(app, s)
    add = app.graph.add_pass
    add("fluid.depth", r.draw_depth, stage=Stage.TRANSLUCENT, feature=FEATURE, prepare=r.prepare,
        reads=(PARTICLES, DEPTH), state=OPAQUE,
        writes=(Target("fluid_depth", "r32f", size, filter="nearest"),
                Target("fluid_zbuf", "depth24", Relative(1.0, of="fluid_depth"), clear=1.0)))
    add("fluid.thickness", r.draw_thickness, stage=Stage.TRANSLUCENT, feature=FEATURE,
        prepare=r.prepare, reads=(PARTICLES, DEPTH),
        state=PassState(blend="additive", depth_write=False),
        writes=(Target("fluid_thickness", "r16f", Relative(1.0, of="fluid_depth")),))
    add("fluid.filter_x", lambda ctx: r.draw_filter(ctx, (1, 0)), stage=Stage.TRANSLUCENT,
        feature=FEATURE, reads=("fluid_depth",),
        writes=(Target("fluid_blur_x", "r32f", Relative(1.0, of="fluid_depth"),
                       filter="nearest"),))
    add("fluid.filter_y", lambda ctx: r.draw_filter(ctx, (0, 1)), stage=Stage.TRANSLUCENT,
        feature=FEATURE, reads=("fluid_blur_x",),
        writes=(Target("fluid_smooth", "r32f", Relative(1.0, of="fluid_depth"),
                       filter="nearest"),))
    add("fluid.low", r.draw_low, stage=Stage.TRANSLUCENT, feature=FEATURE,
        reads=("fluid_smooth",),
        writes=(Target("fluid_low", "r32f", Relative(0.25, of="fluid_smooth"),
                       filter="nearest"),))
    add("fluid.normals", r.draw_normals, stage=Stage.TRANSLUCENT, feature=FEATURE,
        reads=("fluid_smooth", "fluid_low"),
        writes=(Target("fluid_normal", "rgba32f", Relative(1.0, of="fluid_depth"),
                       filter="nearest"),))
    add("water.composite", r.draw_composite, stage=Stage.TRANSLUCENT, feature=FEATURE,
        slot=TranslucentSlot.FLUID,
        reads=(HDR, DEPTH, "fluid_normal", "fluid_thickness", ENVIRONMENT), writes=(HDR,))


def _fluid_size(app: App, s: WaterSettings) -> Any:
    """The fluid buffers' size: the scene's, or half of it (`water.resolution`), read at
    compile."""

    def size() -> tuple[int, int]:
        w, h = app.scene_size
        k = 2 if s.resolution == "half" else 1
        return max(1, w // k), max(1, h // k)

    return size
