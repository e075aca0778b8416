"""A headless picture of every plant model side by side (for checking the generated assets)."""

from __future__ import annotations

from pathlib import Path

import esper
import numpy as np
from PIL import Image

from engine.app import App
from engine.atomic import atomic_path
from engine.components import Camera
from engine.frame_data import FrameData, frame_data
from engine.gpu.context import create_headless_context
from engine.gpu.graph_runtime import GraphRuntime
from engine.gpu.resources import Stage, Target
from game.vegetation import MODEL_NAMES
from systems.gbuffer import GBUFFER
from systems.scatter import VegetationBatch
from systems.vegetation import VegetationSystem

__all__ = ["render_gallery"]


def render_gallery(out: Path, size: tuple[int, int] = (1200, 400), folder: Path | None = None,
                   names: tuple[str, ...] | None = None) -> Path:
    """Draw each plant once in a row through the vegetation pass, shade the G-buffer, save PNG."""
    names = names or MODEL_NAMES
    gl = create_headless_context()
    app = App(gl=gl, output_size=size)  # its own esper world; never started
    graph = app.graph
    graph.add_pass("gbuffer", lambda ctx: None, stage=Stage.GEOMETRY, writes=GBUFFER)
    graph.add_pass("shadow", lambda ctx: None, stage=Stage.SHADOW,
                   writes=(Target("shadow_map", "depth24", (16, 16)),))
    veg = VegetationSystem(tuple(names), folder=folder)
    veg.declare(app)
    graph.output = "albedo"
    spacing = 4.5
    xs = (np.arange(len(names)) - (len(names) - 1) / 2) * spacing
    small = {"mushroom": 5.0, "flower": 4.0, "stone": 1.5, "bush": 1.5}
    for i, (name, x) in enumerate(zip(names, xs, strict=True)):
        esper.create_entity(VegetationBatch(
            (i,), 0, np.array([i], np.uint16), np.array([[x, 0.0, 0.0]], np.float32),
            np.array([0.6], np.float32), np.array([small.get(name, 0.6)], np.float32)))
    width = len(names) * spacing
    cam = Camera(position=(0.0, 3.2, width * 0.42), yaw=0.0, pitch=-0.05, near=0.1, far=500.0,
                 fov_deg=50.0)
    frame = frame_data(cam, None, size, 0.0)
    app.resources[FrameData] = frame
    compiled = graph.compile(size, int(gl.info["GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS"]))
    runtime = GraphRuntime(gl, graph, compiled)
    veg.prepare(gl)
    veg.run(app, 0.0)
    runtime.execute(frame=frame)
    albedo = np.frombuffer(runtime.texture("albedo").read(), np.uint8).reshape(
        size[1], size[0], 4)[::-1] / 255.0
    normal = np.frombuffer(runtime.texture("normal").read(), np.float16).reshape(
        size[1], size[0], 4)[::-1].astype(np.float32)
    sun = np.array([0.4, 0.8, 0.45])
    sun /= np.linalg.norm(sun)
    light = 0.35 + 0.75 * np.clip(normal[..., :3] @ sun, 0, 1)
    sky = np.array([0.62, 0.74, 0.86])
    rgb = np.where(albedo[..., 3:] > 0, albedo[..., :3] * light[..., None], sky)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        Image.fromarray((np.clip(rgb, 0, 1) * 255).astype(np.uint8)).save(tmp)
    runtime.release()
    veg.teardown(app)
    app.close()
    return out
