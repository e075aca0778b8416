"""The demo's river water: SPH particles from a `WaterEmitter` flowing down a reach of the
generated river near the camera.

`river_reach` picks the stretch of the river's course (from the plan) nearest the point the
camera looks at, about `length` metres long; its upstream end is the river's spring when
the spring is near. The emitter sits there at the water's level, pointing downstream. The
simulation domain is the box around the reach: particles that leave it are killed, and
every particle respawns at the nozzle when its lifetime ends (the report's lifetimes), so
the reach keeps flowing. Particles collide with the terrain's height field over the box.
The water is warmed up before the first frame (`warmup` simulated seconds), so the demo
starts with the river already flowing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import esper
import numpy as np

from engine.sph.params import SphParams
from engine.sph.setup import Box, HeightField

__all__ = ["RiverCourse", "RiverWater", "river_reach", "add_river_water"]


@dataclass(slots=True)
class RiverCourse:
    """The river's course in world metres: points (k, 2) x, z from the spring down, the water
    level at each, and the world's heights (for the collision field)."""

    points: np.ndarray
    levels: np.ndarray
    heights: np.ndarray  # [z, x] at `spacing`, origin (0, 0)
    spacing: float


@dataclass(slots=True, frozen=True)
class RiverWater:
    """Size of the demo's river water (SI units)."""

    dx: float = 0.5  # particle spacing [m]
    length: float = 70.0  # metres of river simulated
    margin: float = 8.0  # metres of domain around the reach
    side: int = 6  # nozzle points per row
    speed: float = 2.0  # [m/s] out of the nozzle
    rate: float = 140.0  # particles per second
    lifetime: float = 14.0  # [s] until a particle respawns at the nozzle
    warmup: float = 8.0  # simulated seconds before the first frame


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


def add_river_water(app: Any, course: RiverCourse, focus: tuple[float, float],
                    particles: int | None = None, cfg: RiverWater = RiverWater()) -> None:
    """Create the emitter and the fluid entity of the reach near `focus`, and the SPH systems."""
    from engine.gpu.cl import ClDevice, create_cl_context
    from systems.sph import FluidState, SphHandoff, SphStep, WaterEmitter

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
    rate = cfg.rate
    lifetime = cfg.lifetime
    if particles is not None:  # `sph.particles`: as many slots as asked, same flow rate
        lifetime = max(1.0, particles / rate)
    emitter = WaterEmitter(position=(float(pts[0, 0]), float(lv[0]) + 0.5 * cfg.dx * cfg.side,
                                     float(pts[0, 1])),
                           direction=(float(d[0]), -0.3, float(d[1])), speed=cfg.speed,
                           rate=rate, lifetime=lifetime, side=cfg.side)
    params = SphParams.for_scene(cfg.dx, 2.0, friction=0.2)
    esper.create_entity(emitter)
    esper.create_entity(FluidState(domain=domain, params=params, warmup=cfg.warmup))
    app.resources[HeightField] = terrain
    if app.resources.get(ClDevice) is None:
        app.resources[ClDevice] = create_cl_context()
    app.add_system(SphStep())
    app.add_system(SphHandoff())
