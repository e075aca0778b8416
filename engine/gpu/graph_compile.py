"""Compiling a FrameGraph: validate, order, version, cull, lifetimes, aliasing, texture units."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from engine.gpu.graph_types import CompiledGraph, PassDecl, PassIO, Physical, ResourceInfo
from engine.gpu.resources import (
    FORMATS,
    OUTPUT,
    Buffer,
    FrameGraphError,
    Read,
    Relative,
    Target,
    scene_size,
    version_label,
)
from engine.toposort import CycleError, Reachability, toposort

if TYPE_CHECKING:
    from engine.gpu.framegraph import FrameGraph

__all__ = ["compile_graph"]

log = logging.getLogger(__name__)


def compile_graph(graph: FrameGraph, output_size: tuple[int, int], max_units: int) -> CompiledGraph:
    """Compile `graph` for an output of `output_size` pixels and `max_units` texture units."""
    passes = graph.live_passes()
    res, missing = _collect_resources(graph, passes)
    scene = scene_size(output_size, graph.render_scale)
    _resolve_sizes(res, output_size, scene)
    _check_pass_sizes(passes, res)
    out = res.get(graph.output)
    if out is None or out.creator is None:
        raise FrameGraphError(f"the graph's output {graph.output!r} is created by no enabled pass")
    out.kind = "output"
    order = _order(passes, res, graph.passes)
    live = _cull(graph, order, res, missing)
    names = {p.name for p in live}
    culled = [p.name for p in graph.passes if p.name not in names]
    res = {n: r for n, r in res.items()
           if any(u in names for u in [r.creator, *_users(n, live)])}
    io, segments = _versions(live, res, missing)
    physical = _alias(segments, res, graph.aliasing)
    for seg in segments:
        for pass_name, name in seg.read_by:
            io[pass_name].read_physical[name] = seg.physical
        for pass_name, name in seg.written_by:
            io[pass_name].write_physical[name] = seg.physical
    units = _assign_units(live, io, res, max_units)
    return CompiledGraph(live, culled, res, physical, units, io, graph.output,
                         res[graph.output].size, max_units, scene)


def _users(name: str, passes: list[PassDecl]) -> list[str]:
    """Passes that write or read resource `name`."""
    return [p.name for p in passes
            if name in p.written() or any(r.name == name for r in p.reads)]


def _collect_resources(
    graph: FrameGraph, passes: list[PassDecl]
) -> tuple[dict[str, ResourceInfo], dict[str, dict[str, Read]]]:
    """One ResourceInfo per name; check creators, writes, reads and formats.

    Returns the resources and, per pass, its optional reads that nothing provides.
    """
    res: dict[str, ResourceInfo] = {}
    for imp in graph.imports.values():
        res[imp.name] = ResourceInfo(imp.name, imp.format, imp.size, "imported", None,
                                     shape=imp.kind)
    for p in passes:
        depth = [t.name for t in p.creates if isinstance(t, Target) and FORMATS[t.format].depth]
        if len(depth) > 1:
            raise FrameGraphError(f"pass {p.name!r} creates two depth targets: {', '.join(depth)}",
                                  passes=(p.name,), resource=depth[1])
        for t in p.creates:
            fmt = t.format if isinstance(t, Target) else "buffer"
            if t.name in res:
                other = res[t.name]
                who = f"pass {other.creator!r}" if other.creator else "an imported resource"
                if other.format != fmt:
                    raise FrameGraphError(
                        f"format mismatch: pass {p.name!r} creates {t.name!r} as {fmt} "
                        f"but {who} makes it {other.format}",
                        passes=(p.name, *filter(None, [other.creator])), resource=t.name)
                raise FrameGraphError(
                    f"pass {p.name!r} creates {t.name!r}, which {who} already creates; "
                    "draw onto it by naming it in writes instead",
                    passes=(p.name, *filter(None, [other.creator])), resource=t.name)
            if isinstance(t, Buffer):
                res[t.name] = ResourceInfo(t.name, "buffer", (0, 0), "persistent", p.name,
                                           shape="buffer", target=t)
            else:
                kind = "persistent" if t.persistent else "transient"
                res[t.name] = ResourceInfo(t.name, t.format, (0, 0), kind, p.name, shape=t.kind,
                                           layers=t.layers, mips=t.mips, target=t)
    missing: dict[str, dict[str, Read]] = {}
    for p in passes:
        created = {t.name for t in p.creates}
        for w in p.writes:
            if w.name not in res or (res[w.name].creator is None and res[w.name].shape != "buffer"):
                raise FrameGraphError(
                    f"read before write: pass {p.name!r} draws onto {w.name!r}, "
                    "but no enabled pass creates it", passes=(p.name,), resource=w.name)
            if w.name in created:
                raise FrameGraphError(f"pass {p.name!r} both creates and draws onto {w.name!r}",
                                      passes=(p.name,), resource=w.name)
        for r in p.reads:
            if r.name not in res:
                if r.optional:
                    missing.setdefault(p.name, {})[r.name] = r
                    continue
                raise FrameGraphError(
                    f"unknown input: pass {p.name!r} reads {r.name!r}, which no enabled pass "
                    "writes and no imported resource provides", passes=(p.name,),
                    resource=r.name)
            if r.name in created:
                raise FrameGraphError(
                    f"read before write: pass {p.name!r} samples {r.name!r} while creating it; "
                    "read it in a later pass, or draw onto it to make its next version",
                    passes=(p.name,), resource=r.name)
            if r.format is not None and r.format != res[r.name].format:
                raise FrameGraphError(
                    f"format mismatch: pass {p.name!r} reads {r.name!r} as {r.format} "
                    f"but it is {res[r.name].format}", passes=(p.name,), resource=r.name)
    return res, missing


def _resolve_sizes(res: dict[str, ResourceInfo], output: tuple[int, int],
                   scene: tuple[int, int]) -> None:
    """Turn every target's declared size into pixels (relative sizes follow their base:
    another target, the scene, or the output)."""
    done: dict[str, tuple[int, int]] = {n: r.size for n, r in res.items()
                                        if not isinstance(r.target, Target)}

    def size_of(name: str, chain: tuple[str, ...]) -> tuple[int, int]:
        if name in done:
            return done[name]
        if name in chain:
            raise FrameGraphError("target sizes depend on each other in a cycle: "
                                  + " -> ".join((*chain, name)), resource=name,
                                  passes=[c for n in chain if (c := res[n].creator)])
        target = res[name].target
        assert isinstance(target, Target)
        size = target.size
        if isinstance(size, Relative):
            if size.of is None:
                base = scene
            elif size.of == OUTPUT:
                base = output
            elif size.of not in res or res[size.of].shape == "buffer":
                raise FrameGraphError(f"target {name!r}: size relative to {size.of!r}, "
                                      "which is no texture of the graph", resource=name,
                                      passes=[c for c in [res[name].creator] if c])
            else:
                base = size_of(size.of, (*chain, name))
            value = (max(1, round(base[0] * size.scale)), max(1, round(base[1] * size.scale)))
        else:
            raw = size() if callable(size) else size
            try:
                value = (int(raw[0]), int(raw[1]))
            except (TypeError, ValueError, IndexError):
                raise FrameGraphError(f"target {name!r}: size {raw!r} is not (w, h)",
                                      resource=name,
                                      passes=[c for c in [res[name].creator] if c]) from None
        if not (0 < value[0] <= 16384 and 0 < value[1] <= 16384):
            raise FrameGraphError(f"target {name!r}: size {value[0]}x{value[1]} out of range "
                                  "(1..16384 per side)", resource=name,
                                  passes=[c for c in [res[name].creator] if c])
        done[name] = value
        return value

    for name, r in res.items():
        r.size = size_of(name, ())


def _check_pass_sizes(passes: list[PassDecl], res: dict[str, ResourceInfo]) -> None:
    """The plain 2D colour/depth textures one pass writes share one framebuffer: one size."""
    for p in passes:
        sizes = {n: res[n].size for n in p.written()
                 if res[n].shape == "texture" and res[n].mips == 1}
        if len(set(sizes.values())) > 1:
            raise FrameGraphError(f"pass {p.name!r} writes targets of different sizes: "
                                  + ", ".join(f"{n} {w}x{h}" for n, (w, h) in sizes.items()),
                                  passes=(p.name,))


def _order(passes: list[PassDecl], res: dict[str, ResourceInfo],
           declared: list[PassDecl]) -> list[PassDecl]:
    """Stage by stage; inside a stage by slot across features, after/before inside one
    feature and creator-first; ties by name."""
    by_name = {p.name: p for p in passes}
    edges: dict[str, set[str]] = {n: set() for n in by_name}
    via: dict[tuple[str, str], str] = {}

    def edge(a: str, b: str, why: str) -> None:
        edges[a].add(b)
        via.setdefault((a, b), why)

    _check_same_feature(declared)
    for p in passes:
        for a, b, word in [(a, p.name, "after") for a in p.after] + \
                          [(p.name, b, "before") for b in p.before]:
            if a not in by_name or b not in by_name:
                continue  # ordering only; an absent (disabled) pass imposes nothing
            if by_name[a].stage > by_name[b].stage:
                other = b if a == p.name else a
                raise FrameGraphError(
                    f"pass {p.name!r} ({p.stage.name}) wants to run {word} {other!r} "
                    f"({by_name[other].stage.name}), against the stage order",
                    passes=(p.name, other))
            if by_name[a].stage == by_name[b].stage:
                edge(a, b, f"{word}=")
    for r in res.values():
        if r.creator is None:
            continue
        creator = by_name[r.creator]
        for user in _users(r.name, passes):
            if user == r.creator:
                continue
            if by_name[user].stage < creator.stage:
                raise FrameGraphError(
                    f"read before write: pass {user!r} ({by_name[user].stage.name}) uses "
                    f"{r.name!r}, which pass {r.creator!r} creates only in {creator.stage.name}",
                    passes=(user, r.creator), resource=r.name)
            if by_name[user].stage == creator.stage:
                edge(r.creator, user, r.name)
    _slot_edges(passes, res, edge)
    order: list[str] = []
    stages = sorted({p.stage for p in passes})
    for stage in stages:
        names = sorted(p.name for p in passes if p.stage == stage)
        try:
            order += toposort(names, edges)
        except CycleError as exc:
            steps = [f"{a} -({via.get((a, b), '?')})-> " for a, b in zip(exc.cycle, exc.cycle[1:],
                                                                          strict=False)]
            raise FrameGraphError(f"passes of stage {stage.name} form a cycle: "
                                  + "".join(steps) + exc.cycle[-1],
                                  passes=exc.cycle[:-1]) from None
    ordered = [by_name[n] for n in order]
    _check_unordered(ordered, res, edges)
    return ordered


def _check_same_feature(declared: list[PassDecl]) -> None:
    """`after`/`before` may name only passes of the pass's own feature (slots order the
    rest); a name no pass has is ignored with a debug note, as for systems."""
    by_name = {p.name: p for p in declared}
    for p in declared:
        for word, names in (("after", p.after), ("before", p.before)):
            for other in names:
                o = by_name.get(other)
                if o is None:
                    log.debug("pass %r: %s %r is not declared; ignored", p.name, word, other)
                elif o.group != p.group:
                    raise FrameGraphError(
                        f"pass {p.name!r} (feature {p.group or 'core'!r}) names pass "
                        f"{other!r} of feature {o.group or 'core'!r} in {word}=; "
                        "passes of different features are ordered by their slot, never by "
                        "name", passes=(p.name, other))


def _slot_key(p: PassDecl) -> tuple[int, int, str]:
    """Where a pass sits among the other features' passes of its stage."""
    return (p.slot, p.priority, p.group)


def _slot_edges(passes: list[PassDecl], res: dict[str, ResourceInfo],
                edge: Callable[[str, str, str], None]) -> None:
    """Order passes of different slots or features that share a resource in one stage,
    one of them writing it, by (slot, priority, feature): an effect chain in slot order.

    The resource's creator is left to the creator-first rule, and two commutative writers
    need no order."""
    for r in res.values():
        users = [p for p in passes if p.name != r.creator
                 and (r.name in p.written() or any(x.name == r.name for x in p.reads))]
        for i, a in enumerate(users):
            for b in users[i + 1:]:
                if a.stage != b.stage or _slot_key(a) == _slot_key(b):
                    continue
                wa, wb = r.name in a.written(), r.name in b.written()
                if not (wa or wb) or (_commutes(a, r.name) and _commutes(b, r.name)):
                    continue
                first, second = (a, b) if _slot_key(a) < _slot_key(b) else (b, a)
                edge(first.name, second.name, f"slot on {r.name}")


def _commutes(p: PassDecl, name: str) -> bool:
    """Whether `p` draws onto `name` as a commutative writer."""
    return any(w.name == name and w.commutative for w in p.writes)


def _check_unordered(order: list[PassDecl], res: dict[str, ResourceInfo],
                     edges: dict[str, set[str]]) -> None:
    """Writers of one resource in one stage must be ordered (unless both commutative), and
    a reader must be ordered against every writer of its stage."""
    reach = Reachability(edges)
    ordered = reach.ordered
    stage = {p.name: p.stage for p in order}

    def before(a: str, b: str) -> bool:
        return stage[a] < stage[b] or b in reach.of(a)

    for r in res.values():
        writers = [p for p in order if r.name in p.written()]
        commutes = {p.name for p in writers
                    if any(w.name == r.name and w.commutative for w in p.writes)}
        readers = [p for p in order if any(x.name == r.name for x in p.reads) and p not in writers]
        for i, a in enumerate(writers):
            for b in writers[i + 1:]:
                if a.stage != b.stage or ordered(a.name, b.name):
                    continue
                if a.name in commutes and b.name in commutes:
                    continue
                version = 1 + sum(1 for w in writers if before(w.name, a.name)
                                  and before(w.name, b.name))
                raise FrameGraphError(
                    f"unordered writers: passes {a.name!r} and {b.name!r} both write "
                    f"{version_label(r.name, version)} in stage "
                    f"{a.stage.name} with no after/before between them",
                    passes=(a.name, b.name), resource=r.name)
        for reader in readers:
            for w in writers:
                if w.stage == reader.stage and not ordered(w.name, reader.name):
                    raise FrameGraphError(
                        f"unordered reader: pass {reader.name!r} reads {r.name!r} in stage "
                        f"{reader.stage.name} while pass {w.name!r} writes it there, with no "
                        "after/before between them", passes=(reader.name, w.name),
                        resource=r.name)


def _cull(graph: FrameGraph, order: list[PassDecl], res: dict[str, ResourceInfo],
          missing: dict[str, dict[str, Read]]) -> list[PassDecl]:
    """Keep the passes the output's last version (or a side-effect pass) depends on."""
    writers: dict[str, list[str]] = {n: [] for n in res}
    read_version: dict[tuple[str, str], int] = {}  # (pass, resource) -> writers before it
    write_index: dict[tuple[str, str], int] = {}
    for p in order:
        for r in p.reads:
            if r.name in res:
                read_version[(p.name, r.name)] = len(writers[r.name])
        for n in p.written():
            write_index[(p.name, n)] = len(writers[n])
            writers[n].append(p.name)
    by_name = {p.name: p for p in order}
    needed: set[str] = set()
    stack = [writers[graph.output][-1]] + [p.name for p in order if p.side_effect]
    while stack:
        name = stack.pop()
        if name in needed:
            continue
        needed.add(name)
        p = by_name[name]
        for r in p.reads:
            v = read_version.get((name, r.name), 0)
            if v > 0:
                stack.append(writers[r.name][v - 1])
        for n in p.written():
            i = write_index[(name, n)]
            if i > 0:
                stack.append(writers[n][i - 1])
    return [p for p in order if p.name in needed]


@dataclass(slots=True)
class _Segment:
    """Consecutive versions of a resource that live in one texture (drawn onto in place)."""

    resource: str
    labels: list[str]
    first: int
    last: int
    physical: int = -1
    persistent: bool = False
    output: bool = False
    read_by: list[tuple[str, str]] = field(default_factory=list)  # (pass, resource)
    written_by: list[tuple[str, str]] = field(default_factory=list)


def _versions(live: list[PassDecl], res: dict[str, ResourceInfo],
              missing: dict[str, dict[str, Read]]) -> tuple[dict[str, PassIO], list[_Segment]]:
    """Per pass the version it reads and writes of each resource; textures as segments."""
    io: dict[str, PassIO] = {}
    version: dict[str, int] = {n: 0 for n in res}
    current: dict[str, _Segment] = {}
    segments: list[_Segment] = []
    for info in res.values():
        info.writers, info.readers = [], []
    for i, p in enumerate(live):
        pio = io[p.name] = PassIO(missing=dict(missing.get(p.name, {})))
        for r in p.reads:
            if r.name not in res:
                continue
            pio.reads[r.name] = version_label(r.name, version[r.name]) \
                if version[r.name] else r.name
            res[r.name].readers.append(p.name)
            seg = current.get(r.name)
            if seg is not None:
                seg.last = max(seg.last, i)
                seg.read_by.append((p.name, r.name))
        for n in p.written():
            info = res[n]
            version[n] += 1
            label = version_label(n, version[n])
            pio.writes[n] = label
            info.writers.append(p.name)
            ping_pong = n in pio.reads and info.shape != "buffer"
            seg = current.get(n)
            if info.shape == "buffer" or info.kind == "imported":
                continue
            if seg is None or ping_pong:
                seg = _Segment(n, [label], i, i, persistent=info.kind == "persistent")
                segments.append(seg)
                current[n] = seg
            else:
                seg.labels.append(label)
                seg.last = i
            seg.written_by.append((p.name, n))
    out = [s for s in segments if res[s.resource].kind == "output"]
    if out:
        out[-1].last = len(live)
        out[-1].output = True
    for info in res.values():
        uses = [i for i, p in enumerate(live) if p.name in info.writers or p.name in info.readers]
        info.first, info.last = (min(uses), max(uses)) if uses else (0, 0)
        if info.kind == "output":
            info.last = len(live)
    return io, segments


def _alias(segments: list[_Segment], res: dict[str, ResourceInfo], enabled: bool = True) -> list:
    """Give transient segments with disjoint lifetimes and equal shape one shared texture
    (with `enabled` False, every segment its own)."""
    physical: list[Physical] = []
    busy_until: list[int] = []
    shareable: list[bool] = []
    for seg in sorted(segments, key=lambda s: (s.first, s.labels[0])):
        r = res[seg.resource]
        target = r.target
        filt = target.filter if isinstance(target, Target) else "linear"
        key = (r.format, r.size, filt, r.shape, r.layers, r.mips)
        slot = -1
        transient = enabled and not seg.persistent and not seg.output
        if transient:
            for p in physical:
                if (p.format, p.size, p.filter, p.shape, p.layers, p.mips) == key \
                        and busy_until[p.index] < seg.first and shareable[p.index]:
                    slot = p.index
                    break
        if slot < 0:
            slot = len(physical)
            physical.append(Physical(slot, r.format, r.size, filt, [], r.shape, r.layers, r.mips))
            busy_until.append(-1)
            shareable.append(transient)
        physical[slot].resources += seg.labels
        busy_until[slot] = seg.last
        seg.physical = slot
        if r.physical < 0:
            r.physical = slot
    return physical


def _assign_units(passes: list[PassDecl], io: dict[str, PassIO], res: dict[str, ResourceInfo],
                  max_units: int) -> dict[str, dict[str, int]]:
    """Give each sampled texture of each pass its own unit, reusing a texture's last unit."""
    units: dict[str, dict[str, int]] = {}
    last_unit: dict[object, int] = {}
    for p in passes:
        pio = io[p.name]
        sampled = [r.name for r in p.reads
                   if (r.name in res and res[r.name].shape != "buffer") or r.name in pio.missing]
        if len(sampled) > max_units:
            raise FrameGraphError(
                f"pass {p.name!r} samples {len(sampled)} textures but only {max_units} texture "
                f"units exist (GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS): " + ", ".join(sampled),
                passes=(p.name,))

        def key(name: str, pio: PassIO = pio) -> object:
            if name in pio.missing:
                return ("default", name)
            phys = pio.read_physical.get(name, -1)
            return ("physical", phys) if phys >= 0 else ("imported", name)

        taken: dict[str, int] = {}
        used: set[int] = set()
        for name in sampled:  # first keep units a texture already had, so fewer rebinds
            u = last_unit.get(key(name))
            if u is not None and u < max_units and u not in used:
                taken[name] = u
                used.add(u)
        free = (u for u in range(max_units) if u not in used)
        for name in sampled:
            if name not in taken:
                taken[name] = next(free)
        units[p.name] = {n: taken[n] for n in sampled}
        last_unit.update({key(n): u for n, u in taken.items()})
    return units
