"""Example mod: a vignette, the lens's fall-off of light towards the corners, in HDR.

A settings group (`vignette.enabled`, `vignette.strength`, `vignette.radius`) and one
HDR_POST pass in the LENS slot; its shader, `vignette.frag`, sits beside this file. Load
it with `terra render --mod game/mods/vignette.py --set vignette.strength=0.6`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from engine.app import App
from engine.gpu.resources import HdrSlot
from engine.settings import SettingsGroup, setting
from systems.post import fullscreen_effect


@dataclass(slots=True)
class VignetteSettings(SettingsGroup):
    """How dark the corners get, and where the darkening starts."""

    group = "vignette"
    enabled: bool = setting(True, "darken the image towards its corners")
    strength: float = setting(0.4, "light lost in the corners (0: none, 1: all)",
                              range=(0.0, 1.0))
    radius: float = setting(0.6, "distance from the centre (1: a corner) where it starts",
                            range=(0.0, 1.0))


def mod(app: App) -> None:
    """Add the settings and the vignette pass."""
    s = app.settings.add(VignetteSettings)
    fullscreen_effect(app, "vignette", "vignette.frag", slot=HdrSlot.LENS, feature="vignette",
                      root=Path(__file__).parent,
                      uniforms=lambda: {"u_strength": s.strength, "u_radius": s.radius})
