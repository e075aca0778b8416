"""Deterministic topological sort shared by the schedule and the frame graph."""

from __future__ import annotations

import heapq
from collections.abc import Mapping, Sequence, Set

__all__ = ["CycleError", "toposort"]


class CycleError(Exception):
    """The nodes cannot be ordered; `cycle` is one closed path, first node repeated last."""

    def __init__(self, cycle: list[str]) -> None:
        super().__init__(" -> ".join(cycle))
        self.cycle = cycle


def toposort(names: Sequence[str], edges: Mapping[str, Set[str]]) -> list[str]:
    """Order `names` so every edge a -> b puts a first; ties keep the order of `names`.

    Edges to nodes outside `names` are ignored. Raises CycleError with one cycle.
    """
    rank = {n: i for i, n in enumerate(names)}
    indegree = dict.fromkeys(names, 0)
    for n in names:
        for m in edges.get(n, ()):
            if m in rank:
                indegree[m] += 1
    ready = [(rank[n], n) for n in names if indegree[n] == 0]
    heapq.heapify(ready)
    out: list[str] = []
    while ready:
        _, n = heapq.heappop(ready)
        out.append(n)
        for m in sorted((m for m in edges.get(n, ()) if m in rank), key=rank.__getitem__):
            indegree[m] -= 1
            if indegree[m] == 0:
                heapq.heappush(ready, (rank[m], m))
    if len(out) < len(names):
        done = set(out)
        raise CycleError(_find_cycle([n for n in names if n not in done], edges))
    return out


def _find_cycle(left: list[str], edges: Mapping[str, Set[str]]) -> list[str]:
    """One cycle among the nodes Kahn's algorithm could not place.

    Each of them still has a predecessor among them, so walking predecessors
    must come back to a node; that loop, reversed, is a cycle.
    """
    members = set(left)
    preds = {n: [m for m in left if n in edges.get(m, ())] for n in left}
    path: list[str] = []
    seen: dict[str, int] = {}
    node = left[0]
    while node not in seen:
        seen[node] = len(path)
        path.append(node)
        node = next(m for m in preds[node] if m in members)
    loop = path[seen[node]:]
    loop.reverse()
    return loop + [loop[0]]
