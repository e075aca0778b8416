"""The G-buffer feature: the pass that creates and clears it; geometry features draw onto it.

Geometry features (terrain mesh, clipmap, sea, vegetation) add GEOMETRY passes that write
`GBUFFER_WRITES` (commutative: opaque, depth-tested, so their order does not matter);
the lighting pass reads the finished targets. The layout is `engine.layouts.GBUFFER_LAYOUT`.
"""

from __future__ import annotations

from engine.app import App
from engine.gpu.resources import Stage, Target, Write
from engine.layouts import GBUFFER_LAYOUT

__all__ = ["gbuffer", "GBUFFER", "GBUFFER_TARGETS", "GBUFFER_WRITES"]

GBUFFER = tuple(Target(name, fmt, clear=1.0, filter="nearest") if fmt == "depth24"
                else Target(name, fmt, clear=(0.0, 0.0, 0.0, 0.0)) for name, fmt in GBUFFER_LAYOUT)
GBUFFER_TARGETS = tuple(t.name for t in GBUFFER)
GBUFFER_WRITES = tuple(Write(n, commutative=True) for n in GBUFFER_TARGETS)


def gbuffer(app: App) -> None:
    """Feature: declare the `gbuffer` pass (it only clears; the graph does that)."""
    app.graph.add_pass("gbuffer", lambda ctx: None, stage=Stage.GEOMETRY, writes=GBUFFER)
