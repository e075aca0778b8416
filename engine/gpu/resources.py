"""Declarations of frame-graph resources: formats, sizes, targets and reads."""

from __future__ import annotations

from dataclasses import dataclass

from engine.errors import TerraError

__all__ = [
    "FORMATS", "Format", "Relative", "Target", "Read", "FrameGraphError", "resolve_size",
]


class FrameGraphError(TerraError):
    """A frame graph cannot compile; the message names the pass and the resource."""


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


@dataclass(frozen=True, slots=True)
class Relative:
    """A size relative to the graph's output size (0.5 = half resolution)."""

    scale: float = 1.0


def resolve_size(size: Relative | tuple[int, int], output: tuple[int, int]) -> tuple[int, int]:
    """Turn a declared size into pixels for an output of `output` pixels."""
    if isinstance(size, Relative):
        return (max(1, round(output[0] * size.scale)), max(1, round(output[1] * size.scale)))
    return (int(size[0]), int(size[1]))


@dataclass(frozen=True, slots=True)
class Target:
    """A render target a pass creates: name, format, size, clear value, filtering.

    `persistent` targets keep their content across frames and are never aliased.
    `clear=None` leaves the content undefined (the pass overwrites every texel).
    """

    name: str
    format: str
    size: Relative | tuple[int, int] = Relative(1.0)
    clear: tuple[float, float, float, float] | float | None = (0.0, 0.0, 0.0, 0.0)
    filter: str = "linear"
    persistent: bool = False

    def __post_init__(self) -> None:
        if self.format not in FORMATS:
            raise FrameGraphError(
                f"target {self.name!r}: unknown format {self.format!r} "
                f"(known: {', '.join(FORMATS)})"
            )


@dataclass(frozen=True, slots=True)
class Read:
    """A sampled input of a pass; `format`, when given, must match the producer's."""

    name: str
    format: str | None = None
