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
failure raises `ModFailure` instead.
"""

from __future__ import annotations

import hashlib
import itertools
import zlib
from collections.abc import Callable, Iterable, Mapping
from typing import TypeVar

import esper
import moderngl
import numpy as np

from engine.access import Resources, checking, unchecked
from engine.clock import FixedClock
from engine.config import Config
from engine.frame_data import FrameData
from engine.gpu.framegraph import CompiledGraph, FrameGraph, PassDecl
from engine.gpu.graph_runtime import GraphRuntime
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import FrameGraphError
from engine.gpu.timers import PassTimer
from engine.mods import ModFailure, ModReport, mod_budget
from engine.profiler import Profiler
from engine.schedule import Phase, ScheduleError, System, ambiguities, resolve
from engine.settings import Settings, SettingValue
from engine.watchdog import TimeBudget, budgeted

__all__ = ["App", "ModReport", "Plugin"]

Plugin = Callable[["App"], None]
S = TypeVar("S", bound=System)
_ids = itertools.count()


def _skip(ctx: PassContext) -> None:
    """What a dropped mod's pass does for the rest of the frame: nothing."""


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
        self.closers: list[Callable[[], None]] = []  # release GPU objects of features
        self.systems: list[System] = []
        self.order: list[System] = []
        self.registering: str | None = None  # the mod whose mod(app) is running
        self.dropped: set[str] = set()  # mods dropped after a failure
        self.mod_reports: list[ModReport] = []
        self.mod_settings: dict[str, list[str]] = {}  # settings groups of each mod, load order
        self.strict_mods = strict_mods  # a mod's failure raises ModFailure instead of a drop
        self.failure: ModReport | None = None  # the failure raised under strict mods
        self.tick_hooks: list[Callable[[App], None]] = []  # called after every tick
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
        """Call `release` when the app closes (features free their GL objects there)."""
        self.closers.append(release)

    def use(self, *plugins: Plugin) -> App:
        """Apply plugins (functions that add systems, passes and entities)."""
        for plugin in plugins:
            plugin(self)
        return self

    def add_system(self, system: S) -> S:
        """Register a system; while a mod registers, the system belongs to that mod."""
        if self.started:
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
        if self.strict_mods:
            self.failure = report
            raise ModFailure(report)
        self.dropped.add(mod)
        self.mod_reports.append(report)
        for s in self.systems:
            if s.owner == mod and self.started:
                try:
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
        for s in self.order:
            s.mod_dropped(self, mod)
        self._graph_dirty = True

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
        self.settings.check_pending()
        self.started = True
        if self.gl is not None or self.graph.passes:  # without GL too: a mod that breaks the
            self.compile_graph()  # graph is dropped by every command (record, replay, graph)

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
            try:
                with unchecked():
                    decl.prepare(gl)
                decl.prepared = True
            except Exception as exc:
                if decl.owner is None:
                    raise
                self.drop_mod(decl.owner, f"pass {decl.name!r}", f"{type(exc).__name__}: {exc}")
                return False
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
                    p.execute = budgeted(p.execute, mod_budget(self), f"pass {p.name!r}")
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
        try:
            with scope, TimeBudget(mod_budget(self), f"system {system.name!r}"):
                fn(*args)
        except Exception as exc:  # a broken mod must not take the engine down
            self.drop_mod(system.owner, f"system {system.name!r}", f"{type(exc).__name__}: {exc}")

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
            try:
                with checking(f"system {system.name!r}", system.reads, system.writes):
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
        with `strict_mods` the first one raises `ModFailure` once everything is closed.
        """
        failed: ModReport | None = None
        if self.started:
            for system in reversed(self.order):
                if system.owner is None:
                    system.teardown(self)
                    continue
                try:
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
                try:
                    system.teardown(self)
                except Exception:  # teardown of a system whose setup never ran
                    pass
        if self.runtime is not None:
            self.runtime.release()
            self.runtime = None
        for release in reversed(self.closers):
            release()
        self.closers.clear()
        if esper.current_world == self.world:
            esper.switch_world("default")
        if self.world in esper.list_worlds():
            esper.delete_world(self.world)
        if failed is not None and self.failure is None:  # not while another failure unwinds
            self.failure = failed
            raise ModFailure(failed)

    def __enter__(self) -> App:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
