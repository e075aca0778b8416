"""The buffer-view feature: the split-screen view of graph resources (report 3.2.2).

`BufferView(["ldr", "albedo", "normal", "depth"])` in `app.resources` shows any named
resources of the graph side by side in a grid, drawn as the next version of `ldr`.
Depth is shown linearised, normals mapped from [-1, 1] to colours, the fluid's eye depth
(metres, 0: none) near-bright and far-dark, its thickness as 1 - exp(-t / 4 m). Formats and shapes
are looked up in the compiled graph when drawing, so any feature's targets can be shown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.resources import FORMATS, Stage

__all__ = ["BufferView", "buffer_view"]

_MODES = {"colour": 0, "depth": 1, "normal": 2, "light_depth": 3, "eye_depth": 4,
          "thickness": 5}
# resources shown other than by their format: normals, eye depths (metres), thicknesses
_NAMED = {"normal": "normal", "fluid_normal": "normal", "fluid_depth": "eye_depth",
          "fluid_smooth": "eye_depth", "fluid_blur_x": "eye_depth", "fluid_low": "eye_depth",
          "fluid_thickness": "thickness"}


@dataclass(slots=True)
class BufferView:
    """Which resources to show in the split screen (empty: the normal image)."""

    resources: list[str] = field(default_factory=list)


def buffer_view(app: App) -> None:
    """Feature: declare the `ui.buffer_view` pass when a BufferView asks for resources."""
    view = app.resources.get(BufferView)
    names = list(view.resources) if view else []
    if not names:
        return
    shaders: dict[str, FullscreenProgram] = {}

    def prepare(gl: Any) -> None:
        shaders["plain"] = FullscreenProgram(gl, "ui/buffer_view.frag", {"ARRAY": 0})
        shaders["array"] = FullscreenProgram(gl, "ui/buffer_view.frag", {"ARRAY": 1})
        for s in shaders.values():
            app.on_close(s.release)

    def draw(ctx: Any) -> None:
        ctx.fbo.clear(0.0, 0.0, 0.0, 1.0)  # tiles may leave a margin
        cols = math.ceil(math.sqrt(len(names)))
        rows = math.ceil(len(names) / cols)
        w, h = ctx.size[0] // cols, ctx.size[1] // rows
        resources = ctx.runtime.compiled.resources
        for i, name in enumerate(names):
            col, row = i % cols, rows - 1 - i // cols
            ctx.fbo.viewport = (col * w, row * h, w, h)
            res = resources[name]
            if res.format in FORMATS and FORMATS[res.format].depth:
                mode = "depth" if name == "depth" else "light_depth"
            else:
                mode = _NAMED.get(name, "colour")
            import moderngl

            layered = isinstance(ctx.texture(name), moderngl.TextureArray)
            shader = shaders["array"] if layered else shaders["plain"]
            shader.draw(ctx, aliases={name: "t_source"}, u_mode=_MODES[mode])

    app.graph.add_pass("ui.buffer_view", draw, stage=Stage.UI, reads=tuple(dict.fromkeys(
        [*names, "ldr"])), writes=("ldr",), prepare=prepare, feature="buffer_view")
