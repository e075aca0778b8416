"""A time budget for code the engine does not trust (mods): interrupt it, end the process
if it will not stop, and never let a mod decide how the run ends.

`TimeBudget` is the cooperative part: in the main thread it arms `SIGALRM` (restoring any
alarm that was set before), so a mod stuck in a Python loop is interrupted with
`BudgetExceeded`; elsewhere, or when the code sits in C and the signal waits, the overrun
is raised when the code returns.

`ModCall` is what the engine wraps every call of mod code in. Besides the budget it
registers the call with the `SUPERVISOR`, a watcher thread that needs nothing from the
mod: past the budget (the soft limit) it raises `BudgetExceeded` in the mod's thread
(`PyThreadState_SetAsyncExc`, again every `RENUDGE_S`), which works when the alarm was
disarmed or ignored; past the hard limit (`Limits.hard_s` more seconds, at least
`HARD_FLOOR_S`) it writes one line naming the mod, the call and its stack to stderr and
ends the process with `os._exit(HUNG_STATUS)` -- a mod that swallows `BaseException` in
a loop cannot outlast that. (C code that never releases the GIL stops the watcher too:
that is the one hang it cannot end.) A `SystemExit`, a `KeyboardInterrupt` the user did
not cause, or any other `BaseException` leaving a mod call becomes `ModExit`, an
ordinary mod failure; so does a call of `os._exit` from mod code (the first call puts a
guard in front of it; other ways of killing the process are not stopped). Threads a
mod starts are remembered, so that the command can stop waiting for them at exit
(`stop_mod_threads`).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from types import FrameType, TracebackType
from typing import Any, NoReturn

__all__ = ["BudgetExceeded", "ModExit", "TimeBudget", "budgeted", "Limits", "ModCall",
           "SUPERVISOR", "HARD_FLOOR_S", "HUNG_STATUS", "stop_mod_threads", "note_interrupt"]

HARD_FLOOR_S = 1.0  # the least hard limit; neither a mod nor a recording can go below
HUNG_STATUS = 3  # exit status of a process ended because a mod would not stop
FIRST_NUDGE_S = 0.1  # past the budget, the alarm's turn first (main thread)
RENUDGE_S = 0.2  # how often the watcher raises again in a mod that swallowed it
WATCH_S = 0.02  # how often the watcher looks
PAUSE_S = 1.0  # a watcher's sleep this much too long: the process was stopped (Ctrl-Z)


class BudgetExceeded(Exception):
    """Code ran past its time budget (an `Exception`, so mod isolation catches it)."""


class ModExit(Exception):
    """A mod raised `SystemExit`, `KeyboardInterrupt` or another `BaseException`: the
    mod's failure, not the end of the run."""
class TimeBudget:
    """`with TimeBudget(seconds, what):` -- raise `BudgetExceeded` if the body takes longer."""

    def __init__(self, seconds: float, what: str) -> None:
        """`seconds` <= 0 means no budget."""
        self.seconds = seconds
        self.what = what
        self._armed = False
        self._prev_handler: Any = None
        self._prev_timer = (0.0, 0.0)
        self._start = 0.0

    def _message(self) -> str:
        return f"{self.what} ran past its {self.seconds * 1000:.0f} ms budget"

    def _on_alarm(self, signum: int, frame: object) -> None:
        raise BudgetExceeded(self._message())

    def __enter__(self) -> TimeBudget:
        self._start = time.perf_counter()
        if (self.seconds > 0 and hasattr(signal, "setitimer")
                and threading.current_thread() is threading.main_thread()):
            prev = signal.getitimer(signal.ITIMER_REAL)
            if prev[0] == 0 or prev[0] > self.seconds:  # an earlier alarm keeps priority
                self._prev_timer = prev
                self._prev_handler = signal.signal(signal.SIGALRM, self._on_alarm)
                signal.setitimer(signal.ITIMER_REAL, self.seconds)
                self._armed = True
        return self

    def _disarm(self) -> None:
        if not self._armed:
            return
        self._armed = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self._prev_handler)
        delay, interval = self._prev_timer
        if delay:
            left = delay - (time.perf_counter() - self._start)
            signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3), interval)

    def __exit__(self, typ: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._disarm()
        if typ is None and self.seconds > 0 and time.perf_counter() - self._start > self.seconds:
            raise BudgetExceeded(self._message())



def budgeted(fn: Any, scope: Callable[[], AbstractContextManager[Any]]) -> Any:
    """`fn` wrapped to run inside `scope()` (a `ModCall`); wrapping twice is a no-op."""
    if getattr(fn, "_terra_budget", False):
        return fn

    def run(*args: Any, **kwargs: Any) -> Any:
        with scope():
            return fn(*args, **kwargs)

    run._terra_budget = True  # type: ignore[attr-defined]
    return run


@dataclass(frozen=True, slots=True)
class Limits:
    """An app's watchdog limits, read once before any mod runs: `budget_s` per call (0:
    none), then `hard_s` more seconds (at least `HARD_FLOOR_S`) until the process ends."""

    budget_s: float
    hard_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "hard_s", max(float(self.hard_s), HARD_FLOOR_S))


@dataclass(slots=True, eq=False)
class _Call:
    """One running call of mod code, as the watcher sees it."""

    mod: str
    what: str
    soft: float  # seconds of budget (0: none)
    hard: float  # seconds after that until the process ends
    thread: int
    pid: int = 0  # a process forked inside the call is not in it
    frame: FrameType | None = None  # the engine's frame that made the call
    start: float = 0.0
    nudged: float = 0.0  # when the watcher last raised in it (0: never)


def _set_async_exc(thread: int, exc: type[BaseException] | None) -> None:
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread),
                                               ctypes.py_object(exc) if exc else None)


def _interrupt(message: str) -> type[BudgetExceeded]:
    """A `BudgetExceeded` subclass carrying `message` (an async exception is a class)."""
    def init(self: BudgetExceeded) -> None:
        Exception.__init__(self, message)

    return type("BudgetExceeded", (BudgetExceeded,), {"__init__": init})


class Supervisor:
    """The process's watcher over mod calls: one daemon thread, started with the first call."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._wake = threading.Event()  # set while calls are watched
        self._calls: list[_Call] = []
        self._thread: threading.Thread | None = None
        self._exit_replaced = False  # whether os._exit was replaced (once, by the first call)
        self.threads: list[tuple[threading.Thread, str, str]] = []  # (thread, mod, call)
        self.interrupts = 0  # signals the user sent (Ctrl-C, SIGTERM), see `note_interrupt`
        self._exit = os._exit  # kept: a mod that replaces os._exit does not change this

    def enter(self, call: _Call) -> None:
        """Start watching `call` (and the watcher, the first time)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._watch, name="terra-mod-watchdog",
                                            daemon=True)
            self._thread.start()
        if threading.current_thread() is threading.main_thread():
            # count the user's Ctrl-C (a mod's own is its failure): looked at on every call,
            # since the handler that was there at the first one (a command's own) may be gone
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                signal.signal(signal.SIGINT, _on_sigint)
            if not self._exit_replaced:
                self._exit_replaced = True
                if os._exit is self._exit:
                    os._exit = _exit_outside_mods
        call.start = time.perf_counter()
        call.pid = os.getpid()
        with self._lock:
            # a frame makes one call at a time: an earlier one from it whose exit an
            # interrupt cut short is over
            self._calls = [c for c in self._calls if c.frame is not call.frame]
            self._calls.append(call)
            if not self._wake.is_set():
                self._wake.set()

    def in_call(self) -> bool:
        """Whether this thread of this process is running mod code."""
        me, pid = threading.get_ident(), os.getpid()
        return any(c.thread == me and c.pid == pid for c in list(self._calls))

    def leave(self, call: _Call) -> None:
        """Stop watching `call`; an interrupt raised too late for it is withdrawn."""
        with self._lock:
            if call in self._calls:  # and any deeper call of its thread, which must be over
                at = self._calls.index(call)
                self._calls = self._calls[:at] + [c for c in self._calls[at + 1:]
                                                  if c.thread != call.thread]
            call.frame = None
            if call.nudged:
                _set_async_exc(call.thread, None)

    def _watch(self) -> None:
        last = time.perf_counter()
        while True:
            if not self._wake.is_set():
                self._wake.wait()
                last = time.perf_counter()
            time.sleep(WATCH_S)
            now = time.perf_counter()
            with self._lock:
                if now - last > WATCH_S + PAUSE_S:  # stopped and continued: not the mod's time
                    for c in self._calls:
                        c.start += now - last - WATCH_S
                last = now
                self._check(now)
                if not self._calls:
                    self._wake.clear()

    def _check(self, now: float) -> None:
        """Interrupt the calls past their budget, end the process for one past its hard
        limit (the caller holds the lock, and the GIL: the mod's thread stands still)."""
        innermost = {c.thread: c for c in self._calls}  # later entries are deeper
        for c in list(self._calls):
            over = now - c.start - c.soft  # seconds past the budget
            if over < 0 or (not c.soft and over < c.hard):
                continue
            if not self._live(c):  # an interrupt cut its exit short: it ended all the same
                self._calls.remove(c)
                continue
            if over > c.hard:
                self._hard_exit(c, now)
            if c.soft and over > FIRST_NUDGE_S and innermost[c.thread] is c and \
                    now - c.nudged > RENUDGE_S:
                _set_async_exc(c.thread, _interrupt(f"{c.what} ran past its "
                                                    f"{c.soft * 1000:.0f} ms budget"))
                c.nudged = now

    def _live(self, call: _Call) -> bool:
        """Whether the frame that made `call` is still on its thread's stack."""
        frame = sys._current_frames().get(call.thread)
        while frame is not None:
            if frame is call.frame:
                return True
            frame = frame.f_back
        return False

    def _hard_exit(self, call: _Call, now: float) -> None:
        """Write one line naming the mod, the call and where it is stuck; end the process."""
        frame = sys._current_frames().get(call.thread)
        stack = traceback.StackSummary.extract(traceback.walk_stack(frame), limit=4,
                                               lookup_lines=False) if frame else []
        where = " <- ".join(f"{f.filename}:{f.lineno} in {f.name}" for f in stack)
        budget = f"its {call.soft * 1000:.0f} ms budget" if call.soft else "no budget"
        line = (f"terra: mod {call.mod!r} did not stop: {call.what} still running after "
                f"{now - call.start:.1f} s ({budget}, then the hard limit of {call.hard:g} s); "
                f"ending the process; stuck at {where or 'an unknown place'}")
        _flush_streams()
        os.write(2, (" ".join(line.split()) + "\n").encode(errors="replace"))
        self._exit(HUNG_STATUS)

    def track_threads(self, before: list[threading.Thread], mod: str, what: str) -> None:
        """Remember threads started since `before` (`threading.enumerate()`) that still run."""
        now = threading.enumerate()
        if now == before:  # the usual case, compared by identity
            return
        known = set(before) | {t for t, _, _ in self.threads}
        self.threads += [(t, mod, what) for t in now if t not in known and t.is_alive()]


def _flush_streams() -> None:
    """Flush stdout and stderr, giving up after half a second (a stream may be stuck)."""
    def flush() -> None:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # a closed or broken stream: nothing to save
                pass

    t = threading.Thread(target=flush, daemon=True)
    t.start()
    t.join(0.5)


def _on_sigint(signum: int, frame: object) -> None:
    note_interrupt()
    raise KeyboardInterrupt


def _exit_outside_mods(status: int) -> NoReturn:
    """`os._exit` while the watchdog runs: inside mod code it raises `ModExit` instead."""
    if SUPERVISOR.in_call():
        raise ModExit(f"called os._exit({status!r}), which a mod may not use to end the run")
    SUPERVISOR._exit(status)


def note_interrupt() -> None:
    """Count a signal the user sent, so a `KeyboardInterrupt` raised for it inside a mod
    call ends the run instead of dropping the mod (the CLI's SIGTERM handler calls it)."""
    SUPERVISOR.interrupts += 1


SUPERVISOR = Supervisor()


class ModCall:
    """`with ModCall(mod, what, limits):` -- run mod code under the budget and the watcher;
    a `BaseException` that is not the user's comes out as `ModExit`."""

    def __init__(self, mod: str, what: str, limits: Limits, factor: float = 1.0) -> None:
        """`what` names the call ("system 'wind'"); `factor` scales the budget."""
        self.mod = mod
        self.what = what
        soft = limits.budget_s * factor
        self._call = _Call(mod, what, soft, limits.hard_s, threading.get_ident())
        self._budget = TimeBudget(soft, what)
        self._interrupts = 0
        self._threads: list[threading.Thread] = []

    def __enter__(self) -> ModCall:
        self._interrupts = SUPERVISOR.interrupts
        self._threads = threading.enumerate()
        self._call.frame = sys._getframe(1)
        SUPERVISOR.enter(self._call)
        self._budget.__enter__()
        return self

    def __exit__(self, typ: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        try:
            SUPERVISOR.leave(self._call)
            SUPERVISOR.track_threads(self._threads, self.mod, self.what)
        finally:
            self._budget.__exit__(typ, exc, tb)
        if exc is None or isinstance(exc, Exception):
            return
        if isinstance(exc, KeyboardInterrupt) and SUPERVISOR.interrupts != self._interrupts:
            return  # the user's Ctrl-C, arriving while mod code ran
        raise ModExit(f"raised {type(exc).__name__}({', '.join(map(repr, exc.args))}), "
                      "which a mod may not use to end the run") from exc


def stop_mod_threads(timeout: float) -> list[tuple[threading.Thread, str, str]]:
    """Wait up to `timeout` seconds in all for the non-daemon threads mods started; return
    those still running (thread, mod, call that started it)."""
    deadline = time.monotonic() + timeout
    left = []
    for t, mod, what in SUPERVISOR.threads:
        if t.daemon or not t.is_alive():
            continue
        t.join(max(0.0, deadline - time.monotonic()))
        if t.is_alive():
            left.append((t, mod, what))
    return left
