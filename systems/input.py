"""The input system: this tick's events from the app's input source into `InputState`."""

from __future__ import annotations

import esper
import numpy as np

from engine.app import App
from engine.components import InputState
from engine.input import InputSource
from engine.schedule import Phase, System

__all__ = ["InputSystem"]


class InputSystem(System):
    """Applies the tick's key and mouse events to every `InputState`."""

    name = "input"
    phase = Phase.SIM
    reads = (InputSource,)
    writes = (InputState,)

    def run(self, app: App, dt: float) -> None:
        """Take the events of the current tick and update held keys and mouse motion."""
        # a Protocol as the key: mypy wants a concrete class for type[T] (python/mypy#4717)
        source = app.resources.get(InputSource)  # type: ignore[type-abstract]
        events = source.events(app.clock.tick) if source is not None else []
        for _, state in esper.get_component(InputState):
            state.events = list(events)
            state.mouse_dx = state.mouse_dy = 0.0
            for ev in events:
                if ev[0] == "key" and ev[2] == "press":
                    state.held.add(ev[1])
                elif ev[0] == "key" and ev[2] == "release":
                    state.held.discard(ev[1])
                elif ev[0] == "move":
                    state.mouse_dx += float(ev[1])
                    state.mouse_dy += float(ev[2])

    def state_hash(self, app: App) -> bytes | None:
        """Held keys, so a replay that loses a release is caught at once."""
        parts = [",".join(sorted(s.held)) for _, s in esper.get_component(InputState)]
        return "|".join(parts).encode()

    def snapshot(self, app: App) -> dict[str, np.ndarray] | None:
        """Held keys of every input state, one row of names per state ('|' joined)."""
        parts = ["|".join(sorted(s.held)) for _, s in esper.get_component(InputState)]
        return {"InputState.held": np.array(parts, dtype=np.str_)}

    def restore(self, app: App, state: dict[str, np.ndarray]) -> None:
        """Hold the snapshot's keys again."""
        states = [s for _, s in esper.get_component(InputState)]
        rows = [str(r) for r in state["InputState.held"]]
        if len(rows) != len(states):
            raise ValueError(f"{len(rows)} input states, the app has {len(states)}")
        for s, row in zip(states, rows, strict=True):
            s.held = {k for k in row.split("|") if k}
