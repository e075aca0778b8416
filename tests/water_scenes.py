"""Known particle arrangements rendered through the fluid passes (no solver)."""

from __future__ import annotations

import esper
import numpy as np

from engine.app import App
from engine.components import Camera, Sun
from game.scene import core
from systems.terrain_mesh import TerrainMesh, terrain_mesh


def read_texture(tex):
    dtype = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[tex.dtype]
    data = np.frombuffer(tex.read(), dtype=dtype)
    return data.reshape(tex.height, tex.width, -1)[::-1].astype(np.float32)


def ball(centre, radius, spacing):
    """Particles on a cubic lattice inside a sphere."""
    k = int(radius / spacing) + 1
    g = np.arange(-k, k + 1) * spacing
    p = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    p = p[(p * p).sum(-1) <= radius * radius]
    return p + np.asarray(centre, np.float32)


def slab(centre, half, spacing, layers):
    """A square sheet (x, z) of `layers` layers (y, downwards) of particles."""
    g = np.arange(-half, half + 1e-6, spacing)
    x, z = np.meshgrid(g, g, indexing="ij")
    out = [np.stack([x.ravel(), np.full(x.size, -i * spacing), z.ravel()], -1)
           for i in range(layers)]
    return np.concatenate(out) + np.asarray(centre, np.float32)


def as_float4(points):
    p = np.zeros((len(points), 4), np.float32)
    p[:, :3] = points
    return p


def render(gl, points, camera, settings=None, size=(96, 72), wall=None, sun=0.3):
    """One frame of the fluid passes over an empty sky (or a wall); the textures that matter."""
    settings = settings or {}

    def scene(app):
        core(app)

        for k, v in settings.items():
            app.settings.set(k, v)
        app.graph.import_buffer("sph.particles", gl.buffer(as_float4(points).tobytes()))
        if wall is not None:
            terrain_mesh(app)
            esper.create_entity(TerrainMesh(*wall, uniform_albedo=(0.5, 0.5, 0.5)))
        esper.create_entity(camera)
        esper.create_entity(Sun(time_of_day=sun, azimuth=0.0, day_length_s=0.0))

    app = App(gl=gl, output_size=size)
    app.graph.aliasing = False  # the fluid's targets are read back after the frame
    app.use(scene)
    try:
        app.start()
        app.frame(1 / 60)
        rt = app.runtime
        out = {name: read_texture(rt.texture(name)) for name in
               ("fluid_depth", "fluid_smooth", "fluid_normal", "fluid_thickness", "hdr")
               if name in app.compiled.resources}
        out["ldr"] = rt.read_output()[..., :3].astype(np.float32)
    finally:
        app.close()
    return out


def look_at_camera(eye, target, fov=40.0):
    """A Camera at `eye` looking at `target`."""
    d = np.asarray(target, float) - np.asarray(eye, float)
    d /= np.linalg.norm(d)
    yaw = float(np.arctan2(-d[0], -d[2]))
    pitch = float(np.arcsin(d[1]))
    return Camera(position=tuple(map(float, eye)), yaw=yaw, pitch=pitch, fov_deg=fov,
                  near=0.1, far=500.0)
