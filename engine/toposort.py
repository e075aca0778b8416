"""Deterministic topological sort shared by the schedule and the frame graph."""

from __future__ import annotations

import heapq
from collections.abc import Mapping, Sequence, Set

__all__ = ["CycleError", "toposort", "Reachability"]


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


class Reachability:
    """Which nodes each node reaches along `edges` (a -> b), computed on demand and cached.

    The edges must be acyclic (sort them with `toposort` first).
    """

    def __init__(self, edges: Mapping[str, Set[str]]) -> None:
        self.edges = edges
        self.cache: dict[str, set[str]] = {}

    def of(self, node: str) -> set[str]:
        """Every node reachable from `node` (not including itself unless on a cycle)."""
        if node not in self.cache:
            self.cache[node] = set()
            for m in self.edges.get(node, ()):
                self.cache[node] |= {m} | self.of(m)
        return self.cache[node]

    def ordered(self, a: str, b: str) -> bool:
        """True when one of `a` and `b` reaches the other."""
        return b in self.of(a) or a in self.of(b)
