"""The UI system: the split-screen buffer view (report 3.2.2).

`BufferView(["ldr", "albedo", "normal", "depth"])` shows any named resources
of the graph side by side in a grid; the view becomes the graph's output.
Depth is shown linearised, normals mapped from [-1, 1] to colours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.resources import FORMATS, Target
from engine.schedule import Phase, System

__all__ = ["BufferView", "UISystem"]

_MODES = {"colour": 0, "depth": 1, "normal": 2, "light_depth": 3}


@dataclass(slots=True)
class BufferView:
    """Which resources to show in the split screen (empty: the normal image)."""

    resources: list[str] = field(default_factory=list)


class UISystem(System):
    """Declares the `ui.buffer_view` pass when a BufferView asks for resources."""

    name = "ui"
    phase = Phase.RENDER
    after = ("post",)
    before = ("present",)

    def setup(self, app: Any) -> None:
        """Declare the split-screen pass and make its target the graph's output."""
        view = app.resources.get(BufferView)
        self.names = list(view.resources) if view else []
        self.shader = self.array_shader = None
        if not self.names:
            return
        self.shader = self.array_shader = None
        if app.gl:
            self.shader = FullscreenProgram(app.gl, "ui/buffer_view.frag", {"ARRAY": 0})
            self.array_shader = FullscreenProgram(app.gl, "ui/buffer_view.frag", {"ARRAY": 1})
        self.formats = {t.name: t.format for p in app.graph.passes for t in p.creates}
        self.formats.update({n: i.format for n, i in app.graph.imports.items()})
        app.graph.add_pass("ui.buffer_view", self.draw, reads=tuple(self.names),
                           writes=(Target("buffer_view", "rgba8", clear=(0.0, 0.0, 0.0, 1.0)),))
        app.graph.output = "buffer_view"

    def draw(self, ctx: Any) -> None:
        """Draw each resource into its tile of the grid."""
        if self.shader is None:
            return
        cols = math.ceil(math.sqrt(len(self.names)))
        rows = math.ceil(len(self.names) / cols)
        w, h = ctx.size[0] // cols, ctx.size[1] // rows
        for i, name in enumerate(self.names):
            col, row = i % cols, rows - 1 - i // cols
            ctx.fbo.viewport = (col * w, row * h, w, h)
            fmt = self.formats.get(name, "rgba8")
            if FORMATS[fmt].depth:
                mode = "depth" if name == "depth" else "light_depth"
            else:
                mode = "normal" if name == "normal" else "colour"
            import moderngl

            shader = self.array_shader if isinstance(ctx.texture(name), moderngl.TextureArray) \
                else self.shader
            shader.draw(ctx, aliases={name: "t_source"}, u_mode=_MODES[mode])

    def teardown(self, app: Any) -> None:
        """Free the view's programs."""
        for shader in (self.shader, self.array_shader):
            if shader is not None:
                shader.release()
