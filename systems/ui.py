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

import moderngl

from engine.app import App
from engine.errors import TerraError
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.graph_types import CompiledGraph
from engine.gpu.handles import LDR
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import FORMATS, FrameGraphError, Read, Stage, Target, UiSlot

__all__ = ["BufferView", "buffer_view", "show_buffers", "view_tiles", "viewable",
           "check_view_names"]

_MODES = {"colour": 0, "depth": 1, "normal": 2, "light_depth": 3, "mono": 4, "eye_depth": 5,
          "thickness": 6}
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
    if view is None:
        view = app.resources[BufferView] = BufferView()
    if view.resources:
        show_buffers(app, view, view.resources)


def viewable(compiled: CompiledGraph) -> list[str]:
    """Names of the compiled graph's textures the buffer view can show, sorted (buffers,
    cube maps and imported plain textures draw nothing in a tile)."""
    return sorted(n for n, r in compiled.resources.items()
                  if r.shape in ("texture", "array") and r.kind != "imported"
                  or (r.kind == "imported" and r.shape == "array"))


def check_view_names(app: App, names: list[str], what: str = "--view") -> None:
    """Raise a `TerraError` naming the valid views when `names` is empty or holds a name
    the app's graph cannot show (an unknown one would draw an empty tile)."""
    try:
        compiled = app.graph.compile(app.output_size)
    except FrameGraphError:
        return  # a broken mod's pass: compiling at start drops it and reports it
    # a switched-off feature's targets too: their tiles show the input's default until
    # the feature is switched on (in the menu or by a setting)
    valid = sorted({*viewable(compiled), *(t.name for p in app.graph.passes for t in p.creates
                                          if isinstance(t, Target) and not t.cube)})
    bad = [n for n in names if n not in valid]
    if not names:
        raise TerraError(f"{what}: no resource names given (valid: {', '.join(valid)})")
    if bad:
        raise TerraError(f"{what} {','.join(names)}: {', '.join(map(repr, bad))} is not a "
                         f"texture of the frame graph (valid: {', '.join(valid)})")


def view_tiles(count: int, size: tuple[int, int]) -> list[tuple[int, int, int, int]]:
    """The tiles (x, y, w, h, GL origin bottom-left) of `count` resources, row by row from
    the top left."""
    if count <= 0:
        return []
    cols = math.ceil(math.sqrt(count))
    rows = math.ceil(count / cols)
    w, h = size[0] // cols, size[1] // rows
    return [((i % cols) * w, (rows - 1 - i // cols) * h, w, h) for i in range(count)]


def show_buffers(app: App, view: BufferView, names: list[str]) -> None:
    """(Re)declare the buffer-view pass for `names` (none: remove it); the graph recompiles
    before the next frame. Inputs are optional, so a tile of a resource whose feature was
    switched off shows that input's default instead of failing the graph."""
    view.resources = list(names)
    if any(p.name == "ui.buffer_view" for p in app.graph.passes):
        app.graph.remove_pass("ui.buffer_view")
    app.invalidate_graph()
    if not names:
        return
    names = list(names)
    shaders: dict[str, FullscreenProgram] = {}

    def prepare(gl: moderngl.Context) -> None:
        shaders["plain"] = FullscreenProgram(gl, "ui/buffer_view.frag", {"ARRAY": 0})
        shaders["array"] = FullscreenProgram(gl, "ui/buffer_view.frag", {"ARRAY": 1})
        for s in shaders.values():
            app.on_close(s.release)

    def draw(ctx: PassContext) -> None:
        if ctx.fbo is not None:
            ctx.fbo.clear(0.0, 0.0, 0.0, 1.0)  # tiles may leave a margin
        for name, tile in zip(names, view_tiles(len(names), ctx.size), strict=True):
            ctx.viewport(tile)
            res = ctx.info(name)
            if res is not None and res.format in FORMATS and FORMATS[res.format].depth:
                mode = "depth" if name == "depth" else "light_depth"
            elif name in _NAMED:
                mode = _NAMED[name]
            elif res is not None and res.format in FORMATS and FORMATS[res.format].components == 1:
                mode = "mono"  # one channel (AO, masks, luminance): grey, not red
            else:
                mode = "colour"
            layered = isinstance(ctx.texture(name), moderngl.TextureArray)
            shader = shaders["array"] if layered else shaders["plain"]
            shader.draw(ctx, aliases={name: "t_source"}, u_mode=_MODES[mode])

    reads = [Read(n, optional=True, default=(0.0, 0.0, 0.0, 1.0)) for n in names
             if n != LDR.name]
    app.graph.add_pass("ui.buffer_view", draw, stage=Stage.UI, slot=UiSlot.VIEW,
                       reads=(*reads, LDR), writes=(LDR,), prepare=prepare, feature="buffer_view")
