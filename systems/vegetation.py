"""The vegetation draw system: instanced plant models in the G-buffer and the shadow map.

It reads every `VegetationBatch`, culls by distance and uploads the instances once per
frame in `run()`; its two passes (`gbuffer.vegetation`, `shadow.vegetation`) draw each
model part with one instanced call. The texture array of all plant materials is
imported into the frame graph as `vegetation.textures`, so its texture unit is assigned
by the graph like any other input.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import esper
import numpy as np

from engine.app import App
from engine.frame_data import FrameData
from engine.gpu.instanced import TEXTURES, InstancedRenderer
from engine.gpu.resources import OPAQUE, Stage
from engine.schedule import Phase, System
from systems.gbuffer import GBUFFER_WRITES
from systems.scatter import VegetationBatch
from systems.shadow import add_caster

__all__ = ["VegetationSystem", "CULL_DISTANCE"]

# metres beyond which a model is not drawn: big trees far, small props near
CULL_DISTANCE = {"palm": 600.0, "broadleaf": 600.0, "birch": 600.0, "fir": 600.0,
                 "cactus": 400.0, "bush": 250.0, "mushroom": 80.0, "flower": 120.0,
                 "stone": 300.0}


class VegetationSystem(System):
    """Uploads the visible instances each frame for the vegetation passes."""

    name = "vegetation"
    phase = Phase.RENDER
    reads = (VegetationBatch, FrameData)
    after = ("view",)
    before = ("present",)

    def __init__(self, names: tuple[str, ...], folder: Path | None = None,
                 cull: dict[str, float] | None = None) -> None:
        self.names = names
        self.folder = folder
        self.cull_distance = dict(CULL_DISTANCE, **(cull or {}))
        self.renderer: InstancedRenderer | None = None
        self.drawn = 0

    def declare(self, app: App) -> None:
        """Import the texture array and declare the G-buffer pass and the shadow caster."""
        from engine.assets.library import LAYER_SIZE

        app.graph.import_texture(TEXTURES, "rgba8", (LAYER_SIZE, LAYER_SIZE),
                                 lambda: self.renderer.texture if self.renderer else None,
                                 kind="array")
        app.graph.add_pass("gbuffer.vegetation", self.draw, stage=Stage.GEOMETRY,
                           reads=(TEXTURES,), writes=GBUFFER_WRITES, state=OPAQUE,
                           feature="vegetation", prepare=self.prepare)
        add_caster(app, "vegetation", self.draw_shadow, reads=(TEXTURES,), feature="vegetation",
                   prepare=self.prepare)

    def prepare(self, gl: Any) -> None:
        """Load the models and make the GPU objects once."""
        from engine.assets.library import load_library
        from engine.paths import ASSETS

        if self.renderer is not None:
            return
        folder = self.folder or ASSETS / "models"
        library = load_library(self.names, folder, root=folder if self.folder else ASSETS)
        cull = np.array([self.cull_distance.get(n, 300.0) for n in self.names], np.float32)
        self.renderer = InstancedRenderer(gl, library, cull)

    def run(self, app: App, dt: float) -> None:
        """Cull and upload this frame's instances (the two passes share them)."""
        frame = app.resources.get(FrameData)
        if app.gl is None or frame is None:
            return
        self.prepare(app.gl)
        assert self.renderer is not None
        camera = np.array(frame.camera_pos, np.float32)
        self.renderer.upload((b for _, b in esper.get_component(VegetationBatch)), camera)

    def draw(self, ctx: Any) -> None:
        """The G-buffer pass: every uploaded instance."""
        if self.renderer is None or ctx.frame is None:
            return
        ctx.bind(self.renderer.program)
        self.drawn = self.renderer.draw(ctx.frame.view_proj, "gbuffer")

    def draw_shadow(self, ctx: Any) -> None:
        """Shadow caster: the same instances, depth only, alpha-tested, from the sun."""
        frame = ctx.frame
        if self.renderer is None or frame is None or frame.light_view_proj is None:
            return
        ctx.bind(self.renderer.depth_program)
        self.renderer.draw(frame.light_view_proj, "depth")

    def teardown(self, app: App) -> None:
        """Free the GPU objects."""
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None
