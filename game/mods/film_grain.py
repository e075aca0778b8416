"""Example mod: film grain, the sensor's noise, in HDR.

A settings group (`film_grain.enabled`, `film_grain.intensity`, `film_grain.size`) and one
HDR_POST pass in the FILM slot, the last of the stage; its shader, `film_grain.frag`, sits
beside this file. The grain changes with the frame's time (`u_time`, set from the frame
data), so replays draw the same grain. Load it with
`terra render --mod game/mods/film_grain.py --set film_grain.intensity=0.1`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from engine.app import App
from engine.gpu.resources import HdrSlot
from engine.settings import SettingsGroup, setting
from systems.post import fullscreen_effect


@dataclass(slots=True)
class FilmGrainSettings(SettingsGroup):
    """How strong the grain is, and how big."""

    group = "film_grain"
    enabled: bool = setting(True, "add film grain")
    intensity: float = setting(0.05, "relative brightness change of a grain",
                               range=(0.0, 1.0))
    size: float = setting(1.5, "grain size in pixels", range=(1.0, 8.0))


def mod(app: App) -> None:
    """Add the settings and the grain pass."""
    s = app.settings.add(FilmGrainSettings)
    fullscreen_effect(app, "film_grain", "film_grain.frag", slot=HdrSlot.FILM,
                      feature="film_grain", root=Path(__file__).parent,
                      uniforms=lambda: {"u_intensity": s.intensity, "u_size": s.size})
