"""Systems and the schedule that orders them by name.

A system declares its phase, the component and resource types it reads and writes, and
`after=` / `before=` constraints against other systems by name. `resolve()` turns a set
of systems into one deterministic order: phases in enum order, and inside a phase a
topological sort whose ties are broken by name -- the frame graph's rule for passes, so
neither depends on the order in which plugins registered. A constraint naming a system
that is not registered is ignored (a debug log note), so a plugin never checks what else
is loaded; cycles are errors naming the systems. `ambiguities()` lists the systems of one
phase that touch a type, one of them writing it, with no order between them; the app
checks them at start.
"""

from __future__ import annotations

import enum
import logging
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, ClassVar

from engine.errors import TerraError
from engine.toposort import CycleError, Reachability, toposort

if TYPE_CHECKING:
    import numpy as np

    from engine.app import App

__all__ = ["Phase", "System", "ScheduleError", "resolve", "ambiguities"]

log = logging.getLogger(__name__)


class Phase(enum.IntEnum):
    """When a system runs: SIM systems every fixed tick, RENDER systems every frame."""

    SIM = 0
    RENDER = 1


class ScheduleError(TerraError):
    """A schedule cannot be resolved: unknown system name, duplicate, or a cycle.

    `systems` names the systems at fault, so the app can tell which mod broke it.
    """

    def __init__(self, message: str, systems: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.systems = systems


class System:
    """Base class of every engine system.

    Subclasses set `name` (unique), `phase`, `reads`/`writes` (component
    types), and `after`/`before` (system names). `run` is called once per
    fixed tick (SIM, `dt` is the tick length) or once per frame (RENDER, `dt`
    is the frame time).
    """

    name: ClassVar[str] = ""
    phase: ClassVar[Phase] = Phase.SIM
    # class attributes a system may also set per instance (a plugin's placement, sources)
    reads: tuple[type, ...] = ()
    writes: tuple[type, ...] = ()
    after: tuple[str, ...] = ()
    before: tuple[str, ...] = ()
    _owner: str | None = None

    @property
    def owner(self) -> str | None:
        """The mod that added this system (None: the engine's); set on registration."""
        return self._owner

    @owner.setter
    def owner(self, value: str | None) -> None:
        # fixed once a mod owns it: a mod's system cannot pass for the engine's, whose
        # failures are not caught, or for another mod's
        if self._owner is not None and value != self._owner:
            raise AttributeError(f"system {self.name!r} belongs to mod {self._owner!r}; "
                                 "its owner cannot change")
        self._owner = value

    def setup(self, app: App) -> None:
        """Prepare resources once before the first tick (default: nothing)."""

    def run(self, app: App, dt: float) -> None:
        """Do this system's work for one tick or frame."""

    def state_hash(self, app: App) -> bytes | None:
        """Bytes describing this system's simulation state for replay checks, or None."""
        return None

    def snapshot(self, app: App) -> dict[str, np.ndarray] | None:
        """This system's simulation state as named arrays (`Component.field`), or None.

        A system with a `state_hash` provides one so that a replay can seek: restoring it
        into a freshly built app and running on gives the same hashes (engine.snapshot).
        """
        return None

    def restore(self, app: App, state: dict[str, np.ndarray]) -> None:
        """Take back the arrays `snapshot` returned (in an app built the same way)."""

    def teardown(self, app: App) -> None:
        """Release resources when the app closes (default: nothing)."""

    def mod_dropped(self, app: App, mod: str) -> None:
        """React to a mod being dropped, e.g. re-declare passes without its parts."""

    def __repr__(self) -> str:
        return f"<system {self.name!r} {self.phase.name}>"


def resolve(systems: Sequence[System]) -> list[System]:
    """Return `systems` in one deterministic run order honouring phases and constraints.

    Raises ScheduleError naming the systems for duplicate names, constraints that
    contradict the phase order, and cycles. A constraint on a system that is not
    registered imposes nothing.
    """
    by_name: dict[str, System] = {}
    for system in systems:
        if not system.name:
            raise ScheduleError(f"system {type(system).__name__} has no name")
        if system.name in by_name:
            raise ScheduleError(f"two systems are named {system.name!r}", (system.name,))
        by_name[system.name] = system

    edges: dict[str, set[str]] = {name: set() for name in by_name}  # a -> b: a runs before b
    for system in systems:
        for other, first, second in _constraints(system):
            if other not in by_name:
                log.debug("system %r: %s %r is not registered; ignored", system.name,
                          "after" if second == system.name else "before", other)
                continue
            a, b = by_name[first], by_name[second]
            if a.phase > b.phase:
                raise ScheduleError(
                    f"system {first!r} ({a.phase.name}) cannot run before "
                    f"{second!r} ({b.phase.name}): phases run in the order "
                    + ", ".join(p.name for p in Phase), (first, second)
                )
            if a.phase == b.phase:
                edges[first].add(second)

    order: list[System] = []
    for phase in Phase:
        names = sorted(s.name for s in systems if s.phase == phase)
        try:
            order.extend(by_name[n] for n in toposort(names, edges))
        except CycleError as exc:
            raise ScheduleError("systems form a cycle: " + " -> ".join(exc.cycle),
                                tuple(exc.cycle)) from None
    return order


def _constraints(system: System) -> Iterable[tuple[str, str, str]]:
    """Yield (other, first, second) for each constraint of `system`."""
    for other in system.after:
        yield other, other, system.name
    for other in system.before:
        yield other, system.name, other


def ambiguities(systems: Sequence[System]) -> list[tuple[str, str, str]]:
    """Pairs of systems of one phase that touch a component type, at least one writing it,
    with no `after`/`before` path between them: their relative order is only the name
    tie-break, which nobody chose and a renamed or added system silently changes.

    Returns (first, second, component name) triples, sorted.
    """
    names = [s.name for s in systems]
    succ: dict[str, set[str]] = {n: set() for n in names}
    for s in systems:
        for _other, first, second in _constraints(s):
            if first in succ and second in succ:
                succ[first].add(second)
    reach = Reachability(succ)

    out: set[tuple[str, str, str]] = set()
    for i, a in enumerate(systems):
        for b in systems[i + 1:]:
            if a.phase != b.phase:
                continue
            shared = (set(a.writes) & (set(b.writes) | set(b.reads))) | (set(b.writes) & set(a.reads))
            if shared and not reach.ordered(a.name, b.name):
                first, second = sorted((a.name, b.name))
                out |= {(first, second, c.__name__) for c in shared}
    return sorted(out)
