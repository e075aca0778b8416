"""Running a compiled frame graph on a moderngl context.

`GraphRuntime` allocates one texture per physical slot, the graph's buffers and one
framebuffer per pass (again on resize), then executes the passes in order: clear the
targets a pass creates, bind its framebuffer, apply its declared `PassState`, and call
its `execute(PassContext)` (`engine.gpu.pass_context`). The context binds each sampled
input to the unit the compiler assigned and sets the matching sampler uniform `t_<name>` — shaders never
choose units, and passes toggle no GL state themselves (a pass drawing into tiles of its
target sets them with `ctx.viewport`).
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import nullcontext
from typing import TYPE_CHECKING, Any

import moderngl
import numpy as np

from engine.access import checking
from engine.gpu.draw_stats import COUNTER, note_state
from engine.gpu.pass_context import PassContext, sampler_uniform
from engine.gpu.resources import FORMATS, Buffer, FrameGraphError, PassState, Read

if TYPE_CHECKING:
    from engine.frame_data import FrameData
    from engine.gpu.framegraph import CompiledGraph, FrameGraph, PassDecl
    from engine.gpu.timers import PassTimer
    from engine.profiler import Profiler

__all__ = ["GraphRuntime", "PassContext", "sampler_uniform", "apply_state"]


def apply_state(gl: moderngl.Context, fbo: Any, state: PassState, size: tuple[int, int]) -> None:
    """Set depth test/write, culling, blending, wireframe and viewport for one pass."""
    flags = 0
    if state.depth_test:
        flags |= moderngl.DEPTH_TEST
    if state.cull != "none":
        flags |= moderngl.CULL_FACE
        gl.cull_face = state.cull
    if state.blend != "none":
        flags |= moderngl.BLEND
        gl.blend_equation = moderngl.FUNC_ADD, moderngl.FUNC_ADD  # colour, alpha
        gl.blend_func = {
            "additive": (moderngl.ONE, moderngl.ONE),
            "alpha": (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA),
            "premultiplied": (moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA),
        }[state.blend]
    gl.enable_only(flags)
    gl.wireframe = state.wireframe
    if fbo is not None:
        fbo.depth_mask = state.depth_write
        fbo.viewport = state.viewport or (0, 0, *size)


class GraphRuntime:
    """GPU textures, buffers and framebuffers for a compiled graph, and its execution."""

    def __init__(self, gl: moderngl.Context, graph: FrameGraph, compiled: CompiledGraph) -> None:
        self.gl = gl
        self.graph = graph
        self.compiled = compiled
        self.textures: list[Any] = []
        self.buffers: dict[str, Any] = {}
        self.defaults: dict[tuple[str, str], Any] = {}
        self.fbos: dict[str, Any] = {}
        self.clear_fbos: dict[str, list[tuple[Any, Any]]] = {}
        self._bound: tuple[Any, PassState | None] = (None, None)  # the last pass's fbo, state
        self._allocate()

    def _allocate(self) -> None:
        """Create the physical textures, buffers, defaults and per-pass framebuffers."""
        self.release()
        for phys in self.compiled.physical:
            fmt = FORMATS[phys.format]
            if fmt.depth and phys.shape != "texture":
                raise FrameGraphError(
                    f"{', '.join(phys.resources)}: moderngl has no depth texture arrays or "
                    "cubemaps; declare the layers as r32f (written from the fragment depth) "
                    "or use one depth atlas with a viewport per layer",
                    passes=[c for n in phys.resources
                            if (c := self.compiled.resources[n.split("#")[0]].creator)])
            tex: moderngl.Texture | moderngl.TextureArray | moderngl.TextureCube
            if phys.shape == "array":
                size3 = (*phys.size, phys.layers)
                tex = self.gl.texture_array(size3, fmt.components, dtype=fmt.dtype)
            elif phys.shape == "cube":
                tex = self.gl.texture_cube(phys.size, fmt.components, dtype=fmt.dtype)
            elif fmt.depth:
                tex = self.gl.depth_texture(phys.size)
            else:
                tex = self.gl.texture(phys.size, fmt.components, dtype=fmt.dtype)
            if fmt.depth and hasattr(tex, "compare_func"):
                tex.compare_func = ""  # sampled as plain depth values, not shadow compares
            if phys.mips > 1:
                tex.build_mipmaps(0, phys.mips - 1)
            nearest = phys.filter == "nearest" or fmt.depth
            f = moderngl.NEAREST if nearest else moderngl.LINEAR
            tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR if phys.mips > 1 else f, f)
            if not isinstance(tex, moderngl.TextureCube):  # a cube has no wrap modes
                tex.repeat_x = tex.repeat_y = False
            self.textures.append(tex)
        for name, r in self.compiled.resources.items():
            if isinstance(r.target, Buffer):
                self.buffers[name] = self.gl.buffer(reserve=r.target.size_bytes())
        for p in self.compiled.passes:
            for name, read in self.compiled.io[p.name].missing.items():
                self.defaults[(p.name, name)] = self._default_texture(read)
            self.fbos[p.name], self.clear_fbos[p.name] = self._framebuffers(p)

    def _default_texture(self, read: Read) -> Any:
        """A 1x1 texture holding an optional input's default value."""
        if isinstance(read.default, float | int):
            tex = self.gl.depth_texture((1, 1), np.array([read.default], np.float32).tobytes())
            tex.compare_func = ""
        else:
            tex = self.gl.texture((1, 1), 4, np.array(read.default, np.float32).tobytes(),
                                  dtype="f4")
        return tex

    def _framebuffers(self, p: PassDecl) -> tuple[Any, list[tuple[Any, Any]]]:
        """The pass's framebuffer over the plain textures it writes, and clear framebuffers."""
        res = self.compiled.resources
        names = [n for n in p.written() if res[n].shape == "texture"]  # a mip chain: level 0
        if not names:
            return None, []
        textures = [self.texture(n, p.name, written=True) for n in names]
        colour = [t for n, t in zip(names, textures, strict=True) if not FORMATS[res[n].format].depth]
        depth = [t for n, t in zip(names, textures, strict=True) if FORMATS[res[n].format].depth]
        fbo = self.gl.framebuffer(color_attachments=colour, depth_attachment=depth[0] if depth else None)
        clears = []
        for t in p.creates:
            if isinstance(t, Buffer) or t.clear is None or t.kind != "texture":
                continue
            tex = self.texture(t.name, p.name, written=True)
            if FORMATS[t.format].depth:
                cf = self.gl.framebuffer(color_attachments=(), depth_attachment=tex)
            else:
                cf = self.gl.framebuffer(color_attachments=[tex])
            clears.append((cf, t.clear))
        return fbo, clears

    def texture(self, name: str, pass_name: str | None = None, written: bool = False) -> Any:
        """The texture for resource `name`: as pass `pass_name` reads (or writes) it; without
        a pass, its last version."""
        res = self.compiled.resources.get(name)
        if pass_name is not None and (pass_name, name) in self.defaults:
            return self.defaults[(pass_name, name)]
        if res is None:
            raise FrameGraphError(f"no resource named {name!r} in the compiled graph")
        if res.kind == "imported":
            tex = self.graph.imports[name].texture
            tex = tex() if callable(tex) else tex
            if tex is None:
                raise FrameGraphError(f"imported resource {name!r} has nothing attached")
            return tex
        phys = res.physical
        if pass_name is not None:
            io = self.compiled.io[pass_name]
            table = io.write_physical if written or name not in io.read_physical \
                else io.read_physical
            phys = table.get(name, phys)
        else:
            phys = self._last_physical(name)
        return self.textures[phys]

    def _last_physical(self, name: str) -> int:
        """The texture holding the last version of `name`."""
        for p in reversed(self.compiled.passes):
            io = self.compiled.io[p.name]
            if name in io.write_physical:
                return io.write_physical[name]
        return self.compiled.resources[name].physical

    def buffer(self, name: str) -> Any:
        """The GPU buffer for buffer resource `name` (made by the graph, or imported)."""
        if name in self.buffers:
            return self.buffers[name]
        imp = self.graph.imports.get(name)
        if imp is None or imp.kind != "buffer":
            raise FrameGraphError(f"no buffer named {name!r} in the compiled graph")
        buf = imp.texture() if callable(imp.texture) else imp.texture
        if buf is None:
            raise FrameGraphError(f"imported buffer {name!r} has nothing attached")
        return buf

    def execute(self, frame: FrameData | None = None, profiler: Profiler | None = None,
                timer: PassTimer | None = None,
                on_error: Callable[[PassDecl, Exception], None] | None = None) -> None:
        """Run every pass once, in compiled order.

        A pass that belongs to a mod and raises is handed to `on_error` and the
        frame goes on; engine passes raise as usual.
        """
        counting = profiler is not None and profiler.enabled
        self._bound = (None, None)  # what the frame before left bound is not known here
        COUNTER.enabled = counting  # the draw entry points count only for a profiled frame
        try:
            self._execute(frame, profiler, timer, on_error, counting)
        finally:
            COUNTER.enabled = False

    def _execute(self, frame: FrameData | None, profiler: Profiler | None,
                 timer: PassTimer | None,
                 on_error: Callable[[PassDecl, Exception], None] | None, counting: bool) -> None:
        for p in self.compiled.passes:
            if timer:
                timer.begin(p.name)
            before = COUNTER.totals.copy() if counting else None
            span = profiler.span("pass", p.name) if profiler else nullcontext()
            with span, checking(f"pass {p.name!r}"):
                if p.owner is not None and on_error is not None:
                    try:
                        self._run_pass(p, frame)
                    except Exception as exc:  # a broken mod must not take the frame down
                        on_error(p, exc)
                else:
                    self._run_pass(p, frame)
            if profiler is not None and before is not None:
                profiler.count(p.name, COUNTER.totals.minus(before))
            if timer:
                timer.end(p.name)

    def _run_pass(self, p: PassDecl, frame: FrameData | None) -> None:
        """Clear what the pass creates, bind its framebuffer, apply its state, execute it."""
        for cf, value in self.clear_fbos[p.name]:
            if isinstance(value, tuple):
                cf.clear(*value)
            else:
                cf.clear(depth=float(value))
        fbo = self.fbos[p.name]
        size = self.compiled.output_size
        written = p.written()
        if written:
            size = self.compiled.resources[written[0]].size
        apply_state(self.gl, fbo, p.state, size)
        # counted as the driver sees it: a framebuffer bind and a new fixed-function state
        # where they differ from the previous pass's (the first pass of a frame changes both)
        last_fbo, last_state = self._bound
        note_state(int(fbo is not None and fbo is not last_fbo) + int(p.state != last_state))
        self._bound = (fbo, p.state)
        if fbo is not None:
            fbo.use()  # applies the framebuffer's depth mask and viewport set above
        p.execute(PassContext(self.gl, p, fbo, size, self.compiled.units[p.name], self, frame))

    def read_output(self) -> Any:
        """The output texture's pixels as an (h, w, 4) uint8 array, top row first."""
        tex = self.texture(self.compiled.output)
        data = np.frombuffer(tex.read(), dtype=np.uint8 if tex.dtype == "f1" else np.float32)
        img = data.reshape(tex.height, tex.width, tex.components)[::-1]
        return img

    def release(self) -> None:
        """Free this runtime's textures, buffers and framebuffers."""
        for fbo in self.fbos.values():
            if fbo is not None:
                fbo.release()
        for clears in self.clear_fbos.values():
            for cf, _ in clears:
                cf.release()
        for obj in [*self.textures, *self.buffers.values(), *self.defaults.values()]:
            obj.release()
        self.textures, self.fbos, self.clear_fbos = [], {}, {}
        self.buffers, self.defaults = {}, {}
