"""Input events per tick, and where they come from: live GLFW, a script, or a replay.

An event is a tuple of strings so it can be written to a replay file and read
back exactly: ("key", NAME, "press"|"release") or ("move", dx, dy) with the
mouse motion as `repr` of floats.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

__all__ = ["InputEvent", "InputSource", "ScriptedInput", "QueuedInput", "RecordedInput",
           "key", "move"]

InputEvent = tuple[str, ...]


def key(name: str, action: str) -> InputEvent:
    """A key event: `action` is 'press' or 'release'."""
    return ("key", name, action)


def move(dx: float, dy: float) -> InputEvent:
    """A mouse-motion event in pixels."""
    return ("move", repr(float(dx)), repr(float(dy)))


class InputSource(Protocol):
    """Anything that hands out the input events of a tick."""

    def events(self, tick: int) -> list[InputEvent]:
        """The events that happen at `tick`."""
        ...


class ScriptedInput:
    """Events computed from the tick number by a script function (deterministic)."""

    def __init__(self, script: Callable[[int], list[InputEvent]], name: str = "script") -> None:
        self.script = script
        self.name = name

    def events(self, tick: int) -> list[InputEvent]:
        """The script's events for `tick`."""
        return list(self.script(tick))


class QueuedInput:
    """Live input: window callbacks push events, the next tick takes all of them."""

    def __init__(self) -> None:
        self.queue: list[InputEvent] = []

    def push(self, event: InputEvent) -> None:
        """Add an event from a window callback."""
        self.queue.append(event)

    def events(self, tick: int) -> list[InputEvent]:
        """Everything queued since the last tick."""
        out, self.queue = self.queue, []
        return out


class RecordedInput:
    """Events read back from a recording, keyed by tick."""

    def __init__(self, by_tick: dict[int, list[InputEvent]]) -> None:
        self.by_tick = by_tick

    def events(self, tick: int) -> list[InputEvent]:
        """The recorded events of `tick`."""
        return list(self.by_tick.get(tick, ()))
