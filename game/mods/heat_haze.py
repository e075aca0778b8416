"""Example mod: a heat-haze post effect with its own settings, and a system that drives it.

It shows the whole recipe for a new full-screen effect in one file: a settings group
(`heat_haze.enabled`, `heat_haze.strength`), a SIM system placed by name
(`after="sun"`), and one HDR_POST pass in the DISTORT slot that reads `hdr` and hands on
its next version (`fullscreen_effect`), without naming any neighbour; its shader,
`heat_haze.frag`, sits beside this file. Load it with
`terra render --mod game/mods/heat_haze.py --set heat_haze.strength=2`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import esper

from engine.app import App
from engine.components import Sun
from engine.gpu.resources import HdrSlot
from engine.schedule import Phase, System
from engine.settings import SettingsGroup, setting
from systems.post import fullscreen_effect


@dataclass(slots=True)
class HeatHazeSettings(SettingsGroup):
    """The shimmer's switch and strength."""

    group = "heat_haze"
    enabled: bool = setting(True, "shimmer the lower half of the image when the sun is high")
    strength: float = setting(1.0, "multiplier on the shimmer's amplitude", range=(0.0, 10.0))


@dataclass(slots=True)
class HeatHaze:
    """Strength of the shimmer (0..1, highest at noon) and its phase."""

    strength: float = 0.0
    phase: float = 0.0


class HeatHazeSystem(System):
    """Sets the haze strength from the sun's elevation every tick."""

    name = "heat_haze"
    phase = Phase.SIM
    reads = (Sun,)
    writes = (HeatHaze,)
    after = ("sun",)

    def __init__(self, haze: HeatHaze) -> None:
        self.haze = haze

    def run(self, app: App, dt: float) -> None:
        """Follow the sun."""
        suns = esper.get_component(Sun)
        elevation = suns[0][1].direction()[1] if suns else 0.0
        self.haze.strength = max(0.0, elevation) ** 2
        self.haze.phase = app.clock.time * math.tau


def mod(app: App) -> None:
    """Add the settings, the haze system and its post effect."""
    settings = app.settings.add(HeatHazeSettings)
    haze = HeatHaze()
    esper.create_entity(haze)
    app.add_system(HeatHazeSystem(haze))
    fullscreen_effect(app, "heat_haze", "heat_haze.frag", slot=HdrSlot.DISTORT,
                      feature="heat_haze", root=Path(__file__).parent,
                      uniforms=lambda: {"u_strength": haze.strength * 0.004 * settings.strength,
                                        "u_time": haze.phase})
