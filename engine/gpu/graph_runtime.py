"""Running a compiled frame graph on a moderngl context.

`GraphRuntime` allocates one texture per physical slot and one framebuffer per
pass (again on resize), then executes the passes in order: clear the targets a
pass creates, bind its framebuffer, and call its `execute(PassContext)`. The
context binds each sampled input to the unit the compiler assigned and sets
the matching sampler uniform `t_<name>` — shaders never choose units.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from engine.gpu.resources import FORMATS, FrameGraphError

if TYPE_CHECKING:
    from engine.gpu.framegraph import CompiledGraph, FrameGraph, PassDecl
    from engine.gpu.timers import PassTimer
    from engine.profiler import Profiler

__all__ = ["GraphRuntime", "PassContext", "sampler_uniform"]


def sampler_uniform(resource: str) -> str:
    """The sampler uniform name a shader uses for `resource` ('gbuffer.albedo' -> 't_gbuffer_albedo')."""
    return "t_" + resource.replace(".", "_").replace("-", "_")


@dataclass
class PassContext:
    """What a pass's execute callback gets: GL context, its framebuffer, units, frame data."""

    gl: Any
    pass_decl: PassDecl
    fbo: Any
    size: tuple[int, int]
    units: dict[str, int]
    runtime: GraphRuntime
    frame: Any = None

    def texture(self, name: str) -> Any:
        """The texture behind resource `name` this frame."""
        return self.runtime.texture(name)

    def bind(self, program: Any, aliases: dict[str, str] | None = None) -> None:
        """Bind every sampled input to its unit and set the program's sampler uniforms.

        Input `name` is sampled as `t_<name>`, or under `aliases[name]` (a post
        effect sees its input as `t_source`). Raises FrameGraphError when the
        program samples a `t_*` texture the pass did not declare.
        """
        aliases = aliases or {}
        declared = set()
        for name, unit in self.units.items():
            self.runtime.texture(name).use(location=unit)
            uniform = aliases.get(name, sampler_uniform(name))
            declared.add(uniform)
            if program.get(uniform, None) is not None:
                program[uniform].value = unit
        for key in program:
            if key.startswith("t_") and key not in declared:
                raise FrameGraphError(
                    f"pass {self.pass_decl.name!r}: shader samples {key!r} but the pass does not "
                    "declare that input")


class GraphRuntime:
    """GPU textures and framebuffers for a compiled graph, and its execution."""

    def __init__(self, gl: Any, graph: FrameGraph, compiled: CompiledGraph) -> None:
        self.gl = gl
        self.graph = graph
        self.compiled = compiled
        self.textures: list[Any] = []
        self.fbos: dict[str, Any] = {}
        self.clear_fbos: dict[str, list[tuple[Any, Any]]] = {}
        self._allocate()

    def _allocate(self) -> None:
        """Create the physical textures and per-pass framebuffers."""
        self.release()
        for phys in self.compiled.physical:
            fmt = FORMATS[phys.format]
            if fmt.depth:
                tex = self.gl.depth_texture(phys.size)
                tex.compare_func = ""  # sampled as plain depth values, not shadow compares
            else:
                tex = self.gl.texture(phys.size, fmt.components, dtype=fmt.dtype)
            nearest = phys.filter == "nearest" or fmt.depth
            import moderngl

            f = moderngl.NEAREST if nearest else moderngl.LINEAR
            tex.filter = (f, f)
            tex.repeat_x = tex.repeat_y = False
            self.textures.append(tex)
        for p in self.compiled.passes:
            self.fbos[p.name], self.clear_fbos[p.name] = self._framebuffers(p)

    def _framebuffers(self, p: PassDecl) -> tuple[Any, list[tuple[Any, Any]]]:
        """The pass's framebuffer over all it writes, and one per created target to clear."""
        names = [t.name for t in p.creates] + list(p.modifies)
        if not names:
            return None, []
        colour = [self.texture(n) for n in names if not FORMATS[self.compiled.resources[n].format].depth]
        depth = [self.texture(n) for n in names if FORMATS[self.compiled.resources[n].format].depth]
        fbo = self.gl.framebuffer(color_attachments=colour, depth_attachment=depth[0] if depth else None)
        clears = []
        for t in p.creates:
            if t.clear is None:
                continue
            tex = self.texture(t.name)
            if FORMATS[t.format].depth:
                cf = self.gl.framebuffer(color_attachments=(), depth_attachment=tex)
            else:
                cf = self.gl.framebuffer(color_attachments=[tex])
            clears.append((cf, t.clear))
        return fbo, clears

    def texture(self, name: str) -> Any:
        """The texture for resource `name` (its physical slot, or the imported texture)."""
        res = self.compiled.resources.get(name)
        if res is None:
            raise FrameGraphError(f"no resource named {name!r} in the compiled graph")
        if res.kind == "imported":
            tex = self.graph.imports[name].texture
            tex = tex() if callable(tex) else tex
            if tex is None:
                raise FrameGraphError(f"imported texture {name!r} has no texture attached")
            return tex
        return self.textures[res.physical]

    def execute(self, frame: Any = None, profiler: Profiler | None = None,
                timer: PassTimer | None = None,
                on_error: Callable[[PassDecl, Exception], None] | None = None) -> None:
        """Run every pass once, in compiled order.

        A pass that belongs to a mod and raises is handed to `on_error` and the
        frame goes on; engine passes raise as usual.
        """
        for p in self.compiled.passes:
            if timer:
                timer.begin(p.name)
            span = profiler.span("pass", p.name) if profiler else nullcontext()
            with span:
                if p.owner is not None and on_error is not None:
                    try:
                        self._run_pass(p, frame)
                    except Exception as exc:  # a broken mod must not take the frame down
                        on_error(p, exc)
                else:
                    self._run_pass(p, frame)
            if timer:
                timer.end(p.name)

    def _run_pass(self, p: PassDecl, frame: Any) -> None:
        """Clear what the pass creates, bind its framebuffer and call its execute."""
        for cf, value in self.clear_fbos[p.name]:
            if isinstance(value, tuple):
                cf.clear(*value)
            else:
                cf.clear(depth=float(value))
        fbo = self.fbos[p.name]
        size = self.compiled.output_size
        if fbo is not None:
            first = p.creates[0].name if p.creates else p.modifies[0]
            size = self.compiled.resources[first].size
            fbo.use()
            fbo.viewport = (0, 0, *size)
        p.execute(PassContext(self.gl, p, fbo, size, self.compiled.units[p.name], self, frame))

    def read_output(self) -> Any:
        """The output texture's pixels as an (h, w, 4) uint8 array, top row first."""
        import numpy as np

        tex = self.texture(self.compiled.output)
        data = np.frombuffer(tex.read(), dtype=np.uint8 if tex.dtype == "f1" else np.float32)
        img = data.reshape(tex.height, tex.width, tex.components)[::-1]
        return img

    def release(self) -> None:
        """Free this runtime's textures and framebuffers."""
        for fbo in self.fbos.values():
            if fbo is not None:
                fbo.release()
        for clears in self.clear_fbos.values():
            for cf, _ in clears:
                cf.release()
        for tex in self.textures:
            tex.release()
        self.textures, self.fbos, self.clear_fbos = [], {}, {}
