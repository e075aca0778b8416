"""The vegetation pass: instanced plant models drawn into the G-buffer (and a shadow hook).

It reads every `VegetationBatch`, culls by distance, and draws each model part
with one instanced call after the terrain. The texture array of all plant
materials is imported into the frame graph as `vegetation.textures`, so its
texture unit is assigned by the graph like any other input.
"""

from __future__ import annotations

from typing import Any

import esper
import numpy as np

from engine.gpu.instanced import TEXTURES, InstancedRenderer
from engine.schedule import Phase, System
from engine.frame_data import FrameData
from systems.gbuffer import GBUFFER_TARGETS
from systems.scatter import VegetationBatch
from systems.shadow import ShadowCasters

__all__ = ["VegetationSystem", "CULL_DISTANCE"]

# metres beyond which a model is not drawn: big trees far, small props near
CULL_DISTANCE = {"palm": 600.0, "broadleaf": 600.0, "birch": 600.0, "fir": 600.0,
                 "cactus": 400.0, "bush": 250.0, "mushroom": 80.0, "flower": 120.0,
                 "stone": 300.0}


class VegetationSystem(System):
    """Declares `gbuffer.vegetation`; uploads instances and draws them each frame."""

    name = "vegetation"
    phase = Phase.RENDER
    reads = (VegetationBatch,)
    after = ("gbuffer",)

    def __init__(self, names: tuple[str, ...] | None = None, folder: Any = None,
                 cull: dict[str, float] | None = None) -> None:
        self.names = names
        self.folder = folder
        self.cull_distance = dict(CULL_DISTANCE, **(cull or {}))
        self.renderer: InstancedRenderer | None = None
        self.drawn = 0
        self._uploaded: tuple[int, float] | None = None

    def setup(self, app: Any) -> None:
        """Load the models, make the GPU objects, declare the pass and its texture input."""
        from engine.assets.library import LAYER_SIZE, load_library
        from engine.paths import ASSETS

        if self.names is None:
            from game.vegetation import MODEL_NAMES

            self.names = MODEL_NAMES
        texture = None
        if app.gl is not None:
            folder = self.folder or ASSETS / "models"
            library = load_library(self.names, folder, root=folder if self.folder else ASSETS)
            cull = np.array([self.cull_distance.get(n, 300.0) for n in self.names], np.float32)
            self.renderer = InstancedRenderer(app.gl, library, cull)
            texture = self.renderer.texture
        app.graph.import_texture(TEXTURES, "rgba8", (LAYER_SIZE, LAYER_SIZE), texture)
        after = ("gbuffer.terrain",) if any(
            p.name == "gbuffer.terrain" for p in app.graph.passes) else ()
        app.graph.add_pass("gbuffer.vegetation", lambda ctx: self.draw(ctx), reads=(TEXTURES,),
                           writes=GBUFFER_TARGETS, after=after)
        casters = app.resources.get(ShadowCasters)
        if casters is not None:  # the alpha test samples the plant textures there too
            casters.add(self.draw_shadow, reads=(TEXTURES,))

    def _upload(self, frame: FrameData) -> None:
        """Cull and upload instances once per frame (the shadow and G-buffer passes share them)."""
        assert self.renderer is not None
        key = (id(frame), frame.time)
        if key == self._uploaded:
            return
        camera = np.array(frame.camera_pos, np.float32)
        self.renderer.upload((b for _, b in esper.get_component(VegetationBatch)), camera)
        self._uploaded = key

    def draw(self, ctx: Any, kind: str = "gbuffer", view_proj: Any = None) -> None:
        """Draw all batches; `kind="depth"` with a light matrix serves a shadow pass."""
        frame = ctx.frame if isinstance(ctx.frame, FrameData) else None
        if self.renderer is None or frame is None:
            return
        prog = self.renderer.program if kind == "gbuffer" else self.renderer.depth_program
        ctx.bind(prog)
        self._upload(frame)
        matrix = view_proj if view_proj is not None else (
            frame.view_proj if kind == "gbuffer" else frame.light_view_proj)
        self.drawn = self.renderer.draw(matrix, kind)

    def draw_shadow(self, ctx: Any, frame: FrameData) -> None:
        """Shadow caster: the same instances, depth only, alpha-tested, from the sun."""
        if frame.light_view_proj is None:
            return
        ctx.frame = frame
        self.draw(ctx, kind="depth")

    def teardown(self, app: Any) -> None:
        """Free the GPU objects."""
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None
