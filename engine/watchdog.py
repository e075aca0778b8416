"""A time budget for code the engine does not trust (mods): interrupt it, or report it after.

In the main thread a budget arms `SIGALRM` (restoring any alarm that was set before), so
a mod stuck in a Python loop is interrupted with `BudgetExceeded`. Elsewhere, or when
the code sits in C and the signal waits, the overrun is raised when the code returns.
"""

from __future__ import annotations

import signal
import threading
import time
from types import TracebackType
from typing import Any

__all__ = ["BudgetExceeded", "TimeBudget", "budgeted"]


class BudgetExceeded(Exception):
    """Code ran past its time budget (an `Exception`, so mod isolation catches it)."""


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


def budgeted(fn: Any, seconds: float, what: str) -> Any:
    """`fn` wrapped to run under `TimeBudget(seconds, what)` (wrapping twice is a no-op)."""
    if getattr(fn, "_terra_budget", None) is not None:
        return fn

    def run(*args: Any, **kwargs: Any) -> Any:
        with TimeBudget(seconds, what):
            return fn(*args, **kwargs)

    run._terra_budget = seconds  # type: ignore[attr-defined]
    return run
