"""The demo's river water: SPH particles from a `WaterEmitter` flowing down a reach of the
generated river near the camera. Its size, emitter and solver are `engine.sph.demo.DEMO_WATER`
(what `terra sph bench --scene demo` measures).

`river_reach` picks the stretch of the river's course (from the plan) nearest the point the
camera looks at, about `length` metres long; its upstream end is the river's spring when
the spring is near. The emitter sits there at the water's level, pointing downstream. The
simulation domain is the box around the reach: particles that leave it are killed, and
every particle respawns at the nozzle when its lifetime ends (the report's lifetimes), so
the reach keeps flowing. Particles collide with the terrain's height field over the box.
The water is warmed up before the first frame (`warmup` simulated seconds), so the demo
starts with the river already flowing. When the camera's focus leaves the reach,
`FollowRiver` moves the water to the reach in view (a new solver, `rewarm` seconds of
warm-up).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import esper
import numpy as np

from engine.app import App
from engine.components import Camera
from engine.gpu.cl import ClDevice, create_cl_context
from engine.schedule import Phase, System
from engine.sph.demo import DEMO_WATER, DemoWater
from engine.sph.setup import Box, HeightField
from systems.sph import FluidState, SphHandoff, SphStep, WaterEmitter

__all__ = ["RiverCourse", "Reach", "river_reach", "place_reach", "focus_of",
           "FollowRiver", "add_river_water"]


@dataclass(slots=True)
class RiverCourse:
    """The river's course in world metres: points (k, 2) x, z from the spring down, the water
    level at each, and the world's heights (for the collision field)."""

    points: np.ndarray
    levels: np.ndarray
    heights: np.ndarray  # [z, x] at `spacing`, origin (0, 0)
    spacing: float


def river_reach(course: RiverCourse, focus: tuple[float, float], length: float) -> tuple[int, int]:
    """Indices [i0, i1] of the course points of a reach about `length` metres long around
    the course point nearest `focus` (x, z), starting at the spring when it is that near."""
    p = course.points
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(seg)])
    k = int(np.argmin(np.linalg.norm(p - np.asarray(focus), axis=1)))
    start = max(0.0, along[k] - 0.3 * length)
    if start < 0.5 * length:
        start = 0.0
    i0 = int(np.searchsorted(along, start))
    i1 = int(min(len(p) - 1, np.searchsorted(along, along[i0] + length)))
    return i0, max(i1, min(i0 + 1, len(p) - 1))


@dataclass(slots=True)
class Reach:
    """One placement of the river water: course indices, emitter, domain, collision field."""

    span: tuple[int, int]
    emitter: Any  # systems.sph.WaterEmitter
    domain: Box
    terrain: HeightField


def place_reach(course: RiverCourse, focus: tuple[float, float], particles: int | None,
                cfg: DemoWater) -> Reach:
    """The emitter, domain and height field of the reach near `focus`."""
    i0, i1 = river_reach(course, focus, cfg.length)
    pts, lv = course.points[i0:i1 + 1], course.levels[i0:i1 + 1]
    lo_xz = pts.min(axis=0) - cfg.margin
    hi_xz = pts.max(axis=0) + cfg.margin
    sp = course.spacing
    n = course.heights.shape[0]
    c0 = np.clip(np.floor(lo_xz / sp).astype(int), 0, n - 2)
    c1 = np.clip(np.ceil(hi_xz / sp).astype(int), c0 + 1, n - 1)
    heights = course.heights[c0[1]:c1[1] + 1, c0[0]:c1[0] + 1]
    terrain = HeightField(heights, (float(c0[0] * sp), float(c0[1] * sp)), sp)
    domain = Box((float(c0[0] * sp), float(heights.min()) - 2.0, float(c0[1] * sp)),
                 (float(c1[0] * sp), float(max(lv.max(), heights.max())) + 6.0,
                  float(c1[1] * sp)))
    d = pts[min(2, len(pts) - 1)] - pts[0]
    d = d / max(float(np.linalg.norm(d)), 1e-6)
    if particles is not None:  # `sph.particles`: as many slots as asked, same flow rate
        cfg = replace(cfg, particles=particles)
    lifetime = cfg.lifetime
    emitter = WaterEmitter(position=(float(pts[0, 0]), float(lv[0]) + 0.5 * cfg.dx * cfg.side,
                                     float(pts[0, 1])),
                           direction=(float(d[0]), -0.3, float(d[1])), speed=cfg.speed,
                           rate=cfg.rate, lifetime=lifetime, side=cfg.side)
    return Reach((i0, i1), emitter, domain, terrain)


def focus_of(camera: Any, ahead: float = 60.0) -> tuple[float, float]:
    """The point (x, z) `ahead` metres in front of the camera."""
    f = camera.forward()
    return (camera.position[0] + ahead * f[0], camera.position[2] + ahead * f[2])


class FollowRiver(System):
    """Moves the river water to the reach in view when the camera's focus has left the
    current one: a new solver for the new box (the emitter, domain and height field of the
    reach there), warmed up for `DemoWater.rewarm` simulated seconds."""

    name = "follow_river"
    phase = Phase.SIM
    reads = (Camera, RiverCourse)
    writes = (WaterEmitter, FluidState, HeightField, ClDevice)
    after = ("camera",)  # follows where the camera moved this tick
    before = ("sph",)

    def __init__(self, particles: int | None, cfg: DemoWater) -> None:
        self.particles, self.cfg = particles, cfg
        self.span: tuple[int, int] | None = None
        self.moves = 0
        self.last = 0.0
        self.focus: tuple[float, float] | None = None  # where the last move placed the water

    def run(self, app: App, dt: float) -> None:
        """Re-place the water when the reach nearest the camera's focus lies elsewhere."""
        if app.clock.tick % 30:
            return  # twice a second is soon enough
        course = app.resources.get(RiverCourse)
        cams = esper.get_component(Camera)
        fluids = esper.get_component(FluidState)
        emitters = esper.get_component(WaterEmitter)
        if course is None or not cams or not fluids or not emitters:
            return
        focus = focus_of(cams[0][1])
        if self.span is None:
            self.span = river_reach(course, focus, self.cfg.length)
        k = int(np.argmin(np.linalg.norm(course.points - np.asarray(focus), axis=1)))
        if self.span[0] - 3 <= k <= self.span[1] + 3:
            return  # the focus is still on the current reach
        if app.clock.time - self.last < self.cfg.min_stay:
            return  # a new solver (kernels built for its box) costs seconds: not too often
        self.last = app.clock.time
        self._move(app, focus)
        fluids[0][1].solver.run(int(round(self.cfg.rewarm / app.clock.dt)))
        self.moves += 1

    def _move(self, app: App, focus: tuple[float, float]) -> None:
        """Place the emitter, domain, height field and a new solver on the reach at `focus`."""
        from engine.sph.solver import SphSolver

        course = app.resources[RiverCourse]
        reach = place_reach(course, focus, self.particles, self.cfg)
        ent, _ = esper.get_component(WaterEmitter)[0]
        esper.add_component(ent, reach.emitter)
        fluid = esper.get_component(FluidState)[0][1]
        fluid.domain = reach.domain
        app.resources[HeightField] = reach.terrain
        dev = app.resources[ClDevice]
        fluid.solver = SphSolver(dev, fluid.params.with_(tick=app.clock.dt), fluid.positions,
                                 fluid.domain, walls=fluid.walls, terrain=reach.terrain,
                                 emitters=[reach.emitter.spec()], grid=fluid.grid)
        fluid.handoff = None  # bind the GL buffer to the new solver
        self.span = reach.span
        self.focus = focus

    def snapshot(self, app: App) -> dict[str, np.ndarray] | None:
        """The reach the water is on (the focus it was placed at), moves, time of the last."""
        span = self.span if self.span is not None else (-1, -1)
        focus = self.focus if self.focus is not None else (0.0, 0.0)
        return {"FollowRiver.span": np.array(span, np.int64),
                "FollowRiver.focus": np.array(focus, np.float64),
                "FollowRiver.moves": np.array([self.moves], np.int64),
                "FollowRiver.last": np.array([self.last], np.float64)}

    def restore(self, app: App, state: dict[str, np.ndarray]) -> None:
        """Move the water to the snapshot's reach (the SPH system then fills its particles)."""
        moves = int(state["FollowRiver.moves"][0])
        if moves:
            focus = state["FollowRiver.focus"]
            self._move(app, (float(focus[0]), float(focus[1])))
        span = [int(v) for v in state["FollowRiver.span"]]
        self.span = None if span == [-1, -1] else (span[0], span[1])
        self.moves, self.last = moves, float(state["FollowRiver.last"][0])


def add_river_water(app: App, course: RiverCourse, focus: tuple[float, float],
                    particles: int | None = None, cfg: DemoWater = DEMO_WATER) -> None:
    """Create the emitter and the fluid entity of the reach near `focus`, the SPH systems and
    the system that moves the water along as the camera flies."""
    reach = place_reach(course, focus, particles, cfg)
    params = cfg.params()
    esper.create_entity(reach.emitter)
    esper.create_entity(FluidState(domain=reach.domain, params=params, warmup=cfg.warmup))
    app.resources[HeightField] = reach.terrain
    if app.resources.get(ClDevice) is None:
        app.resources[ClDevice] = create_cl_context()
    app.add_system(SphStep())
    handoff = SphHandoff()
    handoff.before = ("present",)  # the frame's water passes draw this frame's positions
    app.add_system(handoff)
    follow = FollowRiver(particles, cfg)
    follow.span = reach.span
    app.add_system(follow)
