"""Frame graph: passes declare stages, the resources they read and write, and their state.

A pass is declared with `add_pass(name, execute, stage=..., reads=..., writes=...)`:
`writes` holds `Target`s and `Buffer`s the pass creates (cleared, then drawn) and
`Write`s (or bare names) of resources it draws onto; `reads` holds the names (or
`Read`s) of the textures and buffers it samples. Drawing onto a resource makes its next
version (`hdr` -> `hdr#2`); a pass that reads a resource and writes it reads the
previous version and writes the next one into a fresh texture (ping-pong), so effects
chain through one name without knowing their neighbours.

Passes run stage by stage (`Stage`); inside a stage, passes of different features that
touch one resource (one of them writing it) run in the order of their `slot`, `priority`
and feature name (`Slot`), so effects compose without naming each other. `after`/`before`
order passes of one feature (naming another feature's pass is an error); a resource's
creator runs before its other users; remaining ties are broken by pass name, so nothing
depends on the order in which features were declared. Two writers of one resource in one
feature and stage with no order between them are an error (unless both are
`commutative`), and so is a reader in a writer's stage with no order to it.

Declaring a pass returns its `PassDecl`, whose `outputs` are typed handles of what it
creates and draws onto; the callback gets a `PassContext` that reaches only declared
resources.

Compiling needs no GPU; `engine.gpu.graph_runtime` allocates and executes.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from engine.gpu.resources import (
    FORMATS,
    FULLSCREEN,
    Buffer,
    BufferHandle,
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

__all__ = ["FrameGraph", "PassDecl", "Imported", "CompiledGraph", "ResourceInfo", "Physical",
           "PassIO"]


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
    prepare: Callable[[Any], None] | None = None  # builds GL objects once, before it first runs
    prepared: bool = False
    slot: int = Slot.DEFAULT  # place in the stage among other features (a per-stage Slot enum)
    priority: int = 0  # offset inside the slot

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
    texture: Any = None  # a moderngl texture or buffer, or a callable returning one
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


class FrameGraph:
    """Declared passes and imported resources; `compile()` turns them into a CompiledGraph."""

    def __init__(self) -> None:
        self.passes: list[PassDecl] = []
        self.imports: dict[str, Imported] = {}
        self.output = "ldr"
        self.registering: str | None = None  # mod whose registration is running
        self.disabled_features: set[str] = set()
        # False: every texture version keeps its own allocation, so any of them can be read
        # back after the frame (tests, debugging); True lets disjoint lifetimes share one
        self.aliasing = True

    def add_pass(
        self,
        name: str,
        execute: Callable[[PassContext], None],
        *,
        stage: Stage,
        slot: int = Slot.DEFAULT,
        priority: int = 0,
        reads: Sequence[str | Read | Handle] = (),
        writes: Sequence[str | Target | Buffer | Write | Handle] = (),
        after: Sequence[str] = (),
        before: Sequence[str] = (),
        state: PassState = FULLSCREEN,
        side_effect: bool = False,
        owner: str | None = None,
        feature: str | tuple[str, ...] | None = None,
        prepare: Callable[[Any], None] | None = None,
    ) -> PassDecl:
        """Declare a pass in `stage` at `slot` (+ `priority`); `reads` holds handles (or
        `Read`s) of what it samples, `writes` created `Target`/`Buffer`s and handles (or
        `Write`s) of resources it draws onto. The returned declaration's `outputs` are the
        handles of what it writes.

        `after`/`before` name passes of the same feature only; `owner` names the mod the
        pass belongs to (default: the mod registering now); `feature` the settings group
        (or groups) whose `enabled` switch culls it; `prepare(gl)` builds its GL objects
        once before it first runs.
        """
        if any(p.name == name for p in self.passes):
            raise FrameGraphError(f"pass {name!r} is declared twice")
        if not isinstance(stage, Stage):
            raise FrameGraphError(f"pass {name!r}: stage must be a Stage, got {stage!r}")
        kinds: dict[str, type[Handle]] = {}
        read_decls: dict[str, Read] = {}
        for r in reads:
            if isinstance(r, TextureHandle | BufferHandle):
                kinds[r.name] = type(r)
                r = Read(r.name)
            elif isinstance(r, str):
                r = Read(r)
            read_decls[r.name] = r  # a later declaration of one input wins, in its first place
        write_decls: list[Write] = []
        for w in writes:
            if isinstance(w, TextureHandle | BufferHandle):
                kinds[w.name] = type(w)
                write_decls.append(Write(w.name))
            elif isinstance(w, str):
                write_decls.append(Write(w))
            elif isinstance(w, Write):
                write_decls.append(w)
        decl = PassDecl(
            name=name, execute=execute, stage=stage,
            reads=tuple(read_decls.values()),
            creates=tuple(w for w in writes if isinstance(w, Target | Buffer)),
            writes=tuple(write_decls),
            after=tuple(after), before=tuple(before), state=state, side_effect=side_effect,
            owner=owner or self.registering,
            features=(feature,) if isinstance(feature, str) else tuple(feature or ()),
            prepare=prepare, slot=int(slot), priority=int(priority), handle_kinds=kinds,
        )
        self.passes.append(decl)
        return decl

    def remove_pass(self, name: str) -> None:
        """Forget a declared pass (used when a mod that added it is dropped)."""
        self.passes = [p for p in self.passes if p.name != name]

    def set_enabled(self, name: str, enabled: bool) -> None:
        """Switch a pass on or off; disabled passes are culled at the next compile."""
        self.get_pass(name).enabled = enabled

    def set_feature_enabled(self, feature: str, enabled: bool) -> None:
        """Switch every pass of a feature on or off (culled at the next compile)."""
        if enabled:
            self.disabled_features.discard(feature)
        else:
            self.disabled_features.add(feature)

    def get_pass(self, name: str) -> PassDecl:
        """The declared pass called `name`."""
        for p in self.passes:
            if p.name == name:
                return p
        raise FrameGraphError(f"no pass named {name!r}")

    def live_passes(self) -> list[PassDecl]:
        """Passes that are enabled and whose feature is enabled."""
        return [p for p in self.passes
                if p.enabled and not any(f in self.disabled_features for f in p.features)]

    def import_texture(self, name: str, format: str, size: tuple[int, int], texture: Any = None,
                       kind: str = "texture") -> None:
        """Make an external texture known to the graph so passes can sample it by name."""
        if format not in FORMATS:
            raise FrameGraphError(f"imported texture {name!r}: unknown format {format!r}")
        self.imports[name] = Imported(name, format, (int(size[0]), int(size[1])), texture, kind)

    def import_buffer(self, name: str, buffer: Any = None) -> None:
        """Make an external GPU buffer (or a callable returning it) known to the graph."""
        self.imports[name] = Imported(name, "buffer", (0, 0), buffer, "buffer")

    def compile(self, output_size: tuple[int, int], max_units: int = 16) -> CompiledGraph:
        """Validate, order, version, cull, plan aliasing and assign texture units."""
        from engine.gpu.graph_compile import compile_graph

        return compile_graph(self, output_size, max_units)
