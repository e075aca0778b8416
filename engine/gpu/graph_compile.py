"""Compiling a FrameGraph: validate, cull, order, lifetimes, aliasing, texture units."""

from __future__ import annotations

from typing import TYPE_CHECKING

from engine.gpu.resources import FORMATS, FrameGraphError, resolve_size
from engine.toposort import CycleError, toposort

if TYPE_CHECKING:
    from engine.gpu.framegraph import CompiledGraph, FrameGraph, PassDecl, ResourceInfo

__all__ = ["compile_graph"]


def compile_graph(graph: FrameGraph, output_size: tuple[int, int], max_units: int) -> CompiledGraph:
    """Compile `graph` for an output of `output_size` pixels and `max_units` texture units."""
    from engine.gpu.framegraph import CompiledGraph

    enabled = [p for p in graph.passes if p.enabled]
    resources = _collect_resources(graph, enabled, output_size)
    out = resources.get(graph.output)
    if out is None or out.creator is None:
        raise FrameGraphError(f"the graph's output {graph.output!r} is created by no enabled pass")
    out.kind = "output"
    live, culled = _cull(graph, enabled, resources)
    names = {p.name for p in live}
    resources = {n: r for n, r in resources.items()
                 if any(u in names for u in [r.creator, *r.modifiers, *r.readers])}
    for r in resources.values():
        r.readers = [p for p in r.readers if p in names]
        r.modifiers = [p for p in r.modifiers if p in names]
    ordered = _order(live, resources)
    _lifetimes(ordered, resources)
    physical = _alias(resources)
    units = _assign_units(ordered, resources, max_units)
    return CompiledGraph(ordered, culled, resources, physical, units, graph.output, output_size,
                         max_units)


def _collect_resources(
    graph: FrameGraph, passes: list[PassDecl], output_size: tuple[int, int]
) -> dict[str, ResourceInfo]:
    """Build one ResourceInfo per name and check creators, modifiers, reads and formats."""
    from engine.gpu.framegraph import ResourceInfo

    res: dict[str, ResourceInfo] = {}
    for imp in graph.imports.values():
        res[imp.name] = ResourceInfo(imp.name, imp.format, imp.size, "imported", None)
    for p in passes:
        depth = [t.name for t in p.creates if FORMATS[t.format].depth]
        if len(depth) > 1:
            raise FrameGraphError(f"pass {p.name!r} creates two depth targets: {', '.join(depth)}")
        for t in p.creates:
            if t.name in res:
                other = res[t.name]
                who = f"pass {other.creator!r}" if other.creator else "an imported texture"
                if other.format != t.format:
                    raise FrameGraphError(
                        f"format mismatch: pass {p.name!r} creates {t.name!r} as {t.format} "
                        f"but {who} makes it {other.format}")
                raise FrameGraphError(
                    f"pass {p.name!r} creates {t.name!r}, which {who} already creates; "
                    "draw on top of it by naming it in writes instead")
            kind = "persistent" if t.persistent else "transient"
            res[t.name] = ResourceInfo(t.name, t.format, resolve_size(t.size, output_size),
                                       kind, p.name, target=t)
    for p in passes:
        sizes = {t.name: res[t.name].size for t in p.creates}
        sizes.update({m: res[m].size for m in p.modifies if m in res})
        if len(set(sizes.values())) > 1:
            raise FrameGraphError(f"pass {p.name!r} writes targets of different sizes: "
                                  + ", ".join(f"{n} {w}x{h}" for n, (w, h) in sizes.items()))
        written = {t.name for t in p.creates} | set(p.modifies)
        for m in p.modifies:
            if m not in res or res[m].creator is None:
                raise FrameGraphError(
                    f"read before write: pass {p.name!r} draws on top of {m!r}, "
                    "but no enabled pass creates it")
            res[m].modifiers.append(p.name)
        for r in p.reads:
            if r.name not in res:
                raise FrameGraphError(
                    f"unknown input: pass {p.name!r} reads {r.name!r}, which no enabled pass "
                    "writes and no imported texture provides")
            if r.name in written:
                raise FrameGraphError(
                    f"read before write: pass {p.name!r} samples {r.name!r} while writing it; "
                    "write a new target and read that in the next pass")
            if r.format is not None and r.format != res[r.name].format:
                raise FrameGraphError(
                    f"format mismatch: pass {p.name!r} reads {r.name!r} as {r.format} "
                    f"but it is {res[r.name].format}")
            res[r.name].readers.append(p.name)
    return res


def _cull(
    graph: FrameGraph, passes: list[PassDecl], res: dict[str, ResourceInfo]
) -> tuple[list[PassDecl], list[str]]:
    """Keep the passes the output (or a side-effect pass) depends on; name the rest."""
    by_name = {p.name: p for p in passes}
    needed: set[str] = set()
    stack = [res[graph.output].creator, *res[graph.output].modifiers]
    stack += [p.name for p in passes if p.side_effect]
    while stack:
        name = stack.pop()
        if name is None or name in needed:
            continue
        needed.add(name)
        p = by_name[name]
        for d in [r.name for r in p.reads]:  # a reader needs every writer of its input
            stack.append(res[d].creator)
            stack.extend(res[d].modifiers)
        for d in p.modifies:  # drawing on top needs the writers before it in the chain
            stack.append(res[d].creator)
            stack.extend(m for m in res[d].modifiers if _before(passes, m, name))
    return [p for p in passes if p.name in needed], [p.name for p in passes if p.name not in needed]


def _before(passes: list[PassDecl], a: str, b: str) -> bool:
    """True when pass `a` is declared before pass `b`."""
    names = [p.name for p in passes]
    return names.index(a) < names.index(b)


def _order(passes: list[PassDecl], res: dict[str, ResourceInfo]) -> list[PassDecl]:
    """Creator, then modifiers in declaration order, then readers; plus explicit `after`."""
    names = [p.name for p in passes]
    live = set(names)
    edges: dict[str, set[str]] = {n: set() for n in names}
    via: dict[tuple[str, str], str] = {}  # which resource (or after=) put a before b

    def edge(a: str, b: str, why: str) -> None:
        edges[a].add(b)
        via.setdefault((a, b), why)

    for r in res.values():
        chain = [n for n in [r.creator, *r.modifiers] if n in live]
        for a, b in zip(chain, chain[1:], strict=False):
            edge(a, b, r.name)
        for reader in r.readers:
            if chain and reader in live:
                edge(chain[-1], reader, r.name)
    for p in passes:
        for a in p.after:  # ordering only; an absent (disabled, culled) pass imposes nothing
            if a in live:
                edge(a, p.name, "after=")
    try:
        order = toposort(names, edges)
    except CycleError as exc:
        steps = [f"{a} -({via.get((a, b), '?')})-> " for a, b in zip(exc.cycle, exc.cycle[1:],
                                                                      strict=False)]
        raise FrameGraphError("passes form a cycle through their resources: "
                              + "".join(steps) + exc.cycle[-1]) from None
    by_name = {p.name: p for p in passes}
    return [by_name[n] for n in order]


def _lifetimes(passes: list[PassDecl], res: dict[str, ResourceInfo]) -> None:
    """Set first/last pass index of use for each resource."""
    index = {p.name: i for i, p in enumerate(passes)}
    for r in res.values():
        uses = [index[n] for n in [r.creator, *r.modifiers, *r.readers] if n in index]
        r.first, r.last = (min(uses), max(uses)) if uses else (0, 0)
        if r.kind == "output":
            r.last = len(passes)


def _alias(res: dict[str, ResourceInfo]) -> list:
    """Give transient targets with disjoint lifetimes and equal shape one shared texture."""
    from engine.gpu.framegraph import Physical

    physical: list[Physical] = []
    busy_until: list[int] = []
    for r in sorted((r for r in res.values() if r.kind != "imported" and r.creator),
                    key=lambda r: (r.first, r.name)):
        filt = r.target.filter if r.target else "linear"
        slot = -1
        if r.kind == "transient":
            for p in physical:
                if (p.format, p.size, p.filter) == (r.format, r.size, filt) \
                        and busy_until[p.index] < r.first \
                        and all(res[n].kind == "transient" for n in p.resources):
                    slot = p.index
                    break
        if slot < 0:
            slot = len(physical)
            physical.append(Physical(slot, r.format, r.size, filt, []))
            busy_until.append(-1)
        physical[slot].resources.append(r.name)
        busy_until[slot] = r.last
        r.physical = slot
    return physical


def _assign_units(
    passes: list[PassDecl], res: dict[str, ResourceInfo], max_units: int
) -> dict[str, dict[str, int]]:
    """Give each sampled input of each pass its own unit, reusing a texture's last unit."""
    units: dict[str, dict[str, int]] = {}
    last_unit: dict[str, int] = {}
    for p in passes:
        if len(p.reads) > max_units:
            raise FrameGraphError(
                f"pass {p.name!r} samples {len(p.reads)} textures but only {max_units} texture "
                f"units exist (GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS): "
                + ", ".join(r.name for r in p.reads))
        taken: dict[str, int] = {}
        used: set[int] = set()
        for r in p.reads:  # first keep units a texture already had, so fewer rebinds
            u = last_unit.get(r.name)
            if u is not None and u < max_units and u not in used:
                taken[r.name] = u
                used.add(u)
        free = (u for u in range(max_units) if u not in used)
        for r in p.reads:
            if r.name not in taken:
                taken[r.name] = next(free)
        units[p.name] = {r.name: taken[r.name] for r in p.reads}
        last_unit.update(taken)
    return units
