"""The demo scene as plugins: core systems, then the scene's entities.

`build_app` is the one place an App for the demo is made, so `render`,
`record`, `replay`, `profile` and `graph` all run the same engine.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import esper
import numpy as np

from engine.app import App
from engine.components import Camera, InputState, Sun
from engine.input import InputSource, ScriptedInput
from engine.mods import load_mods
from systems.camera import CameraSystem, GroundClamp
from systems.gbuffer import GBufferSystem
from systems.input import InputSystem
from systems.lighting import LightingSystem
from systems.post import PostSystem
from systems.present import PresentSystem
from systems.shadow import ShadowSystem
from systems.sun import SunSystem
from systems.terrain_mesh import TerrainMesh, TerrainMeshSystem, rolling_hills
from systems.ui import BufferView, UISystem
from systems.view import ViewSystem

__all__ = ["core", "demo_scene", "build_app", "DEFAULT_CONFIG"]

DEFAULT_CONFIG: dict[str, Any] = {"scene": "demo", "terrain_cells": 256, "spacing": 2.0}


def core(app: App) -> None:
    """The engine's core systems in the product's order, and the input state entity."""
    for system in (InputSystem(), CameraSystem(), SunSystem(), ViewSystem(), ShadowSystem(),
                   GBufferSystem(),
                   TerrainMeshSystem(), LightingSystem(), PostSystem(), UISystem(),
                   PresentSystem()):
        app.add_system(system)
    esper.create_entity(InputState())


def demo_scene(app: App) -> None:
    """Entities of the demo: a terrain mesh, the camera above it, the sun."""
    cells = int(app.config.get("terrain_cells", 256))
    spacing = float(app.config.get("spacing", 2.0))
    half = cells * spacing / 2
    z, x = np.mgrid[0:cells + 1, 0:cells + 1].astype(np.float32) * spacing - half
    mesh = TerrainMesh(rolling_hills(x, z), spacing=spacing, origin=(-half, -half))
    esper.create_entity(mesh)
    app.resources[GroundClamp] = GroundClamp(mesh.height_at, clearance=6.0)
    esper.create_entity(Camera(position=(0.0, 70.0, half * 0.8), yaw=0.0, pitch=-0.28))
    esper.create_entity(Sun(time_of_day=float(app.config.get("time_of_day", 0.33))))


def build_app(seed: int = 0, config: dict[str, Any] | None = None, gl: Any = None,
              size: tuple[int, int] = (640, 360), profile: bool = False,
              mods: Sequence[str] = (), script: str | None = "flyover",
              use_entry_points: bool = True) -> App:
    """Make the demo App: core, scene, mods; input from `script` (None: no source)."""
    from game.input_scripts import get_script

    cfg = dict(DEFAULT_CONFIG)
    cfg.update(config or {})
    app = App(seed=seed, config=cfg, gl=gl, output_size=size, profile=profile)
    if cfg.get("buffer_view"):
        app.resources[BufferView] = BufferView(list(cfg["buffer_view"]))
    app.use(core, demo_scene)
    load_mods(app, mods, use_entry_points=use_entry_points)
    if script is not None:
        app.resources[InputSource] = ScriptedInput(get_script(script), script)
    return app
