"""Where each clipmap level lies for a camera position: snapping and the trim sides.

Level l snaps its reference point p_l to a multiple of 2 s_l (twice its spacing);
its min corner is o_l = p_l - (m - 1) 2 s_l, always a multiple of the next level's
spacing, so its border vertices lie on the coarser grid. The finer level then sits
in the coarser ring's hole either at the low side (d = 0) or one coarse cell higher
(d = 1); the L-shaped trim fills the other side. This closed form gives the same
placements as the report's recursive ring shift: a level moves only when the finer
level has no room left inside it (tests check that property on random walks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.terrain.clipmap.geometry import ClipmapConfig

__all__ = ["Placement", "place_levels"]


@dataclass(frozen=True, slots=True)
class Placement:
    """Level origins (L, 2) in world cells (x, z) and trim sides (L, 2) of each ring."""

    origins: np.ndarray
    trims: np.ndarray

    def key(self) -> bytes:
        """Bytes identifying this placement (for replay state hashes)."""
        return self.origins.astype(np.int64).tobytes()

    def centre(self, cfg: ClipmapConfig, level: int = 0) -> np.ndarray:
        """Centre of a level's footprint in world cells."""
        return self.origins[level] + ((cfg.n - 1) << level) / 2


def place_levels(cfg: ClipmapConfig, camera_cells: tuple[float, float]) -> Placement:
    """Place every level for a camera at `camera_cells` (world cells, x and z)."""
    cam = np.asarray(camera_cells, dtype=np.float64)
    levels = cfg.levels
    refs = np.empty((levels, 2), np.int64)
    for lvl in range(levels):
        step = 2 << lvl
        refs[lvl] = np.floor(cam / step).astype(np.int64) * step
    origins = refs - (cfg.m - 1) * (2 << np.arange(levels, dtype=np.int64))[:, None]
    trims = np.zeros((levels, 2), np.int64)
    for lvl in range(1, levels):
        trims[lvl] = (refs[lvl - 1] - refs[lvl]) // (1 << lvl)  # 0 or 1 coarse cell
    return Placement(origins, trims)
