"""The G-buffer: the pass that creates and clears it; geometry passes draw on top.

Geometry features (terrain mesh, clipmap, vegetation) add passes that write
`GBUFFER_TARGETS` by name; the lighting pass reads them. The layout is in
`shaders/common/gbuffer.glsl`.
"""

from __future__ import annotations

from typing import Any

from engine.gpu.resources import Target
from engine.schedule import Phase, System

__all__ = ["GBufferSystem", "GBUFFER_TARGETS", "GBUFFER"]

GBUFFER = (
    Target("albedo", "rgba8", clear=(0.0, 0.0, 0.0, 0.0)),
    Target("normal", "rgba16f", clear=(0.0, 0.0, 0.0, 0.0)),
    Target("material", "rgba8", clear=(0.0, 0.0, 0.0, 0.0)),
    Target("depth", "depth24", clear=1.0, filter="nearest"),
)
GBUFFER_TARGETS = tuple(t.name for t in GBUFFER)


class GBufferSystem(System):
    """Declares the `gbuffer` pass that creates and clears albedo, normal, material, depth."""

    name = "gbuffer"
    phase = Phase.RENDER

    def setup(self, app: Any) -> None:
        """Declare the creating pass; it only clears (the graph does that)."""
        app.graph.add_pass("gbuffer", lambda ctx: None, writes=GBUFFER)
