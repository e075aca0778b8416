"""The report's model maps: noise map, mountain maps 1-3, desert (dune) maps 1-2, gauss17."""

from __future__ import annotations

import numpy as np

__all__ = [
    "noise_map",
    "mountain_maps",
    "desert_maps",
    "gauss17",
    "MAP_SIZE",
]

MAP_SIZE = 32


def noise_map(rng: np.random.Generator, size: int = MAP_SIZE) -> np.ndarray:
    """A size x size map of uniform noise in [-1, 1) (the report's `noiseMap`)."""
    return rng.random((size, size)) * 2.0 - 1.0


def mountain_maps() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mountain maps 1-3: 0 at the rim, 1 in the centre (33 x 33, float64).

    The report's maps are 32 x 32 with the centre at index 16, so only one rim is 0; here
    index 32 is added so that both rims are exactly 0 and a stamp has no step at its edge.
    1 is a linear pyramid. 2 multiplies cosines of the normalised indices; the report's
    printed parentheses are broken (as printed it is not 0 at the rim), so this uses
    cos(pi/2 * (i-16)/16) per axis, which has the stated properties. 3 is (1 + 2**5) / 2.
    """
    i = np.arange(MAP_SIZE + 1, dtype=np.float64)
    lin = (16.0 - np.abs(i - 16.0)) / 16.0
    m1 = lin[:, None] * lin[None, :]
    c = np.cos(0.5 * np.pi * (i - 16.0) / 16.0)
    m2 = c[:, None] * c[None, :]
    m3 = (m1 + m2**5) / 2.0
    return m1, m2, m3


def desert_maps(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Dune maps 1 and 2 as printed in the report (1.1.6.3), 33 x 33 like the mountain maps."""
    x = np.arange(MAP_SIZE + 1, dtype=np.float64)[:, None]
    z = np.arange(MAP_SIZE + 1, dtype=np.float64)[None, :]
    m1, _, m3 = mountain_maps()
    jitter = (rng.random((MAP_SIZE + 1, MAP_SIZE + 1)) * 2 - 1) / 200
    d1 = m1 * (0.05 * (jitter + np.cos(x / 6 * np.pi)) + np.cos(z / 12 * np.pi))
    d2 = (
        (np.sin((x / 16 - 1) * np.pi) * np.cos((z / 480.5 - 1) * np.sqrt(np.pi / 2)) + 2) / 2 * m3
    ) / 1.1180068
    return d1, d2


def gauss17() -> np.ndarray:
    """17 x 17 radial Gaussian bump, exactly 1 in the centre and 0 from the rim outwards."""
    i = np.arange(17, dtype=np.float64) - 8.0
    r2 = (i[:, None] ** 2 + i[None, :] ** 2) / 64.0
    sigma2 = 0.18
    g = np.exp(-r2 / (2 * sigma2))
    edge = np.exp(-1.0 / (2 * sigma2))
    return np.clip((g - edge) / (1 - edge), 0.0, 1.0)
