"""What a mod's system writes into the components the engine cannot do without is checked.

Before each call of a mod's system the app copies the few small components listed in
`GUARDED` (the camera and the sun; systems.sph adds its water emitters) and the clock's
numbers; after the call each must still be there (where `required`) and hold finite
numbers of the kind it held before (a 3-tuple stays a 3-tuple of numbers). `check` names
the first violation (component, field, entity), `restore` puts the copies back so that the
frame still renders, and the app drops the mod with that report.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from numbers import Real
from typing import TYPE_CHECKING, Any

import esper

from engine.components import Camera, Sun

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["GUARDED", "guard_component", "Saved", "save", "check", "restore"]

GUARDED: dict[type, bool] = {Camera: True, Sun: True}  # component -> must stay present
_CLOCK = ("tick", "dt", "rate_hz", "accumulator", "max_ticks", "dropped_s")


def guard_component(cls: type, required: bool = False) -> None:
    """Check data-only dataclass `cls` after every mod system call; `required`: an entity
    that had it must keep it."""
    GUARDED[cls] = required


@dataclass(slots=True)
class Saved:
    """Copies of the guarded components (class, entity, copy) and of the clock's numbers."""

    components: list[tuple[type, int, Any]]
    clock: Any
    clock_values: tuple[Any, ...]


def save(app: App) -> Saved:
    """Copy what `check` compares and `restore` puts back (a few small dataclasses)."""
    comps: list[tuple[type, int, Any]] = []
    for cls in GUARDED:
        found: list[tuple[int, Any]] = esper.get_component(cls)
        comps += [(cls, ent, copy.copy(c)) for ent, c in found]
    return Saved(comps, app.clock, tuple(getattr(app.clock, k) for k in _CLOCK))


def _bad_value(saved: object, value: object) -> str | None:
    """Why `value` cannot replace `saved` (a number stays a finite number, a tuple of
    numbers keeps its length), or None."""
    if isinstance(saved, Real) and not isinstance(saved, bool):
        if not isinstance(value, Real) or isinstance(value, bool):
            return f"{value!r} is not a number"
        return None if math.isfinite(value) else f"{value!r} is not finite"
    if isinstance(saved, tuple) and saved and all(isinstance(v, Real) for v in saved):
        if not isinstance(value, tuple | list) or len(value) != len(saved):
            return f"{value!r} is not {len(saved)} numbers"
        for v in value:
            if not isinstance(v, Real) or isinstance(v, bool) or not math.isfinite(v):
                return f"{tuple(value)!r} is not {len(saved)} finite numbers"
    return None


def check(app: App, saved: Saved) -> str | None:
    """The first guarded component or clock value the call broke, described; or None."""
    for cls, ent, before in saved.components:
        name = cls.__name__
        if not esper.entity_exists(ent) or not esper.has_component(ent, cls):
            if GUARDED.get(cls, False):
                return f"removed the {name} (entity {ent}), which the engine needs"
            continue
        comp: Any = esper.component_for_entity(ent, cls)
        for f in dataclasses.fields(before):
            why = _bad_value(getattr(before, f.name), getattr(comp, f.name, None))
            if why is not None:
                return f"wrote {name}.{f.name} (entity {ent}): {why}"
    if app.clock is not saved.clock:
        return "replaced app.clock"
    for key, before in zip(_CLOCK, saved.clock_values, strict=True):
        why = _bad_value(before, getattr(app.clock, key, None))
        if why is None and key in ("dt", "rate_hz") and getattr(app.clock, key) <= 0:
            why = f"{getattr(app.clock, key)!r} is not positive"
        if why is not None:
            return f"wrote app.clock.{key}: {why}"
    return None


def restore(app: App, saved: Saved) -> None:
    """Put the copies back: into the live components, onto entities that lost them, into
    entities marked for deletion (kept), or onto a new entity where one is gone."""
    dead: set[int] = getattr(esper, "_dead_entities", set())
    reborn: dict[int, int] = {}  # entity deleted for good -> the one holding its copies
    for cls, ent, before in saved.components:
        if GUARDED.get(cls, False):
            dead.discard(ent)  # delete_entity only marked it: it lives on
            if ent in reborn or not esper.entity_exists(ent):
                if ent not in reborn:
                    reborn[ent] = esper.create_entity()
                esper.add_component(reborn[ent], copy.copy(before))
                continue
        elif not esper.entity_exists(ent):
            continue
        if not esper.has_component(ent, cls):
            esper.add_component(ent, copy.copy(before))
            continue
        comp: Any = esper.component_for_entity(ent, cls)
        for f in dataclasses.fields(before):
            setattr(comp, f.name, getattr(before, f.name))
    app.clock = saved.clock
    for key, value in zip(_CLOCK, saved.clock_values, strict=True):
        setattr(app.clock, key, value)
