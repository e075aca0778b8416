"""What a pass's draw callback gets: its GL context, framebuffer, units, frame data, and
the resources it declared (and nothing else).

Every accessor takes a handle (or the resource's name) and checks it against the pass's
declaration: reaching a resource the pass did not declare raises `FrameGraphError` naming
the pass and the resource, instead of handing out some version of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from engine.gpu.draw_stats import note_textures
from engine.gpu.resources import BufferHandle, FrameGraphError, TextureHandle, resource_name

if TYPE_CHECKING:
    import moderngl

    from engine.frame_data import FrameData
    from engine.gpu.framegraph import PassDecl, ResourceInfo
    from engine.gpu.graph_runtime import GraphRuntime
    from engine.gpu.program import ReloadableProgram

__all__ = ["PassContext", "sampler_uniform"]

TextureRef = TextureHandle | str
BufferRef = BufferHandle | str


def sampler_uniform(resource: str) -> str:
    """The sampler uniform name a shader uses for `resource` ('gbuffer.albedo' -> 't_gbuffer_albedo')."""
    return "t_" + resource.replace(".", "_").replace("-", "_")


@dataclass
class PassContext:
    """A pass's view of the frame: `gl`, its framebuffer `fbo` (None when it draws onto no
    plain texture), the target `size`, the texture `units` of its inputs, the frame's
    `frame` data, and accessors for the resources it declared."""

    gl: moderngl.Context
    pass_decl: PassDecl
    fbo: moderngl.Framebuffer | None
    size: tuple[int, int]
    units: dict[str, int]
    _runtime: GraphRuntime
    frame: FrameData | None = None

    @property
    def name(self) -> str:
        """The pass's name."""
        return self.pass_decl.name

    def require_frame(self) -> FrameData:
        """The frame's data (camera, sun, sky); raises FrameGraphError naming the pass when
        the graph was executed without it."""
        if self.frame is None:
            raise FrameGraphError(f"pass {self.name!r} needs the frame's data, but the graph "
                                  "was executed without a FrameData")
        return self.frame

    def _check(self, ref: TextureRef | BufferRef, *, read: bool = True,
               written: bool = True) -> str:
        """The name behind `ref`, if the pass declared it (as an input or an output)."""
        name = resource_name(ref)
        reads = read and any(r.name == name for r in self.pass_decl.reads)
        writes = written and name in self.pass_decl.written()
        if not (reads or writes):
            what = ("reads or writes" if read and written else "writes" if written else "reads")
            raise FrameGraphError(
                f"pass {self.name!r} uses resource {name!r}, which it does not declare in its "
                f"{what}; declare it there", passes=(self.name,), resource=name)
        return name

    def texture(self, ref: TextureRef) -> moderngl.Texture:
        """The texture behind declared resource `ref` as this pass sees it (the version it
        reads, else the one it writes)."""
        tex: moderngl.Texture = self._runtime.texture(self._check(ref), self.name)
        return tex

    def target(self, ref: TextureRef) -> moderngl.Texture:
        """The texture this pass writes for declared output `ref`."""
        tex: moderngl.Texture = self._runtime.texture(self._check(ref, read=False), self.name,
                                                      written=True)
        return tex

    def buffer(self, ref: BufferRef) -> moderngl.Buffer:
        """The GPU buffer behind declared buffer resource `ref`."""
        buf: moderngl.Buffer = self._runtime.buffer(self._check(ref))
        return buf

    def info(self, ref: TextureRef | BufferRef) -> ResourceInfo | None:
        """The compiled description (format, size, shape) of declared resource `ref`; None
        for an optional input nothing produces this frame."""
        return self._runtime.compiled.resources.get(self._check(ref))

    def build_mips(self, ref: TextureRef) -> None:
        """Fill the mip chain of `ref` (a `Target(mips=N)` this pass wrote) from level 0.

        A pass draws only level 0 of a mip-chained target (its framebuffer attaches whole
        textures); this box-filters the levels below it, e.g. for a log-average (the last
        level) or for blurs at several scales (`textureLod`).
        """
        name = self._check(ref, read=False)
        res = self._runtime.compiled.resources[name]
        self.target(name).build_mipmaps(0, res.mips - 1)

    def has(self, ref: TextureRef | BufferRef) -> bool:
        """False when optional input `ref` has no producer this frame (a default is bound)."""
        name = self._check(ref, written=False)
        return name not in self._runtime.compiled.io[self.name].missing

    def viewport(self, rect: tuple[int, int, int, int] | None) -> None:
        """Draw into `rect` (x, y, w, h) of the pass's framebuffer from now on (None: all of
        it); the graph resets it before the next pass. Tiles of an atlas, split views."""
        if self.fbo is not None:
            self.fbo.viewport = rect or (0, 0, *self.size)

    def bind(self, program: moderngl.Program | ReloadableProgram,
             aliases: dict[str, str] | None = None) -> None:
        """Bind every sampled input to its unit and set the program's sampler uniforms.

        Input `name` is sampled as `t_<name>`, or under `aliases[name]` (a post
        effect sees its input as `t_source`). Raises FrameGraphError when the
        program samples a `t_*` texture the pass did not declare.
        """
        aliases = aliases or {}
        declared = set()
        note_textures(len(self.units))
        for name, unit in self.units.items():
            self.texture(name).use(location=unit)
            uniform = aliases.get(name, sampler_uniform(name))
            declared.add(uniform)
            member: Any = program.get(uniform, None)
            if member is not None:
                member.value = unit
        for key in program:
            if key.startswith("t_") and key not in declared:
                raise FrameGraphError(
                    f"pass {self.name!r}: shader samples {key!r} but the pass does not "
                    "declare that input", passes=(self.name,))
