"""Default biome placement: put the demo world's biomes on land of the seed's terrain."""

from __future__ import annotations

import numpy as np

from .plan import base_heights, make_plan
from .recipe import DesertSpec, LakeSpec, MountainSpec, RiverSpec, WorldRecipe

__all__ = ["default_recipe", "MAX_RELIEF_M"]

# The demo's relief grows with the world up to about the Earth's (8.8 km from the sea to
# the highest summit): a 75,000-vertex world reaches it, and the largest store a world
# command makes (1,048,577) keeps a valid recipe instead of a height scale out of range
MAX_RELIEF_M = 9000.0


def default_recipe(size: int, seed: int) -> WorldRecipe:
    """The demo recipe: gradient noise, two mountains, a desert, two lakes and a river.

    The base terrain of the seed is looked at on a coarse grid; mountains go on high land,
    lakes and the desert on low land, the river runs from the first mountain to the lake.
    """
    s = float(size)
    lam = s / 2.5
    hs = round(min(lam * 0.3, MAX_RELIEF_M), 3)
    r = WorldRecipe(seed=seed, size=size, wavelength=round(lam, 3), height_scale=hs, base=0.2)
    site = _Sites(r)
    mx, mz = site.pick(0.11, high=True)
    m2x, m2z = site.pick(0.09, high=True)
    lx, lz = site.pick(0.07, high=False, near=(mx, mz))
    dx, dz = site.pick(0.12, high=False)
    l2x, l2z = site.pick(0.05, high=False)
    r.mountains = [
        MountainSpec(mx, mz, round(0.13 * s, 3), round(0.55 * hs, 3), "ds"),
        MountainSpec(m2x, m2z, round(0.09 * s, 3), round(0.40 * hs, 3), "map3"),
    ]
    r.deserts = [DesertSpec(dx, dz, round(0.13 * s, 3), dune_height=round(0.08 * hs, 3))]
    r.lakes = [
        LakeSpec(lx, lz, round(0.045 * s, 3), round(0.12 * hs, 3), rotation=20.0, stretch=0.7),
        LakeSpec(l2x, l2z, round(0.03 * s, 3), round(0.10 * hs, 3)),
    ]
    sx = round(mx + (lx - mx) * 0.25, 3)
    sz = round(mz + (lz - mz) * 0.25, 3)
    r.rivers = [RiverSpec((sx, sz), (lx, lz), width=round(max(3.0, s / 300.0), 3), depth=round(0.02 * hs, 3))]
    return r


class _Sites:
    """Greedy biome placement on land of a recipe's base terrain (coarse look-up)."""

    def __init__(self, r: WorldRecipe, grid: int = 40) -> None:
        self.size = r.size
        lo, hi = 0.14 * (r.size - 1), 0.86 * (r.size - 1)
        self.coords = np.linspace(lo, hi, grid)
        idx = np.rint(self.coords).astype(np.int64)
        self.h = base_heights(make_plan(r), idx, idx).astype(np.float64) / r.height_scale
        self.land = self.h > 0.12
        self.taken: list[tuple[float, float, float]] = []

    def pick(self, radius: float, high: bool, near: tuple[float, float] | None = None) -> tuple[float, float]:
        """A land site (x, z) at least clear of the sites taken so far."""
        zz, xx = np.meshgrid(self.coords, self.coords, indexing="ij")
        score = np.where(self.land, self.h if high else -np.abs(self.h - 0.25), -1e9)
        for tx, tz, tr in self.taken:
            d = np.hypot(xx - tx, zz - tz)
            score = np.where(d < (tr + radius) * self.size * 1.3, -1e9, score)
        if near is not None:
            d = np.hypot(xx - near[0], zz - near[1]) / self.size
            score = np.where(score > -1e8, score - 2.0 * np.abs(d - 0.3), score)
        k = int(np.argmax(score))
        x, z = float(xx.flat[k]), float(zz.flat[k])
        self.taken.append((x, z, radius))
        return round(x, 3), round(z, 3)
