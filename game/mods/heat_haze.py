"""Example mod: a heat-haze post effect and a system that drives its strength.

It shows both halves of a mod: a SIM system placed by name (`after="sun"`)
and a frame-graph pass inserted into the post chain before tone mapping.
Load it with `terra render --mod game/mods/heat_haze.py`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import esper

from engine.components import Sun
from engine.schedule import Phase, System
from systems.post import PostEffect, PostSystem


@dataclass(slots=True)
class HeatHaze:
    """Strength of the shimmer, highest at noon."""

    strength: float = 0.0


class HeatHazeSystem(System):
    """Sets the haze strength from the sun's elevation every tick."""

    name = "heat_haze"
    phase = Phase.SIM
    reads = (Sun,)
    writes = (HeatHaze,)
    after = ("sun",)

    def setup(self, app: Any) -> None:
        """Create the haze component and hook the post effect's uniforms to it."""
        self.haze = HeatHaze()
        esper.create_entity(self.haze)
        self.effect = app.resources["heat_haze.effect"]

    def run(self, app: Any, dt: float) -> None:
        """Follow the sun."""
        suns = esper.get_component(Sun)
        elevation = suns[0][1].direction()[1] if suns else 0.0
        self.haze.strength = max(0.0, elevation) ** 2
        self.effect.uniforms["u_strength"] = self.haze.strength * 0.004
        self.effect.uniforms["u_time"] = app.clock.time * math.tau


def mod(app: Any) -> None:
    """Add the haze system and its post effect."""
    post = app.system("post")
    assert isinstance(post, PostSystem)
    effect = post.add_effect(app, PostEffect("heat_haze", "mods/heat_haze.frag",
                                             uniforms={"u_strength": 0.0}))
    app.resources["heat_haze.effect"] = effect
    app.add_system(HeatHazeSystem())
