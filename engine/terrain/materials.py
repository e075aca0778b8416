"""The material table and the height/slope rule that assigns materials to vertices."""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = [
    "Material",
    "MATERIAL_NAMES",
    "MATERIAL_COLORS",
    "MaterialRule",
    "material_by_name",
    "classify",
]


class Material(IntEnum):
    """Material id of a vertex (stored as uint8)."""

    SEA_BED = 0
    SAND = 1
    GRASS = 2
    EARTH = 3
    LIGHT_ROCK = 4
    DARK_ROCK = 5
    SNOW = 6
    RIVER_BED = 7
    LAKE_BED = 8


MATERIAL_NAMES: dict[int, str] = {int(m): m.name.lower() for m in Material}

MATERIAL_COLORS: dict[int, tuple[int, int, int]] = {
    Material.SEA_BED: (38, 78, 140),
    Material.SAND: (222, 204, 140),
    Material.GRASS: (88, 140, 58),
    Material.EARTH: (120, 92, 60),
    Material.LIGHT_ROCK: (150, 146, 138),
    Material.DARK_ROCK: (84, 80, 78),
    Material.SNOW: (240, 244, 250),
    Material.RIVER_BED: (58, 120, 190),
    Material.LAKE_BED: (48, 100, 170),
}


def material_by_name(name: str) -> Material:
    """Return the material called `name` (case-insensitive); raise KeyError with the known names."""
    try:
        return Material[name.upper()]
    except KeyError:
        known = ", ".join(MATERIAL_NAMES.values())
        raise KeyError(f"unknown material {name!r} (known: {known})") from None


class MaterialRule:
    """Height bands (relative to sea level, in units of the height scale) and slope limits."""

    __slots__ = ("beach", "earth", "rock", "snow", "slope_rock", "slope_earth", "slope_light",
                 "slope_dark")

    def __init__(
        self,
        beach: float = 0.012,
        earth: float = 0.32,
        rock: float = 0.42,
        snow: float = 0.58,
        slope_rock: float = 0.36,
        slope_earth: float = 0.6,
        slope_light: float = 0.7,
        slope_dark: float = 1.3,
    ) -> None:
        # slope_rock: the rock band's ground is rock only from this slope (20 degrees) up;
        # gentler ground there is earth (scree, alpine soil), so that high plateaus are not
        # bare rock (0 keeps the rule of height alone). Light rock from slope_light (35
        # degrees), and snow above the snow line only where gentler than that
        self.beach, self.earth, self.rock, self.snow = beach, earth, rock, snow
        self.slope_rock = slope_rock
        self.slope_earth, self.slope_light, self.slope_dark = slope_earth, slope_light, slope_dark
        if not (0 < beach < earth < rock < snow
                and 0 <= slope_rock < slope_earth < slope_light < slope_dark):
            raise ValueError("material thresholds must increase: beach < earth < rock < snow, slopes too")


def _classify_masks(t: np.ndarray, slope: np.ndarray, r: MaterialRule) -> np.ndarray:
    """The rule written out with masks (t = height above sea in units of the height scale)."""
    m = np.full(t.shape, Material.GRASS, np.uint8)
    m[t >= r.earth] = Material.EARTH
    m[(t >= r.rock) & (slope >= r.slope_rock)] = Material.LIGHT_ROCK
    m[slope >= r.slope_earth] = Material.EARTH
    m[slope >= r.slope_light] = Material.LIGHT_ROCK
    m[(t >= r.snow) & (slope < r.slope_light)] = Material.SNOW
    m[slope >= r.slope_dark] = Material.DARK_ROCK
    m[t < r.beach] = Material.SAND
    m[t < 0] = Material.SEA_BED
    return m


def _table(r: MaterialRule) -> np.ndarray:
    """Material per (height band, slope band): the mask rule evaluated once per band pair."""
    hs = [-1.0, 0.0, r.beach, r.earth, r.rock, r.snow, r.snow + 1.0]
    ss = [0.0, r.slope_rock, r.slope_earth, r.slope_light, r.slope_dark, r.slope_dark + 1.0]
    t = np.array([(a + b) / 2 for a, b in zip(hs[:-2], hs[1:-1], strict=True)] + [hs[-1]])
    sl = np.array([(a + b) / 2 for a, b in zip(ss[:-2], ss[1:-1], strict=True)] + [ss[-1]])
    tt, ss_ = np.meshgrid(t, sl, indexing="ij")
    return _classify_masks(tt, ss_, r).ravel()


def classify(
    height: np.ndarray,
    slope: np.ndarray,
    sea_level: float,
    height_scale: float,
    rule: MaterialRule | None = None,
) -> np.ndarray:
    """Material from height (metres) and slope (rise over run); elementwise, uint8.

    Counts how many height and slope thresholds each vertex passes and looks the pair up in
    a 6 x 5 table (the same result as the mask rule, several times faster).
    """
    r = rule or MaterialRule()
    t = (height - np.float32(sea_level)) * np.float32(1.0 / height_scale)
    band = (t >= 0).view(np.uint8).copy()
    for th in (r.beach, r.earth, r.rock, r.snow):
        band += t >= np.float32(th)
    band *= 5
    for th in (r.slope_rock, r.slope_earth, r.slope_light, r.slope_dark):
        band += slope >= np.float32(th)
    return _table(r)[band]
