"""Hot reload: rebuild a running app's shaders and mods when their files change.

`FileWatch` polls modification times (no thread, no dependency) and looks at most once per
`interval` seconds, however often it is asked. `HotReload.poll(app)` runs at the start of
a frame (`App.frame`): a changed shader file rebuilds every program made from it
(`Reloadable.reload`, includes count: engine.gpu.program's `ReloadableProgram`, which every
`load_program` and `FullscreenProgram` is, with its vertex arrays); a changed mod file is
imported again and swapped for the running mod (`App.replace_mod`), its settings' values
kept where the names match; so is a mod whose shader failed (at start or in its new
version) once that shader changes.
A failed rebuild, import or registration keeps the previous version running; its error,
`file:line: ...`, stays in `errors` (the HUD shows them) until the file is fixed.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from engine.file_signature import Signature, signature
from engine.mods import LOAD_BUDGET_FACTOR, load_file, mod_call

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["Reloadable", "collecting", "built", "ReloadEvent", "FileWatch", "HotReload",
           "python_error", "Signature", "signature", "DEFAULT_INTERVAL"]

DEFAULT_INTERVAL = 0.25  # seconds between two looks at the files


class Reloadable(Protocol):
    """A GL object built from files that can build itself again (a program)."""

    label: str  # how errors name it: its main file
    files: list[Path]  # every file it was built from, resolved

    def reload(self) -> None:
        """Rebuild from the files; on an error raise it and keep the current version."""


_collected: ContextVar[list[Any] | None] = ContextVar("terra_reloadables", default=None)


@contextmanager
def collecting() -> Iterator[list[Any]]:
    """Collect the reloadables built inside the block (the app does, while a pass prepares)."""
    found: list[Any] = []
    token = _collected.set(found)
    try:
        yield found
    finally:
        _collected.reset(token)


def built(obj: Any) -> None:
    """Announce a reloadable that was just built to the enclosing `collecting` block."""
    found = _collected.get()
    if found is not None:
        found.append(obj)


@dataclass(slots=True)
class ReloadEvent:
    """One reload: the tick it happened before, what (`shader` or `mod`), the shader's file
    or the mod's name, and its error (None: the new version runs)."""

    tick: int
    kind: str
    name: str
    error: str | None = None

    def __str__(self) -> str:
        if self.error is None:
            return f"reloaded {self.kind} {self.name}"
        return f"reloading {self.kind} {self.name} failed: {self.error}; the previous version runs"


class FileWatch:
    """Polls the modification time and size of watched files."""

    def __init__(self, interval: float = DEFAULT_INTERVAL,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.interval = interval
        self.clock = clock
        self.files: dict[Path, Signature] = {}
        self._looked = -float("inf")

    def watch(self, path: Path, read: Signature | bool = True) -> None:
        """Watch `path` from the `signature` it had when it was read (default: now); a no-op
        when watched already."""
        if path not in self.files:
            self.files[path] = signature(path) if read is True else read  # type: ignore[assignment]

    def due(self, now: float | None = None) -> bool:
        """Whether `interval` has passed since the last look (at `now`, default: the clock)."""
        return (self.clock() if now is None else now) - self._looked >= self.interval

    def changed(self) -> list[Path]:
        """Files whose time or size changed since the last look (none before `interval`)."""
        now = self.clock()
        if not self.due(now):
            return []
        self._looked = now
        out = []
        for path, old in self.files.items():
            new = signature(path)
            if new != old:
                self.files[path] = new
                out.append(path)
        return out


def python_error(exc: BaseException, path: Path) -> str:
    """`file:line: Type: message` for an error raised by the code of mod file `path` (the
    innermost line in that file, through the chain of causes); `file: ...` without one."""
    target = path.resolve()
    line = None
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, SyntaxError) and e.filename and Path(e.filename).resolve() == target:
            line = e.lineno
            break
        frames = [f.lineno for f in traceback.extract_tb(e.__traceback__)
                  if Path(f.filename).resolve() == target]
        if frames:
            line = frames[-1]
            break
        e = e.__cause__ or e.__context__
    try:  # as the command line named it: relative to the working folder when inside it
        shown = path.resolve().relative_to(Path.cwd())
    except ValueError:
        shown = path
    where = f"{shown}:{line}" if line else str(shown)
    message = exc.msg if isinstance(exc, SyntaxError) else str(exc)
    return f"{where}: {type(exc).__name__}: {message}"


class HotReload:
    """Watches the files of an app's programs and mod files and reloads what changed."""

    def __init__(self, interval: float = DEFAULT_INTERVAL) -> None:
        self.watch = FileWatch(interval)
        self.errors: dict[str, str] = {}  # a failing file or program -> its error
        self.events: list[ReloadEvent] = []
        self.generation = 0  # counts the successful reloads (drawings kept across frames redraw)

    def poll(self, app: App) -> list[ReloadEvent]:
        """Reload what changed since the last look; return this call's events."""
        if not self.watch.due():  # most frames: nothing to look at yet
            return []
        for _, obj in app.reloadables:
            for path in obj.files:
                self.watch.watch(path, app.read_files.get(path, True))
        for path in app.mod_files.values():
            self.watch.watch(path, app.read_files.get(path, True))
        for paths in app.retry_files.values():
            for path in paths:
                self.watch.watch(path)
        changed = set(self.watch.changed())
        if not changed:
            return []
        mods = [name for name, path in app.mod_files.items() if path in changed]
        mods += [name for name, paths in app.retry_files.items()  # its shader was fixed?
                 if changed & set(paths) and name in app.mod_files and name not in mods
                 and (name in app.dropped or f"mod {name}" in self.errors)]
        before = list(app.reloadables)  # not those a mod swapped in now builds afresh
        out = [self._mod(app, name, app.mod_files[name]) for name in mods]
        results: dict[str, ReloadEvent] = {}  # one file can make several programs (defines)
        for owner, obj in before:
            if (owner, obj) in app.reloadables and owner not in app.dropped and \
                    changed & set(obj.files):
                event = self._shader(app, obj)
                if obj.label not in results or results[obj.label].error is None:
                    results[obj.label] = event  # the first error of a file's programs wins
        for label, event in results.items():
            if event.error is None:
                self.errors.pop(f"shader {label}", None)
            else:
                self.errors[f"shader {label}"] = event.error
        out += results.values()
        self.generation += sum(event.error is None for event in out)
        live = {obj.label for _, obj in app.reloadables}
        for key in [k for k in self.errors if k.startswith("shader ") and k[7:] not in live]:
            del self.errors[key]  # its program is gone with the mod that built it
        self.events += out
        return out

    def _shader(self, app: App, obj: Any) -> ReloadEvent:
        try:
            obj.reload()
        except Exception as exc:
            return ReloadEvent(app.clock.tick, "shader", obj.label, f"{type(exc).__name__}: {exc}")
        return ReloadEvent(app.clock.tick, "shader", obj.label)

    def _mod(self, app: App, name: str, path: Path) -> ReloadEvent:
        key = f"mod {name}"
        try:
            with mod_call(app, name, f"mod {name!r} import", LOAD_BUDGET_FACTOR):
                fn = load_file(path)
            app.replace_mod(name, fn)
        except Exception as exc:
            self.errors[key] = python_error(exc, path)
            return ReloadEvent(app.clock.tick, "mod", name, self.errors[key])
        self.errors.pop(key, None)
        return ReloadEvent(app.clock.tick, "mod", name)
