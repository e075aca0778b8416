"""Declarations of frame-graph resources and passes: stages, formats, sizes, targets, reads,
writes, buffers and render state.

A pass names what it samples (`Read`), what it creates (`Target`, `Buffer`) and what it
draws onto (`Write`, or a bare name). Drawing onto a resource makes its next *version*
(`hdr` -> `hdr#2`); a reader gets the version current at its place in the frame.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from engine.errors import TerraError

__all__ = [
    "FORMATS", "Format", "Stage", "Relative", "OUTPUT", "scene_size", "Target", "Buffer", "Read",
    "Write", "PassState",
    "FrameGraphError", "Size", "BLENDS", "CULLS", "FULLSCREEN", "OPAQUE", "version_label",
    "TextureHandle", "BufferHandle", "Handle", "resource_name",
    "Slot", "TranslucentSlot", "HdrSlot", "LdrSlot", "UiSlot",
]


class FrameGraphError(TerraError):
    """A frame graph cannot compile or run; the message names the pass and the resource.

    `passes` holds the passes at fault, the one whose declaration asks for what cannot be
    given first, and `resource` the resource involved: the app tells from them which mod
    broke the graph, never from the message.
    """

    def __init__(self, message: str, *, passes: Sequence[str] = (),
                 resource: str | None = None) -> None:
        super().__init__(message)
        self.passes = tuple(passes)
        self.resource = resource


class Stage(enum.IntEnum):
    """Where a pass runs in the frame; stages run in this order, passes inside a stage by
    their slot and the data they share (see `Slot`), never by declaration order.

    * SHADOW: depth from the lights (shadow maps, cascades)
    * GEOMETRY: the G-buffer (terrain, plants, impostors, still water surfaces)
    * LIGHT_INPUTS: what lighting samples besides the G-buffer (SSAO, sky LUTs, environment)
    * LIGHTING: the lit HDR image (sun, moon, sky, aerial perspective)
    * TRANSLUCENT: drawn over the lit image (SPH fluid: depth, thickness, filter, composite)
    * HDR_POST: effects on the HDR image (god rays, bloom, mods' effects)
    * TONEMAP: exposure and tone mapping to the LDR image `ldr`
    * LDR_POST: effects on the LDR image
    * UI: overlays (buffer view, menu, HUD)
    * PRESENT: showing the output (window blit)
    """

    SHADOW = 0
    GEOMETRY = 1
    LIGHT_INPUTS = 2
    LIGHTING = 3
    TRANSLUCENT = 4
    HDR_POST = 5
    TONEMAP = 6
    LDR_POST = 7
    UI = 8
    PRESENT = 9


class Slot(enum.IntEnum):
    """A pass's place inside its stage; the base of the per-stage slot enums.

    Passes of different features that touch one resource of their stage (one of them
    writing it) run in the order of (slot, priority, feature); two features in one slot at
    one priority run in the order of their names, so any set of effects composes without
    naming each other (Unreal's blendable location + priority, URP's pass event + offset).
    Passes of one feature are ordered by their data and their own `after`/`before`.
    """

    DEFAULT = 0


class TranslucentSlot(enum.IntEnum):
    """Slots of TRANSLUCENT: far surfaces first, particle fluids last."""

    SEA = 100  # the open sea, under everything else
    SURFACE = 200  # lakes' and rivers' surfaces
    FLUID = 300  # screen-space particle fluids, composited over the surfaces


class HdrSlot(enum.IntEnum):
    """Slots of HDR_POST, in the order light travels through a camera."""

    LIGHT = 100  # adds light to the scene (god rays)
    BLOOM = 200  # spreads bright light (bloom)
    DISTORT = 300  # moves pixels (heat haze, refraction)
    LENS = 400  # the lens: vignette, sharpening
    FILM = 500  # the sensor: film grain, noise


class LdrSlot(enum.IntEnum):
    """Slots of LDR_POST."""

    GRADE = 100  # colour grading (LUTs, curves)
    FILTER = 200  # filters on the graded image (anti-aliasing, dithering)


class UiSlot(enum.IntEnum):
    """Slots of UI: what replaces the picture first, then what is drawn over it."""

    VIEW = 100  # views that replace the picture (the buffer view)
    WINDOWS = 200  # windows over it (the graphics menu)
    HUD = 300  # the HUD, over everything


@dataclass(frozen=True, slots=True)
class TextureHandle:
    """A typed reference to a texture resource of the graph (a target, an imported texture).

    Passes declare what they sample and draw onto with handles (`reads=(HDR,)`), and pass
    contexts take them (`ctx.texture(HDR)`); the name is what `terra graph`, `--view` and
    the menu show.
    """

    name: str


@dataclass(frozen=True, slots=True)
class BufferHandle:
    """A typed reference to a GPU buffer resource of the graph."""

    name: str


Handle = TextureHandle | BufferHandle


def resource_name(ref: str | TextureHandle | BufferHandle) -> str:
    """The resource name behind a handle (or a name)."""
    return ref if isinstance(ref, str) else ref.name


@dataclass(frozen=True, slots=True)
class Format:
    """A texture format: channel count, moderngl dtype, bytes per texel, depth or colour."""

    components: int
    dtype: str
    bytes_per_texel: int
    depth: bool = False


FORMATS: dict[str, Format] = {
    "r8": Format(1, "f1", 1),
    "rg8": Format(2, "f1", 2),
    "rgba8": Format(4, "f1", 4),
    "r16f": Format(1, "f2", 2),
    "rg16f": Format(2, "f2", 4),
    "rgba16f": Format(4, "f2", 8),
    "r32f": Format(1, "f4", 4),
    "rg32f": Format(2, "f4", 8),
    "rgba32f": Format(4, "f4", 16),
    "depth24": Format(1, "f4", 4, depth=True),
}


OUTPUT = "@output"  # Relative(..., of=OUTPUT): the graph's output itself, not the scene


@dataclass(frozen=True, slots=True)
class Relative:
    """A size relative to another resource (`of`), or to the scene when `of` is None.

    `Relative(0.5, of="hdr")` is half of hdr's size, whatever hdr's own size rule is. The
    scene is the graph's output scaled by `FrameGraph.render_scale` (`graphics.render_scale`):
    what the scene draws into follows it, while the tone-mapped image and what draws on it
    (the HUD, the menu) take `of=OUTPUT`, the output's own size, so that a scene drawn at
    a lower resolution is scaled up once, by the tone mapping.
    """

    scale: float = 1.0
    of: str | None = None


def scene_size(output: tuple[int, int], render_scale: float) -> tuple[int, int]:
    """The scene's size in pixels for an output of `output` and a render scale."""
    return (max(1, round(output[0] * render_scale)), max(1, round(output[1] * render_scale)))


# absolute (w, h), relative, or a callable returning (w, h) at compile time (a setting)
Size = Relative | tuple[int, int] | Callable[[], tuple[int, int]]

BLENDS = ("none", "additive", "alpha", "premultiplied")
CULLS = ("none", "back", "front")


@dataclass(frozen=True, slots=True)
class PassState:
    """Fixed-function state of a pass, applied by the graph before the pass draws.

    * `depth_test`, `depth_write`: test against / write the pass's depth target
    * `cull`: "none", "back" or "front" faces culled
    * `blend`: "none", "additive" (ONE, ONE), "alpha" (SRC_ALPHA, 1 - SRC_ALPHA) or
      "premultiplied" (ONE, 1 - SRC_ALPHA)
    * `viewport`: (x, y, w, h) in texels, or None for the whole target
    * `wireframe`: draw polygons as lines (debug views)
    """

    depth_test: bool = False
    depth_write: bool = True
    cull: str = "none"
    blend: str = "none"
    viewport: tuple[int, int, int, int] | None = None
    wireframe: bool = False

    def __post_init__(self) -> None:
        if self.blend not in BLENDS:
            raise FrameGraphError(f"unknown blend mode {self.blend!r} (known: {', '.join(BLENDS)})")
        if self.cull not in CULLS:
            raise FrameGraphError(f"unknown cull mode {self.cull!r} (known: {', '.join(CULLS)})")


FULLSCREEN = PassState()  # full-screen triangles: no depth, no culling, no blending
OPAQUE = PassState(depth_test=True)  # opaque geometry into a depth-tested target


@dataclass(frozen=True, slots=True)
class Target:
    """A texture a pass creates: name, format, size, clear value, filtering, shape.

    `persistent` targets keep their content across frames and are never aliased.
    `clear=None` leaves the content undefined (the pass overwrites every texel).
    `layers` > 1 makes a texture array (shadow cascades), `cube` a cubemap (environment),
    `mips` > 1 a mip chain of that many levels (a bloom pyramid).
    """

    name: str
    format: str
    size: Size = Relative(1.0)
    clear: tuple[float, float, float, float] | float | None = (0.0, 0.0, 0.0, 0.0)
    filter: str = "linear"
    persistent: bool = False
    layers: int = 1
    cube: bool = False
    mips: int = 1

    def __post_init__(self) -> None:
        if self.format not in FORMATS:
            raise FrameGraphError(
                f"target {self.name!r}: unknown format {self.format!r} "
                f"(known: {', '.join(FORMATS)})"
            )
        if "#" in self.name:
            raise FrameGraphError(f"target {self.name!r}: '#' is reserved for versions")
        if self.layers < 1 or self.mips < 1 or (self.cube and self.layers != 1):
            raise FrameGraphError(f"target {self.name!r}: layers and mips must be >= 1, and a "
                                  "cubemap has no layers")

    @property
    def kind(self) -> str:
        """'texture', 'array', 'cube' (a mip chain is noted separately)."""
        return "cube" if self.cube else "array" if self.layers > 1 else "texture"

    @property
    def handle(self) -> TextureHandle:
        """The handle other passes read this target through."""
        return TextureHandle(self.name)


@dataclass(frozen=True, slots=True)
class Buffer:
    """A GPU buffer a pass creates (instances, particles): name and size in bytes.

    `nbytes` may be a callable evaluated at compile time. Buffers are written in place:
    each writer still makes the next version, so readers are ordered after it.
    """

    name: str
    nbytes: int | Callable[[], int]
    persistent: bool = True

    def size_bytes(self) -> int:
        """The buffer's size now."""
        n = self.nbytes() if callable(self.nbytes) else self.nbytes
        if not isinstance(n, int) or n <= 0:
            raise FrameGraphError(f"buffer {self.name!r}: size must be a positive int, got {n!r}")
        return n

    @property
    def handle(self) -> BufferHandle:
        """The handle other passes read this buffer through."""
        return BufferHandle(self.name)


@dataclass(frozen=True, slots=True)
class Read:
    """A sampled input of a pass; `format`, when given, must match the producer's.

    An `optional` read of a resource nothing produces (its feature is off) is bound to a
    1x1 texture holding `default` (depth 1.0: nothing in shadow), so the pass runs on.
    """

    name: str
    format: str | None = None
    optional: bool = False
    default: tuple[float, float, float, float] | float = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Write:
    """A resource a pass draws onto, producing its next version.

    `commutative` writers (opaque depth-tested geometry, additive blending) give the same
    result in any order among themselves, so they need no `after`/`before` between them.
    """

    name: str
    commutative: bool = False


def version_label(name: str, version: int) -> str:
    """'hdr' for version 1, 'hdr#2' and so on after it."""
    return name if version <= 1 else f"{name}#{version}"
