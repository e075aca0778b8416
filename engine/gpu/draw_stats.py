"""What a frame submits: draw calls, instances, triangles, state changes, program and texture binds.

The engine reaches the driver through few entry points, and each reports here:

- `ProgramVertexArray.render` (every program made with `load_program`), `FullscreenProgram.draw`
  and the ImGui renderer report their draws (`note_draw`): one draw call, its instances, its
  triangles (from the primitive mode and the vertex or index count), and a program bind when
  the program differs from the previous draw's;
- `PassContext.bind` and the few systems that bind a texture of their own report texture
  binds (`note_textures`);
- the frame graph reports a state change (`note_state`) for each framebuffer bind and each
  pass whose depth, cull, blend or wireframe state differs from the pass before.

The counts only grow (`COUNTER.totals`) while `COUNTER.enabled`, which the graph sets for
the frames it executes with the profiler on: it takes the difference around each pass for
the profiler. Otherwise nobody reads them, and the entry points return at once. A mod that makes
its own moderngl vertex arrays (not through `load_program`) draws uncounted.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields

import moderngl

__all__ = ["DrawCounts", "DrawCounter", "COUNTER", "COUNTS", "note_draw", "note_textures",
           "note_state", "triangles"]


@dataclass(slots=True)
class DrawCounts:
    """Counts of submitted work; one per pass and frame in a profile."""

    draws: int = 0
    instances: int = 0
    triangles: int = 0
    state_changes: int = 0
    program_binds: int = 0
    texture_binds: int = 0

    def minus(self, earlier: DrawCounts) -> DrawCounts:
        """What was counted since `earlier` (a copy of the totals)."""
        return DrawCounts(*(a - b for a, b in zip(astuple(self), astuple(earlier), strict=True)))

    def add(self, other: DrawCounts) -> None:
        """Add `other`'s counts to these."""
        for key in COUNTS:
            setattr(self, key, getattr(self, key) + getattr(other, key))

    def copy(self) -> DrawCounts:
        """A snapshot of these counts."""
        return DrawCounts(*astuple(self))

    def as_dict(self) -> dict[str, int]:
        """The counts by name, in `COUNTS` order."""
        return dict(zip(COUNTS, astuple(self), strict=True))


COUNTS = tuple(f.name for f in fields(DrawCounts))

_PER_PRIMITIVE = {moderngl.TRIANGLES: 3, moderngl.TRIANGLES_ADJACENCY: 6}
_STRIPS = {moderngl.TRIANGLE_STRIP: 2, moderngl.TRIANGLE_FAN: 2,
           moderngl.TRIANGLE_STRIP_ADJACENCY: 4}


def triangles(mode: int, vertices: int) -> int:
    """Triangles drawn by `vertices` vertices (or indices) in primitive `mode`; 0 for points
    and lines (and for patches, whose count the tessellator decides)."""
    if mode in _PER_PRIMITIVE:
        return vertices // _PER_PRIMITIVE[mode]
    if mode == moderngl.TRIANGLE_STRIP_ADJACENCY:
        return max(0, vertices // 2 - 2)
    if mode in _STRIPS:
        return max(0, vertices - _STRIPS[mode])
    return 0


class DrawCounter:
    """Running totals of what was submitted (see the module docstring)."""

    def __init__(self) -> None:
        self.totals = DrawCounts()
        self.enabled = False  # count only while someone reads the counts (the profiler)
        self._program: int | None = None

    def draw(self, program: int, mode: int, vertices: int, instances: int) -> None:
        """One draw call of program `program` (its GL name)."""
        t = self.totals
        n = max(1, instances)
        t.draws += 1
        t.instances += n
        t.triangles += triangles(mode, vertices) * n
        if program != self._program:
            t.program_binds += 1
            self._program = program


COUNTER = DrawCounter()  # one process draws through one context at a time


def note_draw(vao: moderngl.VertexArray, mode: int | None = None, vertices: int = -1,
              instances: int = -1) -> None:
    """Count a `vao.render(mode, vertices=..., instances=...)` call (before or after making it)."""
    if not COUNTER.enabled:
        return
    COUNTER.draw(vao.program.glo, vao.mode if mode is None else mode,
                 vao.vertices if vertices < 0 else vertices, instances)


def note_textures(n: int = 1) -> None:
    """Count `n` texture binds."""
    if COUNTER.enabled:
        COUNTER.totals.texture_binds += n


def note_state(n: int = 1) -> None:
    """Count `n` changes of pipeline state (a framebuffer bind, a pass's fixed-function state)."""
    if COUNTER.enabled:
        COUNTER.totals.state_changes += n
