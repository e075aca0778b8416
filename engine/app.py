"""The App: one esper world, its systems in schedule order, the clock and the frame graph.

A frame advances the fixed-step clock, runs the SIM systems once per due
tick, then (when there is a GL context) the RENDER systems once. The
"present" system executes the compiled frame graph. Plugins and mods are
functions `plugin(app)` that add systems, passes and entities.

Whatever a mod added is dropped together (systems, passes, settings groups) when any part
of it fails: registration, the schedule (a cycle, an ambiguity), the frame graph (at start
or when a setting recompiles it), a shader, a system or pass at run time. The failure is
attributed from the error's structured fields (`ScheduleError.systems`,
`FrameGraphError.passes`), never from its message. With `strict_mods` the first such
failure raises `ModFailure` instead. Every call into a mod's code runs under the
watchdog (`engine.mods.mod_call`: its budget, the watcher thread, the hard limit), and
after each call of a mod's system the components the engine needs are checked and, if
the mod broke them, put back (engine.mod_writes).

With `hot_reload` set (engine.hot_reload; `terra play` sets it), each frame first rebuilds
the programs whose shader files changed and swaps in the mods whose files changed
(`replace_mod`); what fails to load keeps its previous version running.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import zlib
from collections.abc import Callable, Iterable, Mapping
from contextlib import nullcontext
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import esper
import moderngl
import numpy as np

from engine import mod_writes
from engine.access import Resources, checking, unchecked
from engine.clock import FixedClock
from engine.config import Config
from engine.errors import TerraError
from engine.frame_data import FrameData
from engine.gpu.framegraph import CompiledGraph, FrameGraph, PassDecl
from engine.gpu.graph_runtime import GraphRuntime
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import FrameGraphError
from engine.gpu.resources import scene_size as scaled_size
from engine.gpu.timers import PassTimer
from engine.hot_reload import HotReload, Reloadable, Signature, collecting, signature
from engine.mods import LOAD_BUDGET_FACTOR, ModFailure, ModReport, ReloadFailed, mod_call
from engine.profiler import Profiler
from engine.schedule import Phase, ScheduleError, System, ambiguities, resolve
from engine.settings import Settings, SettingValue
from engine.watchdog import Limits, budgeted

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = ["App", "ModReport", "Plugin"]

Plugin = Callable[["App"], None]
S = TypeVar("S", bound=System)
_ids = itertools.count()


def _skip(ctx: PassContext) -> None:
    """What a dropped mod's pass does for the rest of the frame: nothing."""


@dataclass(slots=True)
class _Snapshot:
    """What `App.replace_mod` puts back when a mod's new version fails: the lists as they
    were, the mod's settings groups (their instances, values included), whether it was
    dropped, and how many closers and reloadables there were (later ones are the new
    version's)."""

    systems: list[System]
    order: list[System]
    passes: list[PassDecl]
    groups: dict[str, DataclassInstance]
    changed: dict[str, SettingValue]
    disabled: set[str]
    mod_groups: list[str]
    dropped: bool
    closers: int
    reloadables: int


class App:
    """An engine instance: world, resources, systems, clock, frame graph, profiler."""

    def __init__(self, seed: int = 0, config: Mapping[str, object] | None = None,
                 gl: moderngl.Context | None = None,
                 tick_rate: float = 60.0, output_size: tuple[int, int] = (640, 360),
                 profile: bool = False, strict_mods: bool = False) -> None:
        self.seed = int(seed)
        self.config = Config(config or {})
        self.gl = gl
        self.world = f"terra-{next(_ids)}"
        self.resources = Resources()
        self.settings = Settings()
        self.settings.listeners.append(self._setting_changed)
        self.closers: list[tuple[str | None, Callable[[], None]]] = []  # (owner, release)
        self.systems: list[System] = []
        self.order: list[System] = []
        self.registering: str | None = None  # the mod whose mod(app) is running
        self.dropped: set[str] = set()  # mods dropped after a failure
        self.mod_reports: list[ModReport] = []
        self.mod_settings: dict[str, list[str]] = {}  # settings groups of each mod, load order
        self.ignored_settings: list[str] = []  # one line per dropped mod whose --set keys went
        self.strict_mods = strict_mods  # a mod's failure raises ModFailure instead of a drop
        self.failure: ModReport | None = None  # the failure raised under strict mods
        self.tick_hooks: list[Callable[[App], None]] = []  # called after every tick
        self.mod_files: dict[str, Path] = {}  # mods loaded from files, by name
        self.read_files: dict[Path, Signature] = {}  # file -> its hot_reload.signature when read
        self.retry_files: dict[str, list[Path]] = {}  # a mod's failed shader's files
        self.reloadables: list[tuple[str | None, Reloadable]] = []  # (owner, program built by a pass)
        self.hot_reload: HotReload | None = None  # set: watch and reload changed files
        self._trial: str | None = None  # the mod replace_mod is loading again
        self._preparing: str | None = None  # the owner of the pass being built
        self.rngs: list[tuple[str, np.random.Generator]] = []  # every app.rng(), in order
        self.clock = FixedClock(tick_rate)
        self.graph = FrameGraph()
        self.compiled: CompiledGraph | None = None
        self.runtime: GraphRuntime | None = None
        self.output_size = output_size
        self.profiler = Profiler(profile)
        self.pass_timer: PassTimer | None = None
        self.frame_index = 0
        self.started = False
        self._graph_dirty = False
        self._ticking = False
        self._mod_limits: Limits | None = None  # engine.mods.mod_limits, read once
        self.activate()

    # --- building ---------------------------------------------------------

    def activate(self) -> None:
        """Make this app's esper world the current one."""
        esper.switch_world(self.world)

    def _setting_changed(self, key: str, value: SettingValue) -> None:
        """A feature's `enabled` switch culls or restores its passes; any change recompiles."""
        group, _, name = key.partition(".")
        if name == "enabled":
            self.graph.set_feature_enabled(group, bool(value))
        self._graph_dirty = True

    def invalidate_graph(self) -> None:
        """Recompile the frame graph before the next frame (a pass was declared or removed)."""
        self._graph_dirty = True

    def on_close(self, release: Callable[[], None]) -> None:
        """Call `release` when the app closes (features free their GL objects there); what
        a mod's pass registers while it builds is released early if the mod is replaced."""
        self.closers.append((self._preparing or self.registering, release))

    def use(self, *plugins: Plugin) -> App:
        """Apply plugins (functions that add systems, passes and entities)."""
        for plugin in plugins:
            plugin(self)
        return self

    def add_system(self, system: S) -> S:
        """Register a system; while a mod registers, the system belongs to that mod."""
        if self.started and self._trial is None:
            raise ScheduleError(f"cannot add system {system.name!r} after the app started",
                                (system.name,))
        if any(s.name == system.name for s in self.systems):
            raise ScheduleError(f"two systems are named {system.name!r}", (system.name,))
        system.owner = self.registering
        self.systems.append(system)
        return system

    def system(self, name: str) -> System:
        """The registered system called `name`."""
        for s in self.systems:
            if s.name == name:
                return s
        raise ScheduleError(f"no system named {name!r}")

    def rng(self, name: str) -> np.random.Generator:
        """A random generator seeded from the world seed and `name` (a system's name).

        The app keeps it in `rngs`, so that a state snapshot holds its state.
        """
        gen = np.random.default_rng([self.seed, zlib.crc32(name.encode())])
        self.rngs.append((name, gen))
        return gen

    def drop_mod(self, mod: str, stage: str, message: str) -> None:
        """Remove every system, pass and settings group a mod added, record why, and rebuild
        the graph; with `strict_mods`, raise `ModFailure` instead."""
        if self.failure is not None:  # strict: keep unwinding, whoever caught it
            raise ModFailure(self.failure)
        if mod in self.dropped:
            return
        report = ModReport(mod, stage, message, self.clock.tick + int(self._ticking))
        if mod == self._trial:  # its new version failed: replace_mod restores the old one
            raise ReloadFailed(report)
        if self.strict_mods:
            self.failure = report
            raise ModFailure(report)
        self.dropped.add(mod)
        self.mod_reports.append(report)
        for s in self.systems:
            if s.owner == mod and self.started:
                try:
                    with mod_call(self, mod, f"teardown of {s.name!r}"):
                        s.teardown(self)
                except Exception:  # already failing; nothing more to report
                    pass
        self.systems = [s for s in self.systems if s.owner != mod]
        self.order = [s for s in self.order if s.owner != mod]
        for p in [p for p in self.graph.passes if p.owner == mod]:
            p.execute = _skip  # a frame under way draws nothing more of it
            self.graph.remove_pass(p.name)
        for group in self.mod_settings.get(mod, ()):
            self.settings.remove(group)
            self.graph.disabled_features.discard(group)
        self._graph_dirty = True
        self._tell_dropped(mod)

    def _tell_dropped(self, mod: str) -> None:
        """Call every running system's `mod_dropped`; a mod's that raises drops that mod."""
        failed: list[tuple[str, str, str]] = []
        for s in list(self.order):
            if s.owner is None:
                s.mod_dropped(self, mod)
                continue
            try:
                with mod_call(self, s.owner, f"mod_dropped of {s.name!r}"):
                    s.mod_dropped(self, mod)
            except Exception as exc:
                failed.append((s.owner, f"mod_dropped of {s.name!r}",
                               f"{type(exc).__name__}: {exc}"))
        for owner, stage, message in failed:
            self.drop_mod(owner, stage, message)

    def replace_mod(self, mod: str, fn: Plugin) -> None:
        """Swap the running mod `mod` (or the dropped one) for the registration `fn` (its
        file changed): its systems, passes and settings groups go, `fn(app)` adds the new
        ones, whose settings take the old values where the keys match; the schedule is
        resolved and the graph compiled again. If any of that fails, everything is put back
        as it was and `ReloadFailed` (or the error) is raised: the old version keeps running.

        Entities and resources the old version made stay (a mod's `mod(app)` that creates
        them should look for them first).
        """
        if not self.started:
            self.start()
        groups = [g for g in self.mod_settings.get(mod, ()) if g in self.settings.groups]
        kept = {f"{g}.{f.name}": getattr(self.settings.groups[g], f.name)
                for g in groups for f in fields(self.settings.groups[g])}
        saved = _Snapshot(list(self.systems), list(self.order), list(self.graph.passes),
                          {g: self.settings.groups[g] for g in groups},
                          dict(self.settings.changed), set(self.graph.disabled_features),
                          list(self.mod_settings.get(mod, ())), mod in self.dropped,
                          len(self.closers), len(self.reloadables))
        old_systems = [s for s in self.systems if s.owner == mod]
        self.systems = [s for s in self.systems if s.owner != mod]
        for p in [p for p in self.graph.passes if p.owner == mod]:
            self.graph.remove_pass(p.name)
        for g in groups:
            self.settings.remove(g)
        self.dropped.discard(mod)
        set_up: list[System] = []
        self._trial = mod
        try:
            self._register_again(mod, fn, kept)
            self.order = resolve(self.systems)
            self._check_ambiguities()
            for system in self.order:
                if system.owner == mod:
                    with checking(f"system {system.name!r}", system.reads, system.writes), \
                            mod_call(self, mod, f"setup of {system.name!r}"):
                        system.setup(self)
                    set_up.append(system)
            if self.gl is not None or self.graph.passes:
                self.compile_graph()
        except BaseException:
            self._trial = None
            for system in set_up:
                try:
                    with mod_call(self, mod, f"teardown of {system.name!r}"):
                        system.teardown(self)
                except Exception:  # already failing; the old version is what matters
                    pass
            self._release_since(saved.closers, saved.reloadables)
            for g in self.mod_settings.get(mod, ()):
                self.settings.remove(g)
            self.systems, self.order, self.graph.passes = saved.systems, saved.order, saved.passes
            self.settings.groups.update(saved.groups)
            self.settings.changed = saved.changed
            self.graph.disabled_features = saved.disabled
            self.mod_settings[mod] = saved.mod_groups
            if saved.dropped:
                self.dropped.add(mod)
            self._graph_dirty = True
            raise
        self._trial = None
        for system in old_systems:
            if not saved.dropped:  # a dropped mod's systems were torn down when it was dropped
                try:
                    with mod_call(self, mod, f"teardown of {system.name!r}"):
                        system.teardown(self)
                except Exception as exc:
                    self.mod_reports.append(ModReport(mod, f"teardown of {system.name!r}",
                                                      f"{type(exc).__name__}: {exc}",
                                                      self.clock.tick))
        self._release_owned(mod, saved.closers, saved.reloadables)
        self.retry_files.pop(mod, None)

    def _register_again(self, mod: str, fn: Plugin, kept: dict[str, SettingValue]) -> None:
        """Run `fn(app)` as mod `mod`'s registration and give its settings the `kept` values
        whose keys still exist (a value the new range refuses falls back to the default)."""
        self.registering = self.graph.registering = mod
        before = set(self.settings.groups)
        try:
            with mod_call(self, mod, f"mod {mod!r} registration", LOAD_BUDGET_FACTOR):
                fn(self)
        finally:
            self.registering = self.graph.registering = None
            self.mod_settings[mod] = sorted(set(self.settings.groups) - before)
        known = set(self.settings.keys())
        for key, value in kept.items():
            if key in known and key.split(".", 1)[0] in self.mod_settings[mod]:
                try:
                    self.settings.set(key, value)
                except TerraError:
                    pass

    def _release_since(self, closers: int, reloadables: int) -> None:
        """Release what was built after the first `closers` releases were registered."""
        for _, release in reversed(self.closers[closers:]):
            release()
        del self.closers[closers:]
        del self.reloadables[reloadables:]

    def _release_owned(self, mod: str, closers: int, reloadables: int) -> None:
        """Release what `mod`'s old version built (the first `closers` releases)."""
        old = [c for c in self.closers[:closers] if c[0] == mod]
        for _, release in reversed(old):
            release()
        self.closers = [c for c in self.closers[:closers] if c[0] != mod] + \
            self.closers[closers:]
        self.reloadables = [r for r in self.reloadables[:reloadables] if r[0] != mod] + \
            self.reloadables[reloadables:]

    # --- running ----------------------------------------------------------

    def start(self) -> None:
        """Resolve the schedule and check it for ambiguities (dropping mods that break it),
        set systems up, compile the graph (with a GL context: build its passes too)."""
        self.activate()
        while True:
            try:
                self.order = resolve(self.systems)
                self._check_ambiguities()
                break
            except ScheduleError as exc:
                culprit = self._culprit(s.owner for s in self.systems if s.name in exc.systems)
                if culprit is None:
                    raise
                self.drop_mod(culprit, "schedule", str(exc))
        for system in list(self.order):
            if system.owner not in self.dropped:
                self._guarded(system, system.setup, self)
        self.check_settings()
        self.started = True
        if self.gl is not None or self.graph.passes:  # without GL too: a mod that breaks the
            self.compile_graph()  # graph is dropped by every command (record, replay, graph)

    def check_settings(self) -> None:
        """Raise for a `--set` key that no feature registered, once mods have loaded.

        A key of a dropped mod's settings group -- one it registered, or one named after
        the mod when it failed before registering any -- is set aside instead, noted once
        per mod in `ignored_settings`: the mod's failure was reported already.
        """
        owners = {g: m for m in sorted(self.dropped) for g in [m, *self.mod_settings.get(m, ())]}
        keys: dict[str, list[str]] = {}
        for key in list(self.settings.pending):
            mod = owners.get(key.split(".", 1)[0])
            if mod is not None:
                del self.settings.pending[key]
                keys.setdefault(mod, []).append(key)
        for mod, names in keys.items():
            self.ignored_settings.append(
                f"setting{'s' if len(names) > 1 else ''} {', '.join(names)} of mod {mod!r} "
                "ignored: the mod was dropped")
        self.settings.check_pending()

    def _check_ambiguities(self) -> None:
        """Raise ScheduleError for the first pair of systems whose order nobody declared
        (`engine.schedule.ambiguities`), a pair involving a mod first."""
        owners = {s.name: s.owner for s in self.systems}
        found = sorted(ambiguities(self.systems),
                       key=lambda t: (owners[t[0]] is None and owners[t[1]] is None, t))
        if found:
            a, b, kind = found[0]
            raise ScheduleError(f"ambiguous order: systems {a!r} and {b!r} both touch {kind}, "
                                "at least one writing it, with no after/before between them",
                                (a, b))

    def _culprit(self, owners: Iterable[str | None]) -> str | None:
        """The mod to drop among the owners of the systems or passes at fault: the one loaded
        last (None: no mod is involved)."""
        loaded = list(self.mod_settings)
        mods = {o for o in owners if o is not None and o not in self.dropped}
        return max(mods, key=lambda m: (loaded.index(m) if m in loaded else -1, m), default=None)

    def _prepare_passes(self, compiled: CompiledGraph) -> bool:
        """Build the GL objects of every live pass not built yet (shader errors show here).

        False when a mod's pass failed and its mod was dropped: compile again without it.
        """
        gl = self.gl
        if gl is None:  # nothing to build without a GL context
            return True
        for decl in compiled.passes:
            if decl.prepare is None or decl.prepared:
                continue
            owner = decl.owner
            self._preparing = owner
            scope = nullcontext() if owner is None else \
                mod_call(self, owner, f"building pass {decl.name!r}", LOAD_BUDGET_FACTOR)
            try:
                with unchecked(), collecting() as built, scope:
                    decl.prepare(gl)
                decl.prepared = True
                self.reloadables += [(owner, obj) for obj in built]
                self.read_files.update((f, signature(f)) for obj in built for f in obj.files)
            except Exception as exc:
                if owner is None:
                    raise
                if getattr(exc, "paths", None):  # ShaderError: its fix can bring the mod back
                    self.retry_files[owner] = list(exc.paths)  # type: ignore[attr-defined]
                self.drop_mod(owner, f"pass {decl.name!r}", f"{type(exc).__name__}: {exc}")
                return False
            finally:
                self._preparing = None
        return True

    def compile_graph(self, output_size: tuple[int, int] | None = None,
                      max_units: int | None = None) -> CompiledGraph:
        """Compile the frame graph (again); with a GL context allocate its GPU resources and,
        once started, build its passes. A mod whose pass breaks the graph (named by the
        error's `passes`) or fails to build is dropped and the graph compiled without it."""
        if output_size:
            self.output_size = output_size
        if max_units is None:
            max_units = 16 if self.gl is None else \
                int(self.gl.info["GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS"])
        while True:
            for p in self.graph.passes:  # a mod's pass runs under the budget of its systems
                if p.owner is not None:
                    p.execute = budgeted(p.execute, functools.partial(
                        mod_call, self, p.owner, f"pass {p.name!r}"))
            try:
                compiled = self.graph.compile(self.output_size, max_units)
                if self.gl is not None:
                    if self.runtime is not None:
                        self.runtime.release()
                        self.runtime = None
                    self.runtime = GraphRuntime(self.gl, self.graph, compiled)
            except FrameGraphError as exc:
                owners = {p.name: p.owner for p in self.graph.passes}
                culprit = self._culprit(owners.get(n) for n in exc.passes)
                if culprit is None:
                    raise
                where = next(n for n in exc.passes if owners.get(n) == culprit)
                self.drop_mod(culprit, f"frame graph (pass {where!r})", str(exc))
                continue
            self.compiled = compiled
            self._graph_dirty = False
            if self.gl is None or not self.started or self._prepare_passes(compiled):
                return compiled

    @property
    def scene_size(self) -> tuple[int, int]:
        """The size the scene draws at: the output's times `graph.render_scale`."""
        return scaled_size(self.output_size, self.graph.render_scale)

    def resize(self, size: tuple[int, int]) -> None:
        """Reallocate the graph's targets for a new output size."""
        if size != self.output_size:
            self.compile_graph(size)

    def tick(self) -> None:
        """Run one fixed simulation tick: every SIM system in order."""
        self.activate()
        dt = self.clock.dt
        self._ticking = True  # a mod dropped now still ran part of this tick
        try:
            for system in list(self.order):
                if system.phase == Phase.SIM and system.owner not in self.dropped:
                    with self.profiler.span("system", system.name):
                        self._guarded(system, system.run, self, dt)
        finally:
            self._ticking = False
        esper.clear_dead_entities()
        self.clock.tick += 1
        for hook in self.tick_hooks:
            hook(self)

    def frame(self, frame_dt: float) -> int:
        """Advance by `frame_dt` seconds: due ticks, then the RENDER systems; return ticks run."""
        if not self.started:
            self.start()
        if self.hot_reload is not None and self.gl is not None:
            self.hot_reload.poll(self)
        ticks = self.clock.advance(frame_dt)
        with self.profiler.span("frame", "frame"):
            for _ in range(ticks):
                self.tick()
            if self.gl is not None:
                if self._graph_dirty:
                    self.compile_graph()
                for system in list(self.order):
                    if system.phase == Phase.RENDER and system.owner not in self.dropped:
                        with self.profiler.span("system", system.name):
                            self._guarded(system, system.run, self, frame_dt)
        self.profiler.next_frame()
        self.frame_index += 1
        return ticks

    def run_ticks(self, n: int) -> None:
        """Run `n` simulation ticks without rendering."""
        if not self.started:
            self.start()
        for _ in range(n):
            self.tick()

    def _guarded(self, system: System, fn: Callable[..., None], *args: object) -> None:
        """Call a system method; a mod's system that raises is dropped with a report."""
        scope = checking(f"system {system.name!r}", system.reads, system.writes)
        if system.owner is None:
            with scope:
                fn(*args)
            return
        method = getattr(fn, "__name__", "run")
        call = f"system {system.name!r}" if method == "run" else f"{method} of {system.name!r}"
        saved = mod_writes.save(self)
        failure: str | None = None
        try:
            with scope, mod_call(self, system.owner, call):
                fn(*args)
        except Exception as exc:  # a broken mod must not take the engine down
            failure = f"{type(exc).__name__}: {exc}"
        broke = mod_writes.check(self, saved)
        if broke is not None:  # put the camera, sun, ... back, so the frame still renders
            mod_writes.restore(self, saved)
            failure = failure or f"{broke} (put back as it was)"
        if failure is not None:
            self.drop_mod(system.owner, f"system {system.name!r}", failure)

    def execute_graph(self, frame: FrameData | None = None) -> None:
        """Run the compiled graph's passes; a mod's pass that raises drops its mod."""
        if self.runtime is None:
            return

        def failed(decl: PassDecl, exc: Exception) -> None:  # only mods' passes get here
            self.drop_mod(decl.owner or decl.name, f"pass {decl.name!r}",
                          f"{type(exc).__name__}: {exc}")

        self.runtime.execute(frame, self.profiler, self.pass_timer, on_error=failed)

    def state_hashes(self) -> dict[str, str]:
        """Hash of each system's simulation state (systems that provide one), by name."""
        self.activate()
        out = {}
        for system in list(self.order):
            if system.owner in self.dropped:
                continue
            scope = nullcontext() if system.owner is None else \
                mod_call(self, system.owner, f"state hash of {system.name!r}")
            try:
                with checking(f"system {system.name!r}", system.reads, system.writes), scope:
                    data = system.state_hash(self)
            except Exception as exc:
                if system.owner is None:
                    raise
                self.drop_mod(system.owner, f"state hash of {system.name!r}",
                              f"{type(exc).__name__}: {exc}")
                continue
            if data is not None:
                out[system.name] = hashlib.blake2b(data, digest_size=8).hexdigest()
        return out

    def close(self) -> None:
        """Tear systems down, free GPU resources and delete the world.

        A mod's failing teardown is reported like any mod failure (the rest still close);
        with `strict_mods` the first one raises `ModFailure` once everything is closed. An
        engine release (GL objects, ImGui) that raises does not stop the others either: the
        first such error is raised once everything is closed.
        """
        failed: ModReport | None = None
        if self.started:
            for system in reversed(self.order):
                if system.owner is None:
                    system.teardown(self)
                    continue
                try:
                    with mod_call(self, system.owner, f"teardown of {system.name!r}"):
                        system.teardown(self)
                except Exception as exc:
                    report = ModReport(system.owner, f"teardown of {system.name!r}",
                                       f"{type(exc).__name__}: {exc}", self.clock.tick)
                    if self.strict_mods:
                        failed = failed or report
                    else:
                        self.mod_reports.append(report)
        else:  # never set up: release what constructors acquired (e.g. an open world store)
            for system in reversed(self.systems):
                scope = nullcontext() if system.owner is None else \
                    mod_call(self, system.owner, f"teardown of {system.name!r}")
                try:
                    with scope:
                        system.teardown(self)
                except Exception:  # teardown of a system whose setup never ran
                    pass
        broken: Exception | None = None  # an engine release that failed: the rest still run
        if self.runtime is not None:
            try:
                self.runtime.release()
            except Exception as exc:
                broken = exc
            self.runtime = None
        for owner, release in reversed(self.closers):
            if owner is None:
                try:
                    release()
                except Exception as exc:
                    broken = broken or exc
                continue
            try:
                with mod_call(self, owner, "releasing what it built"):
                    release()
            except Exception as exc:
                self.mod_reports.append(ModReport(owner, "close", f"{type(exc).__name__}: {exc}",
                                                  self.clock.tick))
        self.closers.clear()
        if esper.current_world == self.world:
            esper.switch_world("default")
        if self.world in esper.list_worlds():
            esper.delete_world(self.world)
        if failed is not None and self.failure is None:  # not while another failure unwinds
            self.failure = failed
            raise ModFailure(failed)
        if broken is not None:
            raise broken

    def __enter__(self) -> App:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
