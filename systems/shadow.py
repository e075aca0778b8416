"""The shadow system: a depth map of the scene seen from the sun, for the lighting pass.

Geometry features register casters in the `ShadowCasters` resource: a caster
is a callable `draw(ctx, frame)` that renders depth with `u_light_view_proj`.
The lighting pass samples `shadow_map` with a 5x5 filter (the report's
anti-aliased shadow edges) and a normal-offset bias against self-shadowing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from engine.gpu.resources import Read, Target
from engine.schedule import Phase, System
from engine.frame_data import FrameData

__all__ = ["ShadowSystem", "ShadowCasters", "ShadowSettings"]


@dataclass(slots=True)
class ShadowSettings:
    """Shadow-map resolution (texels per side) and the radius it covers around the viewer."""

    resolution: int = 2048
    radius: float = 350.0


@dataclass(slots=True)
class ShadowCasters:
    """Callables that draw shadow-casting depth: `draw(ctx, frame)`, and what they sample."""

    casters: list[Callable[[Any, FrameData], None]] = field(default_factory=list)
    shadow_pass: Any = None  # the declared `shadow` pass, once the shadow system set up

    def add(self, draw: Callable[[Any, FrameData], None], reads: tuple[str, ...] = ()) -> None:
        """Register a caster; `reads` are the textures it samples (alpha tests, heights).

        They become sampled inputs of the shadow pass, so the graph gives them units.
        """
        self.casters.append(draw)
        if reads and self.shadow_pass is not None:
            have = {r.name for r in self.shadow_pass.reads}
            self.shadow_pass.reads += tuple(Read(n) for n in dict.fromkeys(reads) if n not in have)


class ShadowSystem(System):
    """Declares the `shadow` pass (depth only) and draws every registered caster into it."""

    name = "shadow"
    phase = Phase.RENDER
    after = ("view",)
    before = ("gbuffer",)

    def __init__(self, settings: ShadowSettings | None = None) -> None:
        self.settings = settings or ShadowSettings()

    def setup(self, app: Any) -> None:
        """Publish settings and the caster list, declare the pass."""
        app.resources[ShadowSettings] = self.settings
        app.resources.setdefault(ShadowCasters, ShadowCasters())
        size = (self.settings.resolution, self.settings.resolution)
        app.resources[ShadowCasters].shadow_pass = app.graph.add_pass(
            "shadow", lambda ctx: self.draw(app, ctx),
            writes=(Target("shadow_map", "depth24", size, clear=1.0, filter="nearest"),))

    def draw(self, app: Any, ctx: Any) -> None:
        """Render depth from the sun."""
        frame = app.resources.get(FrameData)
        if frame is None or frame.light_view_proj is None:
            return
        gl = ctx.gl
        gl.enable(gl.DEPTH_TEST)
        gl.disable(gl.CULL_FACE)
        for caster in app.resources[ShadowCasters].casters:
            caster(ctx, frame)
