"""The first Ctrl-C stops work; later ones cannot cut short the saving of what it stopped.

A user pressing Ctrl-C twice (or a SIGTERM after a Ctrl-C) used to interrupt the shutdown
that writes a recording: the second `KeyboardInterrupt` left the file unwritten, or landed
in a native teardown call and aborted the process.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["FirstInterrupt", "first_interrupt_only"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class FirstInterrupt:
    """What `first_interrupt_only` saw: `count` signals, the first of which was raised."""

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, signum: int, frame: Any) -> None:
        from engine.watchdog import note_interrupt

        note_interrupt()  # the user's, even when it lands inside a mod's code
        self.count += 1
        if self.count == 1:
            raise KeyboardInterrupt


@contextlib.contextmanager
def first_interrupt_only() -> Iterator[FirstInterrupt]:
    """Within the block the first SIGINT or SIGTERM raises `KeyboardInterrupt` and later ones
    are only counted, so the code that handles the first can finish saving.

    The previous handlers come back when the block ends. Outside the main thread, where
    handlers cannot be set, it changes nothing.
    """
    seen = FirstInterrupt()
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return
    previous = {sig: signal.signal(sig, seen) for sig in _SIGNALS}
    try:
        yield seen
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
