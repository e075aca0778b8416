"""The sun system: advance the day cycle by fixed ticks."""

from __future__ import annotations

import struct

import esper
import numpy as np

from engine.app import App
from engine.components import Sun
from engine.schedule import Phase, System

__all__ = ["SunSystem"]


class SunSystem(System):
    """Moves every sun along its day; `time_of_day` wraps at 1."""

    name = "sun"
    phase = Phase.SIM
    writes = (Sun,)
    after = ("camera",)

    def run(self, app: App, dt: float) -> None:
        """Advance the time of day by one tick."""
        for _, sun in esper.get_component(Sun):
            if sun.day_length_s > 0:
                sun.time_of_day = (sun.time_of_day + dt / sun.day_length_s) % 1.0

    def state_hash(self, app: App) -> bytes | None:
        """Every sun's time of day, as exact doubles."""
        return b"".join(struct.pack("<d", s.time_of_day) for _, s in esper.get_component(Sun))

    def snapshot(self, app: App) -> dict[str, np.ndarray] | None:
        """Every sun's time of day."""
        return {"Sun.time_of_day": np.array([s.time_of_day for _, s in esper.get_component(Sun)],
                                            np.float64)}

    def restore(self, app: App, state: dict[str, np.ndarray]) -> None:
        """Set every sun's time of day from the snapshot."""
        suns = [s for _, s in esper.get_component(Sun)]
        values = state["Sun.time_of_day"]
        if len(values) != len(suns):
            raise ValueError(f"{len(values)} suns, the app has {len(suns)}")
        for sun, value in zip(suns, values, strict=True):
            sun.time_of_day = float(value)
