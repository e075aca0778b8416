"""Components shared by the engine's core systems: camera, sun, input state.

Components are data-only dataclasses. Feature systems define their own
components next to them (e.g. `systems.sph.WaterEmitter`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["Camera", "Sun", "InputState"]


@dataclass(slots=True)
class Camera:
    """A perspective camera: position in metres (y up), yaw/pitch in radians."""

    position: tuple[float, float, float] = (0.0, 40.0, 0.0)
    yaw: float = 0.0
    pitch: float = -0.2
    fov_deg: float = 60.0
    near: float = 0.5
    far: float = 4000.0
    speed: float = 20.0  # metres per second when a move key is held
    turn_rate: float = 0.003  # radians per pixel of mouse motion

    def forward(self) -> tuple[float, float, float]:
        """Unit view direction (yaw 0 looks along -z)."""
        cp = math.cos(self.pitch)
        return (-math.sin(self.yaw) * cp, math.sin(self.pitch), -math.cos(self.yaw) * cp)


@dataclass(slots=True)
class Sun:
    """The sun on a day cycle: `time_of_day` 0..1 (0.5 = noon), its light colour and strength."""

    time_of_day: float = 0.35
    day_length_s: float = 240.0
    azimuth: float = 0.6  # radians around the y axis of the sun's path
    color: tuple[float, float, float] = (1.0, 0.95, 0.85)
    intensity: float = 1.6

    def direction(self) -> tuple[float, float, float]:
        """Unit vector from the ground towards the sun."""
        angle = (self.time_of_day - 0.25) * 2.0 * math.pi  # 0.25 sunrise, 0.75 sunset
        elev = math.sin(angle)
        horiz = math.cos(angle)
        return (horiz * math.cos(self.azimuth), elev, horiz * math.sin(self.azimuth))


@dataclass(slots=True)
class InputState:
    """Input of the current tick: keys held, mouse motion, and this tick's events."""

    held: set[str] = field(default_factory=set)
    mouse_dx: float = 0.0
    mouse_dy: float = 0.0
    events: list[tuple[str, ...]] = field(default_factory=list)
