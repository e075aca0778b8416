"""A full-screen triangle program: the building block of lighting and post passes.

The pass's declared state (no depth test, no culling for `FULLSCREEN`) is set by the graph.
Each program can rebuild itself from its files (`reload`, a `ReloadableProgram`), for
engine.hot_reload.
"""

from __future__ import annotations

from pathlib import Path

import moderngl

from engine.gpu.pass_context import PassContext
from engine.gpu.program import ReloadableProgram

__all__ = ["FullscreenProgram"]


class FullscreenProgram(ReloadableProgram):
    """A fragment shader drawn over the whole target with `common/fullscreen.vert`."""

    def __init__(self, gl: moderngl.Context, fragment: str, defines: dict[str, object] | None = None,
                 root: Path | None = None) -> None:
        super().__init__(gl, "common/fullscreen.vert", fragment, defines, root=root)
        self.vao = self.vertex_array([])

    def draw(self, ctx: PassContext, aliases: dict[str, str] | None = None, **uniforms: object) -> None:
        """Bind the pass's inputs, set frame and extra uniforms, and draw."""
        ctx.bind(self.program, aliases)
        if ctx.frame is not None:
            ctx.frame.apply(self.program)
        for name, value in uniforms.items():
            if self.program.get(name, None) is not None:
                self.program[name].value = value
        self.vao.render(vertices=3)

    def draw_source(self, ctx: PassContext, **uniforms: object) -> None:
        """Draw a pass with a single input, sampled as `t_source` whatever its name."""
        (source,) = ctx.units
        self.draw(ctx, aliases={source: "t_source"}, **uniforms)
