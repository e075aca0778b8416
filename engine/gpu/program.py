"""Programs built from shader files that rebuild themselves, vertex arrays included.

`ReloadableProgram` is what `load_program` returns. It keeps its build arguments and
answers like a moderngl Program where the engine uses one (`prog["u_x"]`, `prog.get`,
iteration, `in`, `ctx.bind(prog)`, `frame.apply(prog)`); `prog.program` is the moderngl
program of the moment. Its vertex arrays are made through it (`prog.vertex_array(...)`):
each is a `ProgramVertexArray` that remembers its content and index buffer, so `reload`
builds it again on the new program and the handle a system holds keeps drawing.

It announces itself to engine.hot_reload (`built`), which calls `reload` when one of its
`files` changes. A reload keeps the values of the uniforms (`keep_uniforms`); a
ShaderError leaves the current program and its arrays as they were.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import moderngl

from engine.gpu.draw_stats import note_draw
from engine.gpu.shaders import build_program
from engine.hot_reload import built

__all__ = ["ReloadableProgram", "ProgramVertexArray", "keep_uniforms", "load_program"]


Kept = dict[str, tuple[Any, int, Any]]  # uniform name -> (its class, dimension, value)


def keep_uniforms(old: Any, new: Any, kept: Kept | None = None) -> Kept:
    """Give program `new` the values of the uniforms of `old` (and those remembered in `kept`
    from earlier versions) that it has with the same name, kind and dimension; return the
    values remembered now. A value set once (a constant) so survives a version of the
    shader that did not read it."""
    kept = dict(kept or {})
    for name in old:
        member = old[name]
        if hasattr(member, "value"):
            kept[name] = (type(member), getattr(member, "dimension", 0), member.value)
    for name, (kind, dimension, value) in kept.items():
        now = new.get(name, None)
        if type(now) is kind and getattr(now, "dimension", 0) == dimension:
            try:
                now.value = value
            except Exception:  # another type or array size under the same name
                pass
    return kept


def _released(obj: Any) -> bool:
    """Whether a moderngl object was released."""
    return isinstance(getattr(obj, "mglo", None), moderngl.InvalidObject)


class ProgramVertexArray:
    """A vertex array of a `ReloadableProgram`: it follows the program across reloads."""

    def __init__(self, program: ReloadableProgram, content: Sequence[tuple[Any, ...]],
                 index_buffer: moderngl.Buffer | None, index_element_size: int,
                 mode: int | None) -> None:
        self.owner = program
        self.content = list(content)
        self.index_buffer = index_buffer
        self.index_element_size = index_element_size
        self.mode = mode
        self.vao = self.make(program.program)

    def make(self, program: moderngl.Program, skip_errors: bool = False) -> moderngl.VertexArray:
        """This array's content as a moderngl vertex array of `program`."""
        return self.owner.gl.vertex_array(program, self.content, index_buffer=self.index_buffer,
                                          index_element_size=self.index_element_size,
                                          skip_errors=skip_errors, mode=self.mode)

    @property
    def stale(self) -> bool:
        """Whether a buffer it reads was released (its owner replaces it before drawing)."""
        return any(_released(c[0]) for c in self.content) or \
            (self.index_buffer is not None and _released(self.index_buffer))

    def render(self, mode: int | None = None, vertices: int = -1, first: int = 0,
               instances: int = -1) -> None:
        """Draw with the current program (moderngl's `VertexArray.render`), counted for the
        profiler (engine.gpu.draw_stats)."""
        self.vao.render(mode, vertices=vertices, first=first, instances=instances)
        note_draw(self.vao, mode, vertices, instances)

    def release(self) -> None:
        """Free the vertex array; the program forgets it."""
        self.vao.release()
        if self in self.owner.arrays:
            self.owner.arrays.remove(self)


class ReloadableProgram:
    """A program from shader files (under `root`, else `shaders/`) that can build itself again."""

    def __init__(self, gl: moderngl.Context, vertex: str, fragment: str,
                 defines: dict[str, object] | None = None, geometry: str | None = None,
                 root: Path | None = None) -> None:
        self.gl = gl
        self.label = fragment  # how hot reload names it
        self._source = (vertex, fragment, defines, geometry, root)
        self.program, self.files = self._build()
        self.arrays: list[ProgramVertexArray] = []
        self._kept: Kept = {}
        built(self)

    def _build(self) -> tuple[Any, list[Path]]:
        return build_program(self.gl, *self._source)

    def __getitem__(self, name: str) -> Any:
        return self.program[name]

    def __setitem__(self, name: str, value: Any) -> None:
        self.program[name] = value

    def get(self, name: str, default: Any = None) -> Any:
        """The member `name` (a uniform, block or attribute), else `default`."""
        return self.program.get(name, default)

    def __iter__(self) -> Iterator[str]:
        return iter(self.program)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self.program.get(name, None) is not None

    def vertex_array(self, content: Sequence[tuple[Any, ...]],
                     index_buffer: moderngl.Buffer | None = None, index_element_size: int = 4,
                     mode: int | None = None) -> ProgramVertexArray:
        """A vertex array of this program over `content` ((buffer, format, *attributes), as
        for moderngl's `vertex_array`), rebuilt on every reload until released."""
        array = ProgramVertexArray(self, content, index_buffer, index_element_size, mode)
        self.arrays.append(array)
        return array

    def reload(self) -> None:
        """Compile the files again and swap the new program in, with the uniform values kept
        (`keep_uniforms`) and every live vertex array rebuilt on it; a ShaderError (or a
        vertex array that cannot be built) leaves everything as it was."""
        program, files = self._build()
        kept = keep_uniforms(self.program, program, self._kept)
        live = [a for a in self.arrays if not a.stale]
        made: list[moderngl.VertexArray] = []
        try:
            for array in live:  # an attribute the new shader no longer reads is left out
                made.append(array.make(program, skip_errors=True))
        except Exception:
            for vao in made:
                vao.release()
            program.release()
            raise
        for array in self.arrays:
            array.vao.release()
        for array, vao in zip(live, made, strict=True):
            array.vao = vao
        self.arrays = live
        self.program.release()
        self.program, self.files, self._kept = program, files, kept

    def rebuild(self, defines: dict[str, object] | None) -> None:
        """Compile again with other #defines (a setting that changes the shader's code), the
        uniforms and vertex arrays kept as by `reload`; on failure nothing changes."""
        old = self._source
        self._source = (old[0], old[1], defines, old[3], old[4])
        try:
            self.reload()
        except Exception:
            self._source = old
            raise

    def release(self) -> None:
        """Free the program and the vertex arrays made through it."""
        for array in self.arrays:
            array.vao.release()
        self.arrays = []
        self.program.release()


def load_program(gl: moderngl.Context, vertex: str, fragment: str, defines: dict[str, object] | None = None,
                 geometry: str | None = None, root: Path | None = None) -> ReloadableProgram:
    """Compile and link a program from shader files (found under `root`, else `shaders/`);
    errors name the original file and line. It rebuilds itself, and the vertex arrays made
    through it, when hot reload sees one of its files change (`ReloadableProgram`)."""
    return ReloadableProgram(gl, vertex, fragment, defines, geometry, root)
