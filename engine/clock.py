"""Fixed-timestep simulation clock, decoupled from the frame rate."""

from __future__ import annotations

import math

__all__ = ["FixedClock"]


class FixedClock:
    """Turns variable frame times into a whole number of fixed ticks.

    `advance(frame_dt)` returns how many ticks to run this frame; the rest of
    the time carries over. At most `max_ticks` run per frame so a stall cannot
    snowball (the dropped time is counted in `dropped_s`). Simulation code sees
    only `dt` and `tick`, never the wall clock.
    """

    def __init__(self, rate_hz: float = 60.0, max_ticks: int = 8) -> None:
        if rate_hz <= 0:
            raise ValueError(f"tick rate must be positive, got {rate_hz}")
        self.rate_hz = rate_hz
        self.dt = 1.0 / rate_hz
        self.max_ticks = max_ticks
        self.tick = 0
        self.accumulator = 0.0
        self.dropped_s = 0.0

    def advance(self, frame_dt: float) -> int:
        """Add `frame_dt` seconds and return the number of ticks now due."""
        if not math.isfinite(frame_dt) or frame_dt < 0:
            frame_dt = 0.0 if frame_dt != math.inf else (self.max_ticks + 1) * self.dt
        self.accumulator += frame_dt
        due = int(self.accumulator / self.dt + 1e-9)
        if due > self.max_ticks:
            self.dropped_s += self.accumulator - self.max_ticks * self.dt
            self.accumulator = self.max_ticks * self.dt
            due = self.max_ticks
        self.accumulator = max(0.0, self.accumulator - due * self.dt)
        return due

    @property
    def alpha(self) -> float:
        """Fraction of a tick left over, for interpolating render state."""
        return min(1.0, self.accumulator / self.dt)

    @property
    def time(self) -> float:
        """Simulation time in seconds (ticks run so far times dt)."""
        return self.tick * self.dt
