"""The lighting feature: deferred Blinn-Phong from the sun, sky and fog, into `hdr`.

Optional inputs: `shadow_map` (the shadow feature) and `ao` (ambient occlusion, r channel,
at any size; it multiplies only ambient light, never the sun). Without them the pass
samples 1x1 defaults: fully lit, unoccluded.
"""

from __future__ import annotations

from typing import Any

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.resources import Read, Stage, Target
from systems.gbuffer import GBUFFER_TARGETS
from systems.shadow import SHADOW_MAP, ShadowSettings

__all__ = ["lighting"]


def lighting(app: App) -> None:
    """Feature: the `lighting` pass, G-buffer and (optional) shadow map in, HDR colour out."""
    shader: list[FullscreenProgram] = []
    shadow = app.settings.add(ShadowSettings)

    def prepare(gl: Any) -> None:
        shader.append(FullscreenProgram(gl, "lighting/deferred.frag"))
        app.on_close(shader[0].release)

    def draw(ctx: Any) -> None:
        frame = ctx.frame
        shadowed = ctx.has(SHADOW_MAP) and frame is not None and frame.light_view_proj is not None
        shader[0].draw(ctx, u_shadows=int(shadowed), u_shadow_texel=1.0 / shadow.resolution)

    app.graph.add_pass("lighting", draw, stage=Stage.LIGHTING, prepare=prepare,
                       reads=(*GBUFFER_TARGETS, Read(SHADOW_MAP, optional=True, default=1.0),
                              Read("ao", optional=True, default=(1.0, 1.0, 1.0, 1.0))),
                       writes=(Target("hdr", "rgba16f", clear=None),))
