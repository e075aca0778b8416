"""Frame graph: passes declare the resources they read and write; compile orders them.

A pass is declared with `add_pass(name, execute, reads=..., writes=...)`:
`writes` holds `Target`s the pass creates (cleared, then drawn) and names of
existing targets it draws on top of; `reads` holds the names (or `Read`s) of
the textures it samples. Compiling validates the declarations (errors name the
pass and the resource), culls passes nothing needs, orders the rest, computes
each resource's lifetime, lets transient targets with disjoint lifetimes share
one texture, and assigns every sampled input of a pass its own texture unit.
Compiling needs no GPU; `engine.gpu.graph_runtime` allocates and executes.

Ordering rule: a resource's creator runs first, then every pass that draws
on top of it (in declaration order), then every pass that samples it. So a
sampler always sees the finished resource, whichever plugin declared its
passes first (vegetation can be added after lighting and still draws into
the G-buffer before it is lit). The price: a pass cannot sample a target and
have a later pass draw on top of it in the same frame; write a new target
instead (the post chain does exactly that).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from engine.gpu.resources import FORMATS, FrameGraphError, Read, Target

__all__ = ["FrameGraph", "PassDecl", "Imported", "CompiledGraph", "ResourceInfo", "Physical"]


@dataclass(slots=True)
class PassDecl:
    """One declared pass: what it samples, creates and draws into, and its draw callback."""

    name: str
    execute: Callable[[Any], None]
    reads: tuple[Read, ...]
    creates: tuple[Target, ...]
    modifies: tuple[str, ...]
    after: tuple[str, ...] = ()
    enabled: bool = True
    side_effect: bool = False  # kept even when nothing reads its outputs (e.g. present)
    owner: str | None = None  # the mod that declared it


@dataclass(slots=True)
class Imported:
    """A texture made outside the graph (material arrays, clipmap levels) that passes sample."""

    name: str
    format: str
    size: tuple[int, int]
    texture: Any = None  # a moderngl texture, or a callable returning one


@dataclass(slots=True)
class ResourceInfo:
    """A compiled resource: producer, users, lifetime (pass indices) and backing texture."""

    name: str
    format: str
    size: tuple[int, int]
    kind: str  # "transient", "persistent", "output" or "imported"
    creator: str | None
    modifiers: list[str] = field(default_factory=list)
    readers: list[str] = field(default_factory=list)
    first: int = 0
    last: int = 0
    physical: int = -1
    target: Target | None = None

    @property
    def nbytes(self) -> int:
        """Bytes of one texture of this resource."""
        return self.size[0] * self.size[1] * FORMATS[self.format].bytes_per_texel


@dataclass(slots=True)
class Physical:
    """One allocated texture shared by resources whose lifetimes do not overlap."""

    index: int
    format: str
    size: tuple[int, int]
    filter: str
    resources: list[str]

    @property
    def nbytes(self) -> int:
        """Bytes of this texture."""
        return self.size[0] * self.size[1] * FORMATS[self.format].bytes_per_texel


@dataclass(slots=True)
class CompiledGraph:
    """The result of compiling: pass order, resources, aliasing and texture units."""

    passes: list[PassDecl]
    culled: list[str]
    resources: dict[str, ResourceInfo]
    physical: list[Physical]
    units: dict[str, dict[str, int]]
    output: str
    output_size: tuple[int, int]
    max_units: int

    @property
    def bytes_virtual(self) -> int:
        """Bytes the graph's own targets would take with one texture each."""
        return sum(r.nbytes for r in self.resources.values() if r.kind != "imported")

    @property
    def bytes_allocated(self) -> int:
        """Bytes actually allocated for the graph's own targets."""
        return sum(p.nbytes for p in self.physical)

    @property
    def bytes_saved(self) -> int:
        """Bytes aliasing saves."""
        return self.bytes_virtual - self.bytes_allocated

    def describe(self) -> str:
        """A readable listing: passes in order with units, resources, aliasing."""
        out = [f"frame graph: {len(self.passes)} passes, output {self.output!r} "
               f"at {self.output_size[0]}x{self.output_size[1]}"]
        out.append("passes (in order):")
        for i, p in enumerate(self.passes):
            units = ", ".join(f"{n}@unit{u}" for n, u in self.units[p.name].items()) or "-"
            writes = ", ".join([t.name for t in p.creates] + [f"{m} (draws on top)" for m in p.modifies])
            out.append(f"  {i:2d} {p.name:22} samples: {units}")
            out.append(f"     {'':22} writes:  {writes or '-'}")
        if self.culled:
            out.append("culled (nothing reads their output): " + ", ".join(self.culled))
        out.append("resources:")
        for r in sorted(self.resources.values(), key=lambda r: (r.first, r.name)):
            phys = f"texture #{r.physical}" if r.physical >= 0 else "external"
            out.append(f"  {r.name:18} {r.format:8} {r.size[0]:5}x{r.size[1]:<5} {r.kind:10} "
                       f"life {r.first}..{r.last}  {phys}")
        out.append("aliasing:")
        for p in self.physical:
            if len(p.resources) > 1:
                out.append(f"  texture #{p.index} ({p.format} {p.size[0]}x{p.size[1]}) shared by "
                           + ", ".join(p.resources))
        out.append(f"  {self.bytes_virtual / 2**20:.2f} MiB declared, "
                   f"{self.bytes_allocated / 2**20:.2f} MiB allocated, "
                   f"{self.bytes_saved / 2**20:.2f} MiB saved by aliasing")
        peak = max((len(u) for u in self.units.values()), default=0)
        out.append(f"texture units: at most {peak} per pass of {self.max_units} available")
        return "\n".join(out)

    def to_dot(self) -> str:
        """The graph in Graphviz DOT: passes as boxes, resources as ellipses."""
        lines = ["digraph framegraph {", "  rankdir=LR;"]
        for p in self.passes:
            lines.append(f'  "{p.name}" [shape=box];')
            for r in p.reads:
                lines.append(f'  "{r.name}" -> "{p.name}" [label="unit {self.units[p.name][r.name]}"];')
            for t in p.creates:
                lines.append(f'  "{p.name}" -> "{t.name}";')
            for m in p.modifies:
                lines.append(f'  "{p.name}" -> "{m}" [style=dashed];')
        lines.append("}")
        return "\n".join(lines)


class FrameGraph:
    """Declared passes and imported textures; `compile()` turns them into a CompiledGraph."""

    def __init__(self) -> None:
        self.passes: list[PassDecl] = []
        self.imports: dict[str, Imported] = {}
        self.output = "ldr"
        self.registering: str | None = None  # mod whose registration is running

    def add_pass(
        self,
        name: str,
        execute: Callable[[Any], None],
        reads: Sequence[str | Read] = (),
        writes: Sequence[str | Target] = (),
        after: Sequence[str] = (),
        side_effect: bool = False,
        owner: str | None = None,
    ) -> PassDecl:
        """Declare a pass; `writes` mixes created `Target`s and names drawn on top of.

        `owner` names the mod the pass belongs to (default: the mod registering now).
        """
        if any(p.name == name for p in self.passes):
            raise FrameGraphError(f"pass {name!r} is declared twice")
        unique = {(r.name if isinstance(r, Read) else r): r for r in reads}
        decl = PassDecl(
            name=name, execute=execute,
            reads=tuple(r if isinstance(r, Read) else Read(r) for r in unique.values()),
            creates=tuple(w for w in writes if isinstance(w, Target)),
            modifies=tuple(w for w in writes if isinstance(w, str)),
            after=tuple(after), side_effect=side_effect, owner=owner or self.registering,
        )
        self.passes.append(decl)
        return decl

    def remove_pass(self, name: str) -> None:
        """Forget a declared pass (used when a mod that added it is dropped)."""
        self.passes = [p for p in self.passes if p.name != name]

    def set_enabled(self, name: str, enabled: bool) -> None:
        """Switch a pass on or off; disabled passes are culled at the next compile."""
        self.get_pass(name).enabled = enabled

    def get_pass(self, name: str) -> PassDecl:
        """The declared pass called `name`."""
        for p in self.passes:
            if p.name == name:
                return p
        raise FrameGraphError(f"no pass named {name!r}")

    def import_texture(self, name: str, format: str, size: tuple[int, int], texture: Any = None) -> None:
        """Make an external texture known to the graph so passes can sample it by name."""
        if format not in FORMATS:
            raise FrameGraphError(f"imported texture {name!r}: unknown format {format!r}")
        self.imports[name] = Imported(name, format, tuple(size), texture)  # type: ignore[arg-type]

    def compile(self, output_size: tuple[int, int], max_units: int = 16) -> CompiledGraph:
        """Validate, cull, order, plan aliasing and assign texture units."""
        from engine.gpu.graph_compile import compile_graph

        return compile_graph(self, output_size, max_units)
