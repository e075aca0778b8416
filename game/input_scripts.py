"""Scripted input sequences for headless recording, replay tests and the default camera path."""

from __future__ import annotations

import math
from collections.abc import Callable

from engine.errors import TerraError
from engine.input import InputEvent, key, move

__all__ = ["SCRIPTS", "get_script", "flyover", "idle", "tour"]


def flyover(tick: int) -> list[InputEvent]:
    """Fly forward over the terrain, turning slowly, climbing and sinking now and then."""
    events: list[InputEvent] = []
    if tick == 0:
        events.append(key("W", "press"))
    phase = tick % 480
    if phase == 60:
        events.append(key("E", "press"))
    if phase == 120:
        events.append(key("E", "release"))
    if phase == 300:
        events.append(key("Q", "press"))
    if phase == 340:
        events.append(key("Q", "release"))
    if tick % 4 == 0:
        events.append(move(round(6.0 * math.sin(tick / 90.0), 3), round(0.8 * math.cos(tick / 70.0), 3)))
    return events


def idle(tick: int) -> list[InputEvent]:
    """No input at all (the sun still moves)."""
    return []


def tour(tick: int) -> list[InputEvent]:
    """No input: the demo's tour system (`game.cameras.CameraTour`) flies the camera through
    the named viewpoints instead (`terra render --script tour`)."""
    return []


SCRIPTS: dict[str, Callable[[int], list[InputEvent]]] = {"flyover": flyover, "idle": idle,
                                                          "tour": tour}


def get_script(name: str) -> Callable[[int], list[InputEvent]]:
    """The input script called `name`; TerraError lists the known ones."""
    try:
        return SCRIPTS[name]
    except KeyError:
        raise TerraError(f"unknown input script {name!r} (known: {', '.join(SCRIPTS)})") from None
