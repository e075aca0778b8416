"""The frame graph's data: declared passes, imported and compiled resources, the compiled graph.

`engine.gpu.framegraph` declares passes into these and re-exports them;
`engine.gpu.graph_compile` builds a `CompiledGraph` from them.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import moderngl

from engine.gpu.resources import (
    FORMATS,
    FULLSCREEN,
    Buffer,
    FrameGraphError,
    Handle,
    PassState,
    Read,
    Slot,
    Stage,
    Target,
    TextureHandle,
    Write,
)

if TYPE_CHECKING:
    from engine.gpu.pass_context import PassContext

__all__ = ["PassDecl", "Imported", "ResourceInfo", "Physical", "PassIO", "CompiledGraph",
           "texture_bytes"]


@dataclass(slots=True)
class PassDecl:
    """One declared pass: stage, what it samples, creates and draws onto, state, callback."""

    name: str
    execute: Callable[[PassContext], None]
    stage: Stage
    reads: tuple[Read, ...]
    creates: tuple[Target | Buffer, ...]
    writes: tuple[Write, ...]
    after: tuple[str, ...] = ()
    before: tuple[str, ...] = ()
    state: PassState = FULLSCREEN
    enabled: bool = True
    side_effect: bool = False  # kept even when nothing reads its outputs (e.g. present)
    owner: str | None = None  # the mod that declared it
    features: tuple[str, ...] = ()  # settings groups whose `enabled` switches it (all must be on)
    # builds GL objects once, before the pass first runs
    prepare: Callable[[moderngl.Context], None] | None = None
    prepared: bool = False
    slot: int = Slot.DEFAULT  # place in the stage among other features (a per-stage Slot enum)
    priority: int = 0  # offset inside the slot

    def __setattr__(self, name: str, value: object) -> None:
        """A pass's owner is fixed once set: a mod cannot pass its pass off as the engine's
        (whose failures are not caught) or as another mod's."""
        if name == "owner" and getattr(self, "owner", None) not in (None, value):
            raise AttributeError(f"pass {self.name!r} belongs to mod {self.owner!r}; "
                                 "its owner cannot change")
        object.__setattr__(self, name, value)

    @property
    def feature(self) -> str | None:
        """The feature the pass belongs to first (its settings group)."""
        return self.features[0] if self.features else None

    @property
    def group(self) -> str:
        """What the pass is ordered with: its first feature without a method suffix
        ('bloom:report' -> 'bloom'), else the mod that declared it, else '' (the engine's
        own passes). `after`/`before` may name only passes of the same group."""
        if self.features:
            return self.features[0].split(":")[0]
        return self.owner or ""

    @property
    def outputs(self) -> tuple[Handle, ...]:
        """Handles of what the pass creates and draws onto, in declaration order."""
        made: list[Handle] = [t.handle for t in self.creates]
        names = {t.name for t in self.creates}
        for w in self.writes:
            if w.name not in names:
                kind = self.handle_kinds.get(w.name, TextureHandle)
                made.append(kind(w.name))
        return tuple(made)

    @property
    def output(self) -> Handle:
        """The handle of the one resource the pass creates or draws onto."""
        outs = self.outputs
        if len(outs) != 1:
            raise FrameGraphError(f"pass {self.name!r} has {len(outs)} outputs, not one: "
                                  + ", ".join(h.name for h in outs))
        return outs[0]

    handle_kinds: dict[str, type[Handle]] = field(default_factory=dict)

    def written(self) -> list[str]:
        """Every resource name this pass creates or draws onto."""
        return [t.name for t in self.creates] + [w.name for w in self.writes]


def texture_bytes(fmt: str, size: tuple[int, int], shape: str, layers: int, mips: int) -> int:
    """Bytes of a texture: all layers (six faces of a cube), a mip chain adds a third."""
    texels = size[0] * size[1] * layers * (6 if shape == "cube" else 1)
    if mips > 1:
        texels = int(texels * 4 / 3)
    return texels * FORMATS[fmt].bytes_per_texel


@dataclass(slots=True)
class Imported:
    """A texture or buffer made outside the graph (material arrays, particle buffer)."""

    name: str
    format: str
    size: tuple[int, int]
    texture: object = None  # a moderngl texture or buffer, or a callable returning one
    kind: str = "texture"  # "texture", "array", "cube" or "buffer"


@dataclass(slots=True)
class ResourceInfo:
    """A compiled resource: its versions' writers, its readers, lifetime and backing."""

    name: str
    format: str
    size: tuple[int, int]
    kind: str  # "transient", "persistent", "output" or "imported"
    creator: str | None
    shape: str = "texture"  # "texture", "array", "cube" or "buffer"
    layers: int = 1
    mips: int = 1
    writers: list[str] = field(default_factory=list)  # version k is written by writers[k-1]
    readers: list[str] = field(default_factory=list)
    first: int = 0
    last: int = 0
    physical: int = -1  # the texture behind its first version
    target: Target | Buffer | None = None

    @property
    def nbytes(self) -> int:
        """Bytes of one texture (all layers and mips) or of the buffer."""
        if isinstance(self.target, Buffer):
            return self.target.size_bytes()
        if self.shape == "buffer":
            return 0
        return texture_bytes(self.format, self.size, self.shape, self.layers, self.mips)


@dataclass(slots=True)
class Physical:
    """One allocated texture shared by resource versions whose lifetimes do not overlap."""

    index: int
    format: str
    size: tuple[int, int]
    filter: str
    resources: list[str]  # labels of the versions it holds, e.g. "hdr", "hdr#3"
    shape: str = "texture"
    layers: int = 1
    mips: int = 1

    @property
    def nbytes(self) -> int:
        """Bytes of this texture."""
        return texture_bytes(self.format, self.size, self.shape, self.layers, self.mips)


@dataclass(slots=True)
class PassIO:
    """Which version of each resource a compiled pass reads and writes, and the textures."""

    reads: dict[str, str] = field(default_factory=dict)  # name -> version label
    writes: dict[str, str] = field(default_factory=dict)
    read_physical: dict[str, int] = field(default_factory=dict)  # name -> physical (-1: external)
    write_physical: dict[str, int] = field(default_factory=dict)
    missing: dict[str, Read] = field(default_factory=dict)  # optional reads nothing produced


@dataclass(slots=True)
class CompiledGraph:
    """The result of compiling: pass order, resources, versions, aliasing, texture units."""

    passes: list[PassDecl]
    culled: list[str]
    resources: dict[str, ResourceInfo]
    physical: list[Physical]
    units: dict[str, dict[str, int]]
    io: dict[str, PassIO]
    output: str
    output_size: tuple[int, int]
    max_units: int
    scene_size: tuple[int, int] | None = None  # what the scene draws at (None: the output's)

    @property
    def bytes_virtual(self) -> int:
        """Bytes the graph's own textures would take with one texture per version."""
        total = 0
        for r in self.resources.values():
            if r.kind != "imported" and r.shape != "buffer":
                segments = {p.index for p in self.physical if any(
                    lbl.split("#")[0] == r.name for lbl in p.resources)}
                total += r.nbytes * max(1, len(segments))
        return total

    @property
    def bytes_allocated(self) -> int:
        """Bytes actually allocated for the graph's own textures."""
        return sum(p.nbytes for p in self.physical)

    @property
    def bytes_saved(self) -> int:
        """Bytes aliasing saves."""
        return self.bytes_virtual - self.bytes_allocated

    @property
    def max_units_per_pass(self) -> int:
        """The most texture units any one pass uses."""
        return max((len(u) for u in self.units.values()), default=0)

    def describe(self) -> str:
        """A readable listing: stages with their passes, versions and units; resources."""
        out = [f"frame graph: {len(self.passes)} passes, output {self.output!r} "
               f"at {self.output_size[0]}x{self.output_size[1]}"]
        if self.scene_size is not None and self.scene_size != self.output_size:
            out[0] += f", the scene at {self.scene_size[0]}x{self.scene_size[1]}"
        stage = None
        for i, p in enumerate(self.passes):
            if p.stage != stage:
                stage = p.stage
                out.append(f"stage {stage.name}:")
            io = self.io[p.name]
            units = self.units[p.name]
            reads = ", ".join(f"{io.reads[n]}@unit{units[n]}" if n in units else io.reads[n]
                              for n in io.reads) or "-"
            writes = ", ".join(io.writes.values()) or "-"
            out.append(f"  {i:2d} {p.name:24} reads:  {reads}")
            out.append(f"     {'':24} writes: {writes}")
        if self.culled:
            out.append("culled (disabled, or nothing reads their output): " + ", ".join(self.culled))
        out.append("resources:")
        for r in sorted(self.resources.values(), key=lambda r: (r.first, r.name)):
            phys = f"texture #{r.physical}" if r.physical >= 0 else (
                "buffer" if r.shape == "buffer" else "external")
            shape = r.shape + (f"[{r.layers}]" if r.layers > 1 else "") + (
                f" {r.mips} mips" if r.mips > 1 else "")
            versions = f"{len(r.writers)} version{'s' if len(r.writers) != 1 else ''}"
            out.append(f"  {r.name:18} {r.format:8} {r.size[0]:5}x{r.size[1]:<5} {shape:14} "
                       f"{r.kind:10} {versions:10} life {r.first}..{r.last}  {phys}")
        out.append("aliasing:")
        for tex in self.physical:
            if len(tex.resources) > 1:
                out.append(f"  texture #{tex.index} ({tex.format} {tex.size[0]}x{tex.size[1]}) "
                           "holds " + ", ".join(tex.resources))
        out.append(f"  {self.bytes_virtual / 2**20:.2f} MiB declared, "
                   f"{self.bytes_allocated / 2**20:.2f} MiB allocated, "
                   f"{self.bytes_saved / 2**20:.2f} MiB saved by aliasing")
        out.append(f"texture units: at most {self.max_units_per_pass} per pass of "
                   f"{self.max_units} available")
        return "\n".join(out)

    def to_dict(self) -> dict[str, Any]:
        """The graph as plain data (what `terra graph --json` prints)."""
        return {
            "output": self.output,
            "passes": [{"name": p.name, "stage": p.stage.name, "feature": p.feature,
                        "reads": list(self.io[p.name].reads.values()),
                        "writes": list(self.io[p.name].writes.values()),
                        "units": self.units[p.name]} for p in self.passes],
            "culled": list(self.culled),
            "resources": [{"name": r.name, "format": r.format, "size": list(r.size),
                           "kind": r.kind, "shape": r.shape, "layers": r.layers, "mips": r.mips,
                           "versions": len(r.writers)}
                          for r in sorted(self.resources.values(), key=lambda r: r.name)],
            "texture_units": {"max_per_pass": self.max_units_per_pass,
                              "available": self.max_units},
        }

    def to_json(self) -> str:
        """`to_dict()` as indented JSON."""
        return json.dumps(self.to_dict(), indent=2)

    def to_dot(self) -> str:
        """The graph in Graphviz DOT: passes as boxes in stage clusters, versions as ellipses."""
        lines = ["digraph framegraph {", "  rankdir=LR;"]
        stages: dict[Stage, list[str]] = {}
        for p in self.passes:
            stages.setdefault(p.stage, []).append(p.name)
        for stage, names in stages.items():
            lines.append(f"  subgraph cluster_{stage.name} {{ label=\"{stage.name}\";")
            lines += [f'    "{n}" [shape=box];' for n in names]
            lines.append("  }")
        for p in self.passes:
            io = self.io[p.name]
            for n, label in io.reads.items():
                unit = self.units[p.name].get(n)
                attr = f' [label="unit {unit}"]' if unit is not None else ""
                lines.append(f'  "{label}" -> "{p.name}"{attr};')
            for label in io.writes.values():
                lines.append(f'  "{p.name}" -> "{label}";')
        lines.append("}")
        return "\n".join(lines)
