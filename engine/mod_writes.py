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
import functools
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
    """The guarded components as they were (class, entity, the object, its field values)
    and the clock's numbers."""

    components: list[tuple[type, int, Any, tuple[Any, ...]]]
    clock: Any
    clock_values: tuple[Any, ...]


@functools.cache
def _fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def save(app: App) -> Saved:
    """Note what `check` compares and `restore` puts back (a few small dataclasses)."""
    comps: list[tuple[type, int, Any, tuple[Any, ...]]] = []
    for cls in GUARDED:
        names = _fields(cls)
        found: list[tuple[int, Any]] = esper.get_component(cls)
        comps += [(cls, ent, c, tuple([getattr(c, n) for n in names])) for ent, c in found]
    return Saved(comps, app.clock, tuple([getattr(app.clock, k) for k in _CLOCK]))


def _number(v: object) -> bool:
    t = type(v)
    return t is float or t is int or (isinstance(v, Real) and t is not bool)


def _bad_value(saved: object, value: object) -> str | None:
    """Why `value` cannot replace `saved` (a number stays a finite number, a tuple of
    numbers keeps its length), or None."""
    if value is saved:
        return None
    if _number(saved):
        if not _number(value):
            return f"{value!r} is not a number"
        return None if math.isfinite(value) else f"{value!r} is not finite"  # type: ignore[arg-type]
    if isinstance(saved, tuple) and saved and all(_number(v) for v in saved):
        if not isinstance(value, tuple | list) or len(value) != len(saved):
            return f"{value!r} is not {len(saved)} numbers"
        if not all(_number(v) and math.isfinite(v) for v in value):
            return f"{tuple(value)!r} is not {len(saved)} finite numbers"
    return None


def check(app: App, saved: Saved) -> str | None:
    """The first guarded component or clock value the call broke, described; or None."""
    for cls, ent, _, before in saved.components:
        name = cls.__name__
        if not esper.entity_exists(ent) or not esper.has_component(ent, cls):
            if GUARDED.get(cls, False):
                return f"removed the {name} (entity {ent}), which the engine needs"
            continue
        comp: Any = esper.component_for_entity(ent, cls)
        for field, old in zip(_fields(cls), before, strict=True):
            why = _bad_value(old, getattr(comp, field, None))
            if why is not None:
                return f"wrote {name}.{field} (entity {ent}): {why}"
    if app.clock is not saved.clock:
        return "replaced app.clock"
    for key, old in zip(_CLOCK, saved.clock_values, strict=True):
        why = _bad_value(old, getattr(app.clock, key, None))
        if why is None and key in ("dt", "rate_hz") and getattr(app.clock, key) <= 0:
            why = f"{getattr(app.clock, key)!r} is not positive"
        if why is not None:
            return f"wrote app.clock.{key}: {why}"
    return None


def _put(comp: Any, cls: type, values: tuple[Any, ...]) -> Any:
    for field, value in zip(_fields(cls), values, strict=True):
        setattr(comp, field, value)
    return comp


def restore(app: App, saved: Saved) -> None:
    """Put the values back: into the live components, onto entities that lost them, into
    entities marked for deletion (kept), or onto a new entity where one is gone."""
    dead: set[int] = getattr(esper, "_dead_entities", set())
    reborn: dict[int, int] = {}  # entity deleted for good -> the one holding its copies
    for cls, ent, obj, values in saved.components:
        if GUARDED.get(cls, False):
            dead.discard(ent)  # delete_entity only marked it: it lives on
            if ent in reborn or not esper.entity_exists(ent):
                if ent not in reborn:
                    reborn[ent] = esper.create_entity()
                esper.add_component(reborn[ent], _put(copy.copy(obj), cls, values))
                continue
        elif not esper.entity_exists(ent):
            continue
        if not esper.has_component(ent, cls):
            esper.add_component(ent, _put(copy.copy(obj), cls, values))
            continue
        _put(esper.component_for_entity(ent, cls), cls, values)
    app.clock = saved.clock
    for key, value in zip(_CLOCK, saved.clock_values, strict=True):
        setattr(app.clock, key, value)
