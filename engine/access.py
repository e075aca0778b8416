"""Typed app resources and the access check: systems touch only what they declared.

`Resources` is the app's resource table; its keys are classes (`app.resources[FrameData]`).
With checks on (the test suite turns them on), esper's query and mutation functions and
the resource table consult the system that is running: a system that reads or writes a
component or resource type missing from its `reads`/`writes` raises `AccessError`
naming the system and the type. A frame-graph pass may touch no ECS data at all: the
system that owns it hands over what it needs in `run()`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar, overload

import esper

from engine.errors import TerraError

__all__ = ["AccessError", "Resources", "enable_checks", "checking", "unchecked", "checks_enabled"]


class AccessError(TerraError):
    """A system or pass touched a component or resource type it did not declare."""


class _Scope:
    def __init__(self, who: str, reads: set[type], writes: set[type]) -> None:
        self.who = who
        self.reads = reads | writes
        self.writes = writes


_stack: list[_Scope | None] = []
_enabled = False


def checks_enabled() -> bool:
    """True once `enable_checks()` ran (in tests)."""
    return _enabled


def _check(kind: type, write: bool) -> None:
    if not _stack or _stack[-1] is None:
        return
    scope = _stack[-1]
    allowed = scope.writes if write else scope.reads
    if kind not in allowed:
        verb = "writes" if write else "reads"
        raise AccessError(f"{scope.who} {verb} {kind.__name__} but does not declare it in "
                          f"{'writes' if write else 'reads or writes'}")


@contextmanager
def checking(who: str, reads: tuple[type, ...] = (), writes: tuple[type, ...] = ()) -> Iterator[None]:
    """Within the block, ECS and resource access is limited to the declared types."""
    if not _enabled:
        yield
        return
    _stack.append(_Scope(who, set(reads), set(writes)))
    try:
        yield
    finally:
        _stack.pop()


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
        if isinstance(key, type):
            _check(key, False)
        value: R = super().__getitem__(key)  # type: ignore[assignment]  # set under its class
        return value

    @overload  # type: ignore[override]  # typed by the key's class, unlike dict.get
    def get(self, key: type[R]) -> R | None: ...
    @overload
    def get(self, key: type[R], default: R) -> R: ...

    def get(self, key: type[R], default: R | None = None) -> R | None:
        if isinstance(key, type):
            _check(key, False)
        value: R | None = super().get(key, default)  # type: ignore[assignment]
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
        return fn(*args, **kwargs)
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
