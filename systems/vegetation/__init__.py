"""The vegetation draw system: instanced plant models in the G-buffer and the shadow map.

It reads every `VegetationBatch`, culls by distance and uploads the instances once per
frame in `run()`; its two passes (`gbuffer.vegetation`, `shadow.vegetation`) draw each
model part with one instanced call. The texture array of all plant materials is
imported into the frame graph as `vegetation.textures`, so its texture unit is assigned
by the graph like any other input.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import esper
import moderngl
import numpy as np

from engine.app import App
from engine.assets.library import LAYER_SIZE, load_library
from engine.frame_data import FrameData
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import OPAQUE, Stage
from engine.paths import ASSETS
from engine.schedule import Phase, System
from engine.settings import SettingsGroup, setting
from systems.gbuffer import GBUFFER_WRITES
from systems.scatter import VegetationBatch
from systems.shadow import ShadowSettings, add_caster, each_cascade
from systems.vegetation.impostors import SIZE
from systems.vegetation.instanced import TEXTURES, InstancedRenderer

__all__ = ["VegetationSystem", "VegetationSettings", "CULL_DISTANCE", "IMPOSTOR_TEXTURES"]

IMPOSTOR_TEXTURES = ("vegetation.impostor_albedo", "vegetation.impostor_normal")


@dataclass(slots=True)
class VegetationSettings(SettingsGroup):
    """The plants' drawing."""

    group = "vegetation"
    enabled: bool = setting(True, "draw the scattered plants (and their shadows)")
    impostor_distance: float = setting(220.0, "metres beyond which plants are drawn as two "
                                       "crossed cards (0: always full meshes)",
                                       range=(0.0, 100000.0))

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
        self.settings: VegetationSettings | None = None
        self.drawn = 0

    def declare(self, app: App) -> None:
        """Import the texture array and declare the G-buffer pass and the shadow caster."""
        app.graph.import_texture(TEXTURES, "rgba8", (LAYER_SIZE, LAYER_SIZE),
                                 lambda: self.renderer.texture if self.renderer else None,
                                 kind="array")

        self.settings = app.settings.add(VegetationSettings)
        for i, name in enumerate(IMPOSTOR_TEXTURES):
            app.graph.import_texture(name, "rgba8", (SIZE, SIZE),
                                     lambda i=i: self._impostor_texture(i), kind="array")
        app.graph.add_pass("gbuffer.vegetation", self.draw, stage=Stage.GEOMETRY,
                           reads=(TEXTURES, *IMPOSTOR_TEXTURES), writes=GBUFFER_WRITES,
                           state=OPAQUE, feature="vegetation", prepare=self.prepare)
        self.shadow = app.settings.add(ShadowSettings)
        add_caster(app, "vegetation", self.draw_shadow, reads=(TEXTURES, IMPOSTOR_TEXTURES[0]),
                   feature="vegetation", prepare=self.prepare, version=self.version)

    def _impostor_texture(self, i: int) -> Any:
        imp = self.renderer.impostors if self.renderer is not None else None
        return None if imp is None else (imp.albedo, imp.normal)[i]

    def version(self) -> int:
        """Changes whenever the set of plants changes (a chunk scattered or dropped)."""
        return self.renderer.cache.generation if self.renderer is not None else 0

    def prepare(self, gl: moderngl.Context) -> None:
        """Load the models and make the GPU objects once."""
        if self.renderer is not None:
            return
        folder = self.folder or ASSETS / "models"
        library = load_library(self.names, folder, root=folder if self.folder else ASSETS)
        cull = np.array([self.cull_distance.get(n, 300.0) for n in self.names], np.float32)
        self.renderer = InstancedRenderer(gl, library, cull)
        self.renderer.enable_impostors()

    def run(self, app: App, dt: float) -> None:
        """Cull and upload this frame's instances (the two passes share them)."""
        frame = app.resources.get(FrameData)
        if app.gl is None or frame is None:
            return
        self.prepare(app.gl)
        assert self.renderer is not None
        camera = np.array(frame.camera_pos, np.float32)
        self.renderer.upload((b for _, b in esper.get_component(VegetationBatch)), camera,
                             self.settings.impostor_distance if self.settings else 0.0)

    def draw(self, ctx: PassContext) -> None:
        """The G-buffer pass: every uploaded instance."""
        if self.renderer is None or ctx.frame is None:
            return
        ctx.bind(self.renderer.program)
        self.drawn = self.renderer.draw(ctx.frame.view_proj, "gbuffer")
        imp = self.renderer.impostors
        if imp is not None:
            ctx.bind(imp.program)
            self.drawn += imp.draw(ctx.frame.view_proj, "gbuffer",
                                   self.renderer.counts_by_kind["impostor"])

    def draw_shadow(self, ctx: PassContext) -> None:
        """Shadow caster: depth only, alpha-tested, into each cascade redrawn now that starts
        within `shadow.plant_distance`; only the plants inside the cascade are drawn, as full
        meshes into the first cascade and as impostor cards into the others."""
        frame = ctx.frame
        r = self.renderer
        if r is None or frame is None:
            return
        camera = np.array(frame.camera_pos, np.float32)
        for cas in each_cascade(ctx):
            if cas.near > self.shadow.plant_distance:
                continue
            per_model = r.cache.visible(camera, r.cull, np.array(cas.centre, np.float32),
                                        cas.radius + 15.0)
            counts = r.write_instances(per_model, "depth")
            if cas.index == 0 or r.impostors is None:
                ctx.bind(r.depth_program)
                r.draw(cas.matrix, "depth")
            else:
                ctx.bind(r.impostors.depth_program)
                r.impostors.draw(cas.matrix, "depth", counts)

    def teardown(self, app: App) -> None:
        """Free the GPU objects."""
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None
