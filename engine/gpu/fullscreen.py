"""A full-screen triangle program: the building block of lighting and post passes.

The pass's declared state (no depth test, no culling for `FULLSCREEN`) is set by the graph.
Each program can rebuild itself from its files (`reload`), for engine.hot_reload.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import moderngl

from engine.gpu.pass_context import PassContext
from engine.gpu.shaders import build_program
from engine.hot_reload import built
from engine.paths import SHADERS

__all__ = ["FullscreenProgram"]


class FullscreenProgram:
    """A fragment shader drawn over the whole target with `common/fullscreen.vert`."""

    def __init__(self, gl: moderngl.Context, fragment: str, defines: dict[str, object] | None = None,
                 root: Path | None = None) -> None:
        self.gl = gl
        self.label = fragment
        self._source = (fragment, defines, root or SHADERS)
        self.program, self.files = self._build()
        self.vao = gl.vertex_array(self.program, [])
        built(self)

    def _build(self) -> tuple[Any, list[Path]]:
        fragment, defines, root = self._source
        return build_program(self.gl, "common/fullscreen.vert", fragment, defines, root=root)

    def reload(self) -> None:
        """Compile the files again and swap the new program in, keeping the values of the
        uniforms both have; a ShaderError leaves the current program in place."""
        program, files = self._build()
        for name in self.program:
            old, new = self.program[name], program.get(name, None)
            if hasattr(old, "value") and type(new) is type(old) and \
                    getattr(old, "dimension", 0) == getattr(new, "dimension", 0):
                try:
                    new.value = old.value
                except Exception:  # another type or array size under the same name
                    pass
        vao = self.gl.vertex_array(program, [])
        self.release()
        self.program, self.vao, self.files = program, vao, files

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

    def release(self) -> None:
        """Free the program and its vertex array."""
        self.vao.release()
        self.program.release()
