"""The shadow feature: a depth map of the scene seen from the sun, for the lighting pass.

`shadows(app)` registers `ShadowSettings` and declares the `shadow` pass that creates
and clears `shadow_map`. Geometry features add their own caster passes with
`add_caster`: SHADOW-stage passes that draw depth onto the map (commutatively, so casters
need not know each other). The lighting pass samples `shadow_map` with a 5x5 filter (the
report's anti-aliased shadow edges) and a normal-offset bias against self-shadowing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from engine.app import App
from engine.gpu.resources import OPAQUE, Read, Stage, Target, Write
from engine.settings import SettingsGroup, setting

__all__ = ["shadows", "ShadowSettings", "add_caster", "SHADOW_MAP"]

SHADOW_MAP = "shadow_map"


@dataclass(slots=True)
class ShadowSettings(SettingsGroup):
    """Shadow-map resolution (texels per side) and the radius it covers around the viewer."""

    group = "shadow"
    enabled: bool = setting(True, "draw the sun's shadow map and shade with it")
    resolution: int = setting(2048, "shadow-map texels per side", range=(256, 8192))
    radius: float = setting(350.0, "metres around the viewer the shadow map covers",
                            range=(10.0, 20000.0))


def shadows(app: App) -> None:
    """Feature: shadow settings and the pass that creates and clears the shadow map."""
    settings = app.settings.add(ShadowSettings)
    app.resources[ShadowSettings] = settings
    app.graph.add_pass("shadow", lambda ctx: None, stage=Stage.SHADOW, feature="shadow",
                       writes=(Target(SHADOW_MAP, "depth24",
                                      lambda: (settings.resolution, settings.resolution),
                                      clear=1.0, filter="nearest"),))


def add_caster(app: App, name: str, draw: Callable[[Any], None], reads: Sequence[str | Read] = (),
               feature: str | None = None, prepare: Callable[[Any], None] | None = None) -> None:
    """Declare pass `shadow.<name>`: `draw(ctx)` renders depth with `ctx.frame.light_view_proj`.

    `reads` are the textures it samples (alpha tests, heights); the graph gives them units.
    The pass is culled when shadows or `feature` are switched off.
    """
    app.graph.add_pass(f"shadow.{name}", draw, stage=Stage.SHADOW, reads=reads,
                       writes=(Write(SHADOW_MAP, commutative=True),), state=OPAQUE,
                       feature=("shadow", feature) if feature else "shadow", prepare=prepare)
