"""The lighting system: deferred Blinn-Phong from the sun, sky and fog, into `hdr`."""

from __future__ import annotations

from typing import Any

from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.resources import Target
from engine.schedule import Phase, System
from engine.frame_data import FrameData
from systems.shadow import ShadowSettings

__all__ = ["LightingSystem"]


class LightingSystem(System):
    """Declares the `lighting` pass: G-buffer in, HDR colour out."""

    name = "lighting"
    phase = Phase.RENDER
    after = ("gbuffer",)

    def setup(self, app: Any) -> None:
        """Declare the pass (sampling the shadow map when a shadow system runs) and its program."""
        shadows = app.resources.get(ShadowSettings)
        reads = ["albedo", "normal", "material", "depth"] + (["shadow_map"] if shadows else [])
        defines = {"SHADOWS": int(shadows is not None),
                   "SHADOW_TEXEL": 1.0 / shadows.resolution if shadows else 0.0}
        self.shader = FullscreenProgram(app.gl, "lighting/deferred.frag", defines) \
            if app.gl else None
        app.graph.add_pass("lighting", lambda ctx: self.draw(app, ctx), reads=reads,
                           writes=(Target("hdr", "rgba16f", clear=None),))

    def draw(self, app: Any, ctx: Any) -> None:
        """Shade every pixel."""
        if self.shader is not None:
            ctx.frame = app.resources.get(FrameData)
            self.shader.draw(ctx)

    def teardown(self, app: Any) -> None:
        """Free the lighting program."""
        if self.shader is not None:
            self.shader.release()
