"""Viewpoints that show what the world holds beyond its river: the sea, the desert, a forest,
and a sunset over a ridge, found from a generated world's heights and materials.

Each is found by a small search over the maps (the same world gives the same poses): the
sea from a shore that faces the most open water, the desert from its rim, the forest at
the densest patch of the materials plants grow on, and the sunset where the terrain
towards the setting sun rises to just the sun's height, so the disc sits on the ridge.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from engine.components import Sun
from engine.terrain.materials import Material
from game.cameras import CameraPose, look_at

__all__ = ["showcase_cameras", "SUNSET_TIME"]

SUNSET_TIME = 0.735  # the sunset camera's time of day: the sun about 5 degrees up
FOREST = (Material.GRASS, Material.EARTH)  # where most plants grow (game/vegetation.py)
BARE = (Material.DARK_ROCK, Material.SNOW)  # where no tree grows (stones only)
STEP = 8  # grid cells between candidate points of the searches


def _box_sum(mask: np.ndarray, r: int) -> np.ndarray:
    """Count of True cells in the (2r+1)^2 window around each cell (zero-padded)."""
    c = np.pad(mask.astype(np.int64), ((r + 1, r), (r + 1, r))).cumsum(0).cumsum(1)
    return c[2 * r + 1:, 2 * r + 1:] - c[:-2 * r - 1, 2 * r + 1:] - c[2 * r + 1:, :-2 * r - 1] \
        + c[:-2 * r - 1, :-2 * r - 1]


def showcase_cameras(height: np.ndarray, material: np.ndarray, spacing: float,
                     sea_level: float, deserts: list[tuple[float, float, float]],
                     sun_azimuth: float, height_at: Callable[[float, float], float]
                     ) -> list[CameraPose]:
    """The sea, desert, forest and sunset poses of a world (height and material maps of
    n x n cells, `spacing` metres apart, and `height_at(x, z)` of world metres; deserts as
    world x, z, radius); a pose is left out where the world has nothing of its kind."""
    n = height.shape[0]

    def at(x: float, z: float, up: float) -> tuple[float, float, float]:
        return (float(x), max(float(height_at(x, z)), sea_level) + up, float(z))

    poses = [p for p in (_sea(height, material, spacing, sea_level, at),
                         _desert(deserts, (n - 1) * spacing / 2.0, at),
                         _forest(material, spacing, at),
                         _sunset(height, material, spacing, sea_level, sun_azimuth, at))
             if p]
    return poses


def _sea(height: np.ndarray, material: np.ndarray, spacing: float, sea_level: float,
         at: Callable[..., tuple[float, float, float]]) -> CameraPose | None:
    """On the land cell beside the sea with the most sea within 200 m, looking out."""
    sea = (height < sea_level) & (material == Material.SEA_BED)
    if not sea.any() or sea.all():
        return None
    r = max(1, int(200.0 / spacing))
    open_water = _box_sum(sea, r)
    shore = ~sea & (_box_sum(sea, 1) > 0)
    sub = np.zeros_like(shore)
    sub[::STEP, ::STEP] = True
    candidates = np.flatnonzero((shore & sub).ravel())
    if candidates.size == 0:
        return None
    best = candidates[np.argmax(open_water.ravel()[candidates])]
    i, j = divmod(int(best), height.shape[1])
    window = sea[max(0, i - r):i + r + 1, max(0, j - r):j + r + 1]
    wi, wj = np.nonzero(window)
    di = float(wi.mean()) + max(0, i - r) - i
    dj = float(wj.mean()) + max(0, j - r) - j
    norm = max(math.hypot(di, dj), 1e-6)
    x, z = j * spacing, i * spacing
    tx, tz = x + dj / norm * 600.0, z + di / norm * 600.0
    return look_at("sea", at(x - dj / norm * 30.0, z - di / norm * 30.0, 25.0),
                   at(tx, tz, 0.0), "on the shore, looking out to sea")


def _desert(deserts: list[tuple[float, float, float]], middle: float,
            at: Callable[..., tuple[float, float, float]]) -> CameraPose | None:
    """On the largest desert's rim on the side of the world's middle, 30 m up, looking
    across it (a desert near the world's edge has the sea behind it)."""
    if not deserts:
        return None
    x, z, r = max(deserts, key=lambda d: d[2])
    dx, dz = middle - x, middle - z
    norm = max(math.hypot(dx, dz), 1e-6)
    eye = at(x + dx / norm * 0.8 * r, z + dz / norm * 0.8 * r, 30.0)
    return look_at("desert", eye, at(x, z, 0.0), "on the rim of the desert, looking across")


def _forest(material: np.ndarray, spacing: float,
            at: Callable[..., tuple[float, float, float]]) -> CameraPose | None:
    """Inside the densest patch of forest floor (100 m across), above the undergrowth."""
    floor = np.isin(material, FOREST)
    if not floor.any():
        return None
    r = max(1, int(50.0 / spacing))
    dense = _box_sum(floor, r).astype(np.float64)
    edge = r + 1  # away from the world's border, where the window is cut
    dense[:edge], dense[-edge:], dense[:, :edge], dense[:, -edge:] = -1, -1, -1, -1
    i, j = np.unravel_index(int(np.argmax(dense)), dense.shape)
    x, z = j * spacing, i * spacing
    eye = at(x - 30.0, z - 30.0, 7.0)
    return look_at("forest", eye, at(x + 10.0, z + 10.0, 2.0), "among the trees of the "
                   "densest forest")


def _sunset(height: np.ndarray, material: np.ndarray, spacing: float, sea_level: float,
            sun_azimuth: float, at: Callable[..., tuple[float, float, float]]
            ) -> CameraPose | None:
    """Where the terrain towards the setting sun rises to the sun's height (within 1.5 km):
    the disc sits on the ridge line, half hidden. The eye stands on bare ground (rock or
    snow, where only stones grow), so no tree of its own fills the view. The pose carries
    its time of day."""
    sun = Sun(time_of_day=SUNSET_TIME, azimuth=sun_azimuth).direction()
    horiz = math.hypot(sun[0], sun[2])
    dx, dz = sun[0] / horiz, sun[2] / horiz
    elevation = math.atan2(sun[1], horiz)
    n = height.shape[0]
    grid = np.arange(STEP, n - STEP, STEP * 2)
    ci, cj = (a.ravel() for a in np.meshgrid(grid, grid, indexing="ij"))  # row by row
    keep = (height[ci, cj] >= sea_level + 2.0) & np.isin(material[ci, cj], BARE)
    ci, cj = ci[keep], cj[keep]
    if ci.size == 0:
        return None
    dist = np.arange(2.0 * spacing, 1500.0, 2.0 * spacing)  # from the eye: a near bump hides it too
    x, z = cj * spacing, ci * spacing  # every candidate's ray towards the sun at once
    jj = np.clip(np.rint((x[:, None] + dx * dist) / spacing).astype(int), 0, n - 1)
    ii = np.clip(np.rint((z[:, None] + dz * dist) / spacing).astype(int), 0, n - 1)
    rise = np.maximum(height[ii, jj], sea_level) - height[ci, cj][:, None] - 4.0
    ridge = np.arctan2(rise, dist).max(axis=1)
    best = int(np.argmin(np.abs(ridge - (elevation - math.radians(0.5)))))  # the first
    x, z = float(x[best]), float(z[best])
    eye = at(x, z, 4.0)
    target = (eye[0] + dx * 1000.0, eye[1] + math.tan(elevation) * 1000.0, eye[2] + dz * 1000.0)
    pose = look_at("sunset", eye, target, "the sun setting behind a ridge "
                   f"(time of day {SUNSET_TIME})")
    return dataclasses.replace(pose, time_of_day=SUNSET_TIME)
