"""Typed app resources and the access check: systems touch only what they declared.

`Resources` is the app's resource table; its keys are classes (`app.resources[FrameData]`).
With checks on (the test suite turns them on), esper's query and mutation functions and
the resource table consult the system that is running: a system that reads or writes a
component or resource type missing from its `reads`/`writes` raises `AccessError`
naming the system and the type. A frame-graph pass may touch no ECS data at all: the
system that owns it hands over what it needs in `run()`.

Declared writes are enforced by write tracking: every component or resource of a type a
system declares only in `reads` is snapshotted when a query hands it out (its fields,
arrays and pyglm values copied, lists and dicts shallowly), and when the system returns a
changed field raises `AccessError` naming the system, the type and the field -- e.g.
`cam.position.y += 1` in a system with `reads=(Camera,)`. The copies cost time, so this
runs only with checks on (tests, or `enable_checks()` in a debugging session), never in
the demo.
"""

from __future__ import annotations

import enum
import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar, overload

import esper
import numpy as np

from engine.errors import TerraError

__all__ = ["AccessError", "Resources", "enable_checks", "checking", "unchecked", "checks_enabled"]


class AccessError(TerraError):
    """A system or pass touched a component or resource type it did not declare."""


class _Scope:
    def __init__(self, who: str, reads: set[type], writes: set[type]) -> None:
        self.who = who
        self.reads = reads | writes
        self.writes = writes
        self.read_only = reads - writes
        self.tracked: dict[int, tuple[object, dict[str, Any]]] = {}  # id -> (obj, snapshot)

    def track(self, value: Any, depth: int = 0) -> None:
        """Snapshot the read-only components or resources in a query's result."""
        kind = type(value)
        if kind in self.read_only:
            if id(value) not in self.tracked:
                self.tracked[id(value)] = (value, _snapshot(value))
        elif depth < 3 and kind in (list, tuple):
            for item in value:
                self.track(item, depth + 1)

    def check_writes(self) -> None:
        """Raise AccessError for the first field of a read-only object that changed."""
        for obj, before in self.tracked.values():
            after = _fields(obj)
            for name, old in before.items():
                if name not in after or not _same(old, after[name]):
                    raise AccessError(
                        f"{self.who} changes {type(obj).__name__}.{name} in place but "
                        f"declares {type(obj).__name__} only in reads; declare it in writes")
            for name in after.keys() - before.keys():
                raise AccessError(
                    f"{self.who} sets {type(obj).__name__}.{name} but declares "
                    f"{type(obj).__name__} only in reads; declare it in writes")


_IMMUTABLE = (int, float, complex, str, bytes, bool, type(None), enum.Enum, frozenset, type)


def _fields(obj: object) -> dict[str, Any]:
    """An object's attributes (instance dict and slots)."""
    out = dict(getattr(obj, "__dict__", {}))
    for cls in type(obj).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if name not in out and hasattr(obj, name) and not name.startswith("__"):
                out[name] = getattr(obj, name)
    return out


def _snapshot(obj: object) -> dict[str, Any]:
    """Per field: the value with a copy of what a write in place could change."""
    return {name: (value, _copy(value)) for name, value in _fields(obj).items()}


def _copy(value: Any) -> Any:
    """What `_same` compares against: arrays, pyglm values, lists, dicts and sets copied."""
    if isinstance(value, np.ndarray):
        return value.copy()
    if type(value).__module__ in ("glm", "pyglm"):
        return type(value)(value)
    if isinstance(value, list | dict | set | bytearray):
        return value.copy()
    return None


def _same(old: tuple[Any, Any], new: Any) -> bool:
    """Whether a field still holds what the snapshot saw (the same object, unchanged)."""
    value, copy = old
    if new is not value:
        return isinstance(value, _IMMUTABLE) and type(new) is type(value) and new == value
    if isinstance(value, np.ndarray):
        return (copy.shape == value.shape and copy.dtype == value.dtype
                and copy.tobytes() == value.tobytes())
    if isinstance(value, list):
        return len(copy) == len(value) and all(a is b for a, b in zip(copy, value, strict=True))
    if isinstance(value, dict):
        return copy.keys() == value.keys() and all(copy[k] is value[k] for k in copy)
    if copy is not None:
        return bool(copy == value)
    return True


_stack: list[_Scope | None] = []
_enabled = False


def checks_enabled() -> bool:
    """True once `enable_checks()` ran (in tests)."""
    return _enabled


def _check(kind: type, write: bool) -> _Scope | None:
    """Raise unless the running scope declares `kind`; return the scope (None: unchecked)."""
    if not _stack or _stack[-1] is None:
        return None
    scope = _stack[-1]
    allowed = scope.writes if write else scope.reads
    if kind not in allowed:
        verb = "writes" if write else "reads"
        raise AccessError(f"{scope.who} {verb} {kind.__name__} but does not declare it in "
                          f"{'writes' if write else 'reads or writes'}")
    return scope


def _current() -> _Scope | None:
    return _stack[-1] if _stack else None


@contextmanager
def checking(who: str, reads: tuple[type, ...] = (), writes: tuple[type, ...] = ()) -> Iterator[None]:
    """Within the block, ECS and resource access is limited to the declared types, and
    what is declared only in `reads` may not change (checked when the block ends)."""
    if not _enabled:
        yield
        return
    scope = _Scope(who, set(reads), set(writes))
    _stack.append(scope)
    try:
        yield
    finally:
        _stack.pop()
    scope.check_writes()  # not when the block raised: that error says more


@contextmanager
def unchecked() -> Iterator[None]:
    """Within the block nothing is checked (engine internals acting for no system)."""
    _stack.append(None)
    try:
        yield
    finally:
        _stack.pop()


R = TypeVar("R")


class Resources(dict[type, object]):
    """The app's resources, keyed by class; access is checked like components.

    `resources[Cls]` and `resources.get(Cls)` are typed as instances of `Cls`.
    """

    def __setitem__(self, key: type, value: object) -> None:
        if not isinstance(key, type):
            raise TypeError(f"resource keys are classes, not {key!r}")
        _check(key, True)
        super().__setitem__(key, value)

    def __getitem__(self, key: type[R]) -> R:
        value: R = super().__getitem__(key)  # type: ignore[assignment]  # set under its class
        if isinstance(key, type) and (scope := _check(key, False)) is not None:
            scope.track(value)
        return value

    @overload  # type: ignore[override]  # typed by the key's class, unlike dict.get
    def get(self, key: type[R]) -> R | None: ...
    @overload
    def get(self, key: type[R], default: R) -> R: ...

    def get(self, key: type[R], default: R | None = None) -> R | None:
        value: R | None = super().get(key, default)  # type: ignore[assignment]
        if isinstance(key, type) and (scope := _check(key, False)) is not None:
            scope.track(value)
        return value

    def setdefault(self, key: type[R], default: R) -> R:  # type: ignore[override]
        if key not in self:
            self[key] = default
        return self[key]

    def pop(self, key: type[R], *default: R) -> R:
        if isinstance(key, type):
            _check(key, True)
        value: R = super().pop(key, *default)  # type: ignore[assignment]
        return value


def _wrap_reads(fn: Callable[..., Any], first_type_arg: int) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        for kind in args[first_type_arg:]:
            if isinstance(kind, type):
                _check(kind, False)
        result = fn(*args, **kwargs)
        scope = _current()
        if scope is not None and scope.read_only:
            scope.track(result)
        return result
    return wrapper


def _wrap_add(fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(entity: int, component: Any, *args: Any, **kwargs: Any) -> Any:
        _check(type(component), True)
        return fn(entity, component, *args, **kwargs)
    return wrapper


def _wrap_create(fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(*components: Any) -> Any:
        for c in components:
            _check(type(c), True)
        return fn(*components)
    return wrapper


def _wrap_remove(fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(entity: int, kind: type, *args: Any, **kwargs: Any) -> Any:
        _check(kind, True)
        return fn(entity, kind, *args, **kwargs)
    return wrapper


def _wrap_delete(fn: Callable[..., Any], components_for: Callable[[int], Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(entity: int, *args: Any, **kwargs: Any) -> Any:
        if esper.entity_exists(entity):
            for c in components_for(entity):
                _check(type(c), True)
        return fn(entity, *args, **kwargs)
    return wrapper


def enable_checks() -> None:
    """Route esper's functions through the check (idempotent)."""
    global _enabled
    if _enabled:
        return
    _enabled = True
    components_for = esper.components_for_entity
    for name in ("get_component", "get_components"):
        setattr(esper, name, _wrap_reads(getattr(esper, name), 0))
    for name in ("component_for_entity", "has_component", "try_component", "has_components",
                 "try_components"):
        setattr(esper, name, _wrap_reads(getattr(esper, name), 1))
    esper.add_component = _wrap_add(esper.add_component)
    esper.create_entity = _wrap_create(esper.create_entity)
    esper.remove_component = _wrap_remove(esper.remove_component)
    esper.delete_entity = _wrap_delete(esper.delete_entity, components_for)
