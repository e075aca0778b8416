"""Scene geometry handed to the solver: domain box, walls, height field, emitters."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from engine.errors import TerraError

__all__ = ["Box", "HeightField", "EmitterSpec", "emitter_slots", "IMMORTAL"]

IMMORTAL = 1.0e30  # lifetime and period of a fill emitter (finite: no inf in buffers)


@dataclass(slots=True, frozen=True)
class Box:
    """An axis-aligned box [lo, hi] in metres."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def size(self) -> np.ndarray:
        """Edge lengths [m]."""
        return np.asarray(self.hi, np.float64) - np.asarray(self.lo, np.float64)


@dataclass(slots=True)
class HeightField:
    """Terrain heights y(x, z) on a regular grid: heights[iz, ix] at origin + (ix, iz) * spacing."""

    heights: np.ndarray  # float32, shape (nz, nx), metres
    origin: tuple[float, float]  # (x0, z0) [m]
    spacing: float  # [m]

    def __post_init__(self) -> None:
        """Validate shape, dtype and finiteness."""
        h = np.ascontiguousarray(self.heights, dtype=np.float32)
        if h.ndim != 2 or min(h.shape) < 2:
            raise TerraError(f"height field must be 2-D with at least 2x2 samples, got {h.shape}")
        if not np.isfinite(h).all():
            bad = tuple(int(v) for v in np.argwhere(~np.isfinite(h))[0])
            raise TerraError(f"height field has a non-finite sample at (iz, ix) = {bad}")
        if not self.spacing > 0:
            raise TerraError(f"height field spacing must be positive, got {self.spacing}")
        self.heights = h

    def sample(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Bilinear height at points (x, z), clamped to the edge like the kernel."""
        nz, nx = self.heights.shape
        tx = np.clip((np.asarray(x) - self.origin[0]) / self.spacing, 0, nx - 1)
        tz = np.clip((np.asarray(z) - self.origin[1]) / self.spacing, 0, nz - 1)
        ix = np.minimum(tx.astype(np.int64), nx - 2)
        iz = np.minimum(tz.astype(np.int64), nz - 2)
        fx, fz = tx - ix, tz - iz
        h = self.heights
        a = h[iz, ix] * (1 - fx) + h[iz, ix + 1] * fx
        b = h[iz + 1, ix] * (1 - fx) + h[iz + 1, ix + 1] * fx
        return a * (1 - fz) + b * fz


@dataclass(slots=True, frozen=True)
class EmitterSpec:
    """A water source: a square nozzle of side x side points, spacing dx, facing `direction`."""

    position: tuple[float, float, float]
    direction: tuple[float, float, float] = (0.0, -1.0, 0.0)
    speed: float = 1.0  # [m/s]
    rate: float = 1000.0  # particles per second
    lifetime: float = 5.0  # [s]
    side: int = 4  # nozzle points per row
    count: int | None = None  # emit this many particles once, never dying (fills a basin)


def emitter_slots(spec: EmitterSpec, dx: float, index: int) -> tuple[int, float]:
    """Number of particle slots and the respawn period [s]; raise when spawns would overlap.

    A stream (count None) has rate * lifetime slots, so slot k spawns at (k + 1) / rate and
    respawns when it dies. A fill (count set) spawns count particles once, which never die.
    """
    if spec.rate <= 0 or spec.lifetime <= 0 or spec.speed <= 0 or spec.side < 1:
        raise TerraError(
            f"emitter {index}: rate, lifetime and speed must be positive and side >= 1 "
            f"(rate={spec.rate}, lifetime={spec.lifetime}, speed={spec.speed}, side={spec.side})"
        )
    gap = spec.speed * spec.side * spec.side / spec.rate
    if gap < 0.9 * dx:
        raise TerraError(
            f"emitter {index}: consecutive particles at one nozzle point spawn {gap:.4g} m apart, "
            f"closer than the particle spacing {dx:.4g} m; lower the rate, raise the speed or "
            f"widen the nozzle (side)"
        )
    if spec.count is not None:
        if spec.count < 1:
            raise TerraError(f"emitter {index}: count must be >= 1, got {spec.count}")
        return int(spec.count), IMMORTAL
    slots = int(math.ceil(spec.rate * spec.lifetime))
    return slots, slots / spec.rate
