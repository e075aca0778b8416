"""Mods: functions `mod(app)` that add systems, settings and frame-graph passes.

Mods are found through the entry-point group `terra.mods` and through files
given on the command line (`--mod path/to/file.py`, which must define
`mod(app)`). A mod that fails to import, raises while registering, breaks the
schedule (a cycle, an ambiguity), breaks the frame graph (at start or when a setting
recompiles it), fails to build a shader, raises in one of its systems or passes, its
state hash or its teardown, raises `SystemExit` or `KeyboardInterrupt` (`ModExit`), or
runs past its time budget (setting `mods.budget_ms` per system or pass call, ten times
that for import, registration and building a pass) is dropped with a `ModReport` naming
it; the engine keeps running without it. With strict mods (`--strict-mods`) the app
raises `ModFailure` instead. A mod that will not stop ends the process once the hard
limit `mods.hard_limit_s` has passed after its budget (engine.watchdog).

The `mods` settings are the watchdog's own: they are read once, before the first mod
runs (`mod_limits`), so a mod that changes them changes nothing, and a recording's
values for them are never applied (`SAFETY_SETTINGS`).

A mod loaded from a file is remembered in `app.mod_files`, so that a changed file can be
loaded again while the app runs (engine.hot_reload, `App.replace_mod`).
"""

from __future__ import annotations

import functools
import importlib.util
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING

from engine.errors import TerraError
from engine.file_signature import signature
from engine.settings import SettingsGroup, setting
from engine.watchdog import HARD_FLOOR_S, Limits, ModCall

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["ENTRY_POINT_GROUP", "load_mods", "apply_mod", "mod_budget", "mod_limits",
           "mod_call", "DEFAULT_BUDGET_MS", "DEFAULT_HARD_LIMIT_S", "SAFETY_SETTINGS",
           "ModSettings", "ModReport", "ModFailure", "ReloadFailed", "load_file"]

ENTRY_POINT_GROUP = "terra.mods"
DEFAULT_BUDGET_MS = 500.0  # per call of a mod's system; headless CPU rendering is slow
LOAD_BUDGET_FACTOR = 10  # import, registration and building a pass: ten calls' worth
DEFAULT_HARD_LIMIT_S = 5.0  # after the budget, until a mod that will not stop ends the process
SAFETY_SETTINGS = "mods"  # the settings group a recording never sets


@dataclass(slots=True)
class ModReport:
    """A mod that failed: its name, where (import, registration, schedule, system or pass
    name, frame graph) and why, and the first tick it no longer ran."""

    name: str
    stage: str
    message: str
    tick: int = 0

    @property
    def cause(self) -> str:
        """The message on one line (a shader's log has several)."""
        return " | ".join(line.strip() for line in self.message.splitlines() if line.strip())

    def __str__(self) -> str:
        return f"mod {self.name!r} failed at {self.stage}: {self.cause}; running without it"


class ModFailure(TerraError):
    """A mod failed while mods are strict (`--strict-mods`); `report` says which and why."""

    def __init__(self, report: ModReport) -> None:
        super().__init__(f"mod {report.name!r} failed at {report.stage}: {report.cause}")
        self.report = report


class ReloadFailed(TerraError):
    """A changed mod failed to load again; `report` says where. The previous version runs."""

    def __init__(self, report: ModReport) -> None:
        super().__init__(f"mod {report.name!r} failed at {report.stage}: {report.cause}")
        self.report = report


@dataclass(slots=True)
class ModSettings(SettingsGroup):
    """The watchdog over mods (read once, before any mod runs: see `mod_limits`)."""

    group = "mods"
    budget_ms: float = setting(DEFAULT_BUDGET_MS, "milliseconds a mod's system or pass may take "
                               "per call (import and mod(app): ten times that); 0: no budget "
                               "(the hard limit still applies)", range=(0.0, 600_000.0))
    hard_limit_s: float = setting(DEFAULT_HARD_LIMIT_S, "seconds a mod's call may run on past "
                                  "its budget before the process ends (exit status 3)",
                                  range=(HARD_FLOOR_S, 86_400.0))


def mod_limits(app: App) -> Limits:
    """The app's watchdog limits: settings `mods.budget_ms` and `mods.hard_limit_s` as they
    were the first time this was asked (before any mod ran); later changes do nothing."""
    limits = getattr(app, "_mod_limits", None)
    if isinstance(limits, Limits):
        return limits
    settings = getattr(app, "settings", None)
    if settings is None:
        return Limits(DEFAULT_BUDGET_MS / 1000.0, DEFAULT_HARD_LIMIT_S)
    group = settings.add(ModSettings)
    limits = Limits(float(group.budget_ms) / 1000.0, float(group.hard_limit_s))
    app._mod_limits = limits
    return limits


def mod_budget(app: App) -> float:
    """Seconds a mod's system or pass may take per call (0: no budget), see `mod_limits`."""
    return mod_limits(app).budget_s


def mod_call(app: App, mod: str, what: str, factor: float = 1.0) -> ModCall:
    """The watchdog's scope for one call of mod `mod`'s code, named `what`."""
    return ModCall(mod, what, mod_limits(app), factor)


def apply_mod(app: App, name: str, fn: Callable[[App], None]) -> bool:
    """Run one mod's registration; what it adds (systems, passes, settings groups) belongs
    to it. False if it failed."""
    app.registering = app.graph.registering = name
    groups = set(app.settings.groups)
    try:
        with mod_call(app, name, f"mod {name!r} registration", LOAD_BUDGET_FACTOR):
            fn(app)
    except Exception as exc:
        failed: Exception | None = exc
    else:
        failed = None
    finally:
        app.registering = app.graph.registering = None
        app.mod_settings[name] = sorted(set(app.settings.groups) - groups)
    if failed is not None:
        app.drop_mod(name, "registration", f"{type(failed).__name__}: {failed}")
        return False
    return True


def load_mods(app: App, paths: Iterable[str | Path] = (), use_entry_points: bool = True) -> list[str]:
    """Load and apply mods from entry points and files; return the names that loaded."""
    mod_limits(app)  # registers the `mods` settings (--set mods.budget_ms applies) and reads them
    loaded = []
    candidates: list[tuple[str, Callable[[], Callable[[App], None]]]] = []
    if use_entry_points:
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            candidates.append((ep.name, ep.load))
    for path in paths:
        p = Path(path)
        app.mod_files[p.stem] = p.resolve()
        app.read_files[p.resolve()] = signature(p)  # before reading: an edit from now is seen
        candidates.append((p.stem, functools.partial(load_file, p)))
    for name, load in candidates:
        try:
            with mod_call(app, name, f"mod {name!r} import", LOAD_BUDGET_FACTOR):
                fn = load()
        except Exception as exc:
            app.drop_mod(name, "import", f"{type(exc).__name__}: {exc}")
            continue
        if apply_mod(app, name, fn):
            loaded.append(name)
    return loaded


def load_file(path: Path) -> Callable[[App], None]:
    """Import a mod file (afresh each call) and return its `mod` function."""
    if not path.is_file():
        raise FileNotFoundError(f"no mod file {path}")
    spec = importlib.util.spec_from_file_location(f"terra_mod_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    fn = getattr(module, "mod", None)
    if not callable(fn):
        raise AttributeError(f"{path} defines no function mod(app)")
    return fn
