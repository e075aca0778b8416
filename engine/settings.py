"""Typed feature settings: one dataclass per feature, edited by key (`bloom.intensity`).

A feature defines its settings as a dataclass with a class attribute `group` and fields
made by `setting(default, help, range=..., choices=...)`; `app.settings.add(Cls)`
registers it and returns the live instance (also stored as `app.resources[Cls]`). The
CLI's `--set KEY=VALUE`, replay files and the graphics menu all go through
`Settings.set`, which parses and validates the value and names the valid choices when
it is wrong. A group with an `enabled` field switches its feature's passes on and off.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, TypeVar

from engine.errors import TerraError
from engine.numbers import parse_float, parse_int

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = ["setting", "SettingsError", "SettingInfo", "Settings", "SettingsGroup", "SettingValue"]

T = TypeVar("T")
G = TypeVar("G", bound="DataclassInstance")  # a settings dataclass
SettingValue = bool | int | float | str  # what a setting holds (its field's type)
_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


class SettingsError(TerraError):
    """A settings key or value is wrong; the message names the valid keys or values."""


class SettingsGroup:
    """Base of a feature's settings dataclass; subclasses set `group` (the key prefix)."""

    group: ClassVar[str] = ""

    def check(self) -> str | None:
        """What is wrong with the fields taken together (one range above another), or None.

        Each field is already in its own range; `Settings` refuses a change that makes
        this return a message and leaves the settings as they were."""
        return None


def setting(default: T, help: str, *, range: tuple[float, float] | None = None,
            choices: tuple[str, ...] | None = None) -> T:
    """A dataclass field for a setting: default, one-line help, numeric range or choices."""
    return dataclasses.field(default=default,
                             metadata={"help": help, "range": range, "choices": choices})


@dataclass(frozen=True, slots=True)
class SettingInfo:
    """One setting as listed by `terra settings`."""

    key: str
    type: str
    default: SettingValue
    value: SettingValue
    help: str
    range: tuple[float, float] | None
    choices: tuple[str, ...] | None

    def to_dict(self) -> dict[str, object]:
        """Plain data for JSON."""
        return {"key": self.key, "type": self.type, "default": self.default, "value": self.value,
                "help": self.help, "range": list(self.range) if self.range else None,
                "choices": list(self.choices) if self.choices else None}


def _type_name(f: dataclasses.Field) -> str:
    t = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    return {"bool": "bool", "int": "int", "float": "float", "str": "str"}.get(t, t)


def parse_value(key: str, kind: str, text: object, f: dataclasses.Field) -> SettingValue:
    """Parse `text` (a string, or a value already typed) as setting `key` of type `kind`."""
    choices, rng = f.metadata.get("choices"), f.metadata.get("range")
    raw = str(text).strip()
    value: SettingValue
    if kind == "bool":
        if isinstance(text, bool):
            value = text
        elif raw.lower() in _TRUE | _FALSE:
            value = raw.lower() in _TRUE
        else:
            raise SettingsError(f"{key}: expected true or false, got {raw!r}")
    elif kind in ("int", "float"):
        try:
            if isinstance(text, int | float) and not isinstance(text, bool):  # already typed
                if kind == "int" and not isinstance(text, int):
                    raise ValueError(raw)
                value = float(text) if kind == "float" else text
            else:
                value = parse_int(raw) if kind == "int" else parse_float(raw, nonfinite=True)
        except ValueError:
            raise SettingsError(f"{key}: expected {'an integer' if kind == 'int' else 'a number'}"
                                f", got {raw!r}") from None
        if not math.isfinite(value):
            raise SettingsError(f"{key}: expected a finite number, got {raw!r}")
        if rng is not None and not (rng[0] <= value <= rng[1]):
            raise SettingsError(f"{key}: {value} is out of range [{rng[0]}, {rng[1]}]")
    else:
        value = raw
    if choices is not None and value not in choices:
        raise SettingsError(f"{key}: {raw!r} is not one of: {', '.join(choices)}")
    return value


def _default(key: str, f: dataclasses.Field) -> SettingValue:
    default = f.default
    if not isinstance(default, bool | int | float | str):
        raise SettingsError(f"{key}: a setting's default is a bool, int, float or str "
                            f"(declare it with setting()), not {default!r}")
    return default


class Settings:
    """Every registered settings group of an app, addressed by `group.field` keys."""

    def __init__(self) -> None:
        self.groups: dict[str, DataclassInstance] = {}  # group -> its settings instance
        self.pending: dict[str, object] = {}  # overrides for groups not registered yet
        self.changed: dict[str, SettingValue] = {}  # key -> value set away from the default
        self.listeners: list[Callable[[str, SettingValue], None]] = []

    def add(self, cls: type[G]) -> G:
        """Register settings dataclass `cls` (or return the instance already registered)."""
        group = getattr(cls, "group", "")
        if not group or not dataclasses.is_dataclass(cls):
            raise SettingsError(f"{cls.__name__}: a settings class is a dataclass with a group")
        if group in self.groups:
            existing = self.groups[group]
            if type(existing) is not cls or not isinstance(existing, cls):
                raise SettingsError(f"settings group {group!r} is registered twice "
                                    f"({type(existing).__name__} and {cls.__name__})")
            return existing
        inst = cls()
        self.groups[group] = inst
        if getattr(inst, "enabled", True) is False:  # off by default: tell the listeners
            for listener in self.listeners:
                listener(f"{group}.enabled", False)
        waiting = {k: self.pending.pop(k) for k in [k for k in self.pending
                                                    if k.split(".", 1)[0] == group]}
        if waiting:
            self.set_many(waiting)
        return inst

    def remove(self, group: str) -> None:
        """Forget settings group `group` and its changes (the mod that added it was dropped)."""
        self.groups.pop(group, None)
        for key in [k for k in self.changed if k.split(".", 1)[0] == group]:
            del self.changed[key]

    def get(self, cls: type[T]) -> T:
        """The registered instance of settings class `cls`."""
        inst = self.groups.get(getattr(cls, "group", ""))
        if not isinstance(inst, cls):
            raise SettingsError(f"settings {cls.__name__} are not registered")
        return inst

    def _field(self, key: str) -> tuple[DataclassInstance, dataclasses.Field]:
        group, _, name = key.partition(".")
        inst = self.groups.get(group)
        fields = {f.name: f for f in dataclasses.fields(inst)} if inst is not None else {}
        if inst is None or name not in fields:
            raise SettingsError(f"unknown setting {key!r} (known: {', '.join(self.keys())})")
        return inst, fields[name]

    def set(self, key: str, value: object) -> SettingValue:
        """Parse, validate and apply one setting; tell the listeners. Returns the value."""
        return self.set_many({key: value})[key]

    def set_many(self, items: Mapping[str, object]) -> dict[str, SettingValue]:
        """Parse and apply several settings together, then check each group they touch as a
        whole (`SettingsGroup.check`), so the order of related keys does not matter. A
        refused value or combination leaves every setting as it was (SettingsError);
        otherwise the listeners hear of each change. Returns the parsed values."""
        undo: list[tuple[DataclassInstance, str, object]] = []
        parsed: dict[str, tuple[dataclasses.Field, SettingValue]] = {}
        try:
            for key, value in items.items():
                inst, f = self._field(key)
                new = parse_value(key, _type_name(f), value, f)
                undo.append((inst, f.name, getattr(inst, f.name)))
                setattr(inst, f.name, new)
                parsed[key] = (f, new)
            for inst in {id(i): i for i, _, _ in undo}.values():
                problem = inst.check() if isinstance(inst, SettingsGroup) else None
                if problem:
                    raise SettingsError(problem)
        except SettingsError:
            for inst, name, old in reversed(undo):
                setattr(inst, name, old)
            raise
        for key, (f, new) in parsed.items():
            if new == f.default:
                self.changed.pop(key, None)
            else:
                self.changed[key] = new
            for listener in self.listeners:
                listener(key, new)
        return {key: new for key, (_, new) in parsed.items()}

    def value(self, key: str) -> SettingValue:
        """The current value of `key`."""
        inst, f = self._field(key)
        value: SettingValue = getattr(inst, f.name)
        return value

    def override(self, items: Mapping[str, object]) -> None:
        """Apply `key=value` overrides now where the group exists, else when it registers."""
        now = {k: v for k, v in items.items() if k.split(".", 1)[0] in self.groups}
        self.pending.update({k: v for k, v in items.items() if k not in now})
        if now:
            self.set_many(now)

    def check_pending(self) -> None:
        """Raise for overrides whose group no feature registered."""
        if self.pending:
            key = next(iter(self.pending))
            raise SettingsError(f"unknown setting {key!r} (known: {', '.join(self.keys())})")

    def keys(self) -> list[str]:
        """Every key, sorted."""
        return sorted(f"{g}.{f.name}" for g, inst in self.groups.items()
                      for f in dataclasses.fields(inst))

    def describe(self) -> list[SettingInfo]:
        """Every setting with its type, default, current value, help, range and choices."""
        out = []
        for key in self.keys():
            inst, f = self._field(key)
            out.append(SettingInfo(key, _type_name(f), _default(key, f), self.value(key),
                                   f.metadata.get("help", ""), f.metadata.get("range"),
                                   f.metadata.get("choices")))
        return out


def parse_assignments(items: list[str]) -> dict[str, str]:
    """`["bloom.enabled=false", ...]` as a dict; a malformed item is a SettingsError."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or "." not in key:
            raise SettingsError(f"--set {item!r}: expected KEY=VALUE with KEY like bloom.intensity")
        out[key.strip()] = value.strip()
    return out
