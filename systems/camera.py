"""The camera system: fly the camera from `InputState` (WASD, Q/E, mouse look)."""

from __future__ import annotations

import math
import struct
from typing import Any

import esper
import numpy as np

from engine.app import App
from engine.components import Camera, InputState
from engine.schedule import Phase, System

__all__ = ["CameraSystem", "GroundClamp"]

_MOVES = {"W": (0, 0, 1), "S": (0, 0, -1), "A": (-1, 0, 0), "D": (1, 0, 0),
          "E": (0, 1, 0), "Q": (0, -1, 0)}


class GroundClamp:
    """Optional resource: a height function keeping the camera `clearance` metres above ground."""

    def __init__(self, height_at: Any, clearance: float = 2.0) -> None:
        self.height_at = height_at
        self.clearance = clearance


class CameraSystem(System):
    """Moves and turns each camera from the held keys and mouse motion of the tick."""

    name = "camera"
    phase = Phase.SIM
    reads = (InputState, GroundClamp)
    writes = (Camera,)
    after = ("input",)

    def run(self, app: App, dt: float) -> None:
        """Advance each camera by one tick of input."""
        states = [s for _, s in esper.get_component(InputState)]
        if not states:
            return
        state = states[0]
        clamp = app.resources.get(GroundClamp)
        for _, cam in esper.get_component(Camera):
            cam.yaw -= state.mouse_dx * cam.turn_rate
            cam.pitch = max(-1.5, min(1.5, cam.pitch - state.mouse_dy * cam.turn_rate))
            fx, fy, fz = cam.forward()
            rx, rz = math.cos(cam.yaw), -math.sin(cam.yaw)
            mx = my = mz = 0.0
            for k in state.held:
                if k in _MOVES:
                    sx, sy, sz = _MOVES[k]
                    mx += fx * sz + rx * sx
                    my += fy * sz + sy
                    mz += fz * sz + rz * sx
            step = cam.speed * dt * (3.0 if "SHIFT" in state.held else 1.0)
            x, y, z = cam.position
            x, y, z = x + mx * step, y + my * step, z + mz * step
            if clamp is not None:
                y = max(y, float(clamp.height_at(x, z)) + clamp.clearance)
            cam.position = (x, y, z)

    def state_hash(self, app: App) -> bytes | None:
        """Position and orientation of every camera, as exact doubles."""
        out = b""
        for ent, cam in esper.get_component(Camera):
            out += struct.pack("<i5d", ent, *cam.position, cam.yaw, cam.pitch)
        return out

    def snapshot(self, app: App) -> dict[str, np.ndarray] | None:
        """Position, orientation and speed of every camera (the speed the menu can change)."""
        cams = [c for _, c in esper.get_component(Camera)]
        return {"Camera.position": np.array([c.position for c in cams], np.float64).reshape(-1, 3),
                "Camera.yaw": np.array([c.yaw for c in cams], np.float64),
                "Camera.pitch": np.array([c.pitch for c in cams], np.float64),
                "Camera.speed": np.array([c.speed for c in cams], np.float64)}

    def restore(self, app: App, state: dict[str, np.ndarray]) -> None:
        """Put the cameras back where the snapshot had them."""
        cams = [c for _, c in esper.get_component(Camera)]
        if len(state["Camera.position"]) != len(cams):
            raise ValueError(f"{len(state['Camera.position'])} cameras, the app has {len(cams)}")
        for i, cam in enumerate(cams):
            cam.position = tuple(float(v) for v in state["Camera.position"][i])  # type: ignore[assignment]
            cam.yaw = float(state["Camera.yaw"][i])
            cam.pitch = float(state["Camera.pitch"][i])
            cam.speed = float(state["Camera.speed"][i])
