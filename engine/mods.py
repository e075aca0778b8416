"""Mods: functions `mod(app)` that add systems and frame-graph passes.

Mods are found through the entry-point group `terra.mods` and through files
given on the command line (`--mod path/to/file.py`, which must define
`mod(app)`). A mod that fails to import, raises while registering, breaks the
schedule, raises in one of its systems, its state hash or its teardown, or runs
past its time budget (setting `mods.budget_ms` per system or pass call, ten times that
for import and registration) is dropped with a report naming it; the engine
keeps running without it.
"""

from __future__ import annotations

import functools
import importlib.util
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from engine.settings import SettingsGroup, setting

__all__ = ["ENTRY_POINT_GROUP", "load_mods", "apply_mod", "mod_budget", "DEFAULT_BUDGET_MS",
           "ModSettings"]

ENTRY_POINT_GROUP = "terra.mods"
DEFAULT_BUDGET_MS = 500.0  # per call of a mod's system; headless CPU rendering is slow
LOAD_BUDGET_FACTOR = 10  # import and registration may take ten calls' worth


@dataclass(slots=True)
class ModSettings(SettingsGroup):
    """The watchdog over mods."""

    group = "mods"
    budget_ms: float = setting(DEFAULT_BUDGET_MS, "milliseconds a mod's system or pass may take "
                               "per call (import and mod(app): ten times that); 0: no limit",
                               range=(0.0, 600_000.0))


def mod_budget(app: Any) -> float:
    """Seconds a mod's system or pass may take per call: setting `mods.budget_ms` (0: none)."""
    settings = getattr(app, "settings", None)
    if settings is None:
        return DEFAULT_BUDGET_MS / 1000.0
    return float(settings.add(ModSettings).budget_ms) / 1000.0


def apply_mod(app: Any, name: str, fn: Callable[[Any], None]) -> bool:
    """Run one mod's registration; what it adds belongs to it. False if it failed."""
    from engine.watchdog import TimeBudget

    app.registering = app.graph.registering = name
    try:
        with TimeBudget(mod_budget(app) * LOAD_BUDGET_FACTOR, f"mod {name!r} registration"):
            fn(app)
    except Exception as exc:
        app.drop_mod(name, "registration", f"{type(exc).__name__}: {exc}")
        return False
    finally:
        app.registering = app.graph.registering = None
    return True


def load_mods(app: Any, paths: Iterable[str | Path] = (), use_entry_points: bool = True) -> list[str]:
    """Load and apply mods from entry points and files; return the names that loaded."""
    mod_budget(app)  # registers the `mods` settings, so --set mods.budget_ms applies
    loaded = []
    candidates: list[tuple[str, Callable[[], Callable[[Any], None]]]] = []
    if use_entry_points:
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            candidates.append((ep.name, ep.load))
    for path in paths:
        p = Path(path)
        candidates.append((p.stem, functools.partial(_load_file, p)))
    from engine.watchdog import TimeBudget

    for name, load in candidates:
        try:
            with TimeBudget(mod_budget(app) * LOAD_BUDGET_FACTOR, f"mod {name!r} import"):
                fn = load()
        except Exception as exc:
            from engine.app import ModReport

            app.mod_reports.append(ModReport(name, "import", f"{type(exc).__name__}: {exc}"))
            continue
        if apply_mod(app, name, fn):
            loaded.append(name)
    return loaded


def _load_file(path: Path) -> Callable[[Any], None]:
    """Import a mod file and return its `mod` function."""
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
