"""Shadow acne and peter-panning on the ridge scene: normal-offset bias vs front-face culling.

    python bench/bench_shadow_bias.py [--size 320x192] [--smoke]

The ridge scene of the render tests (east-west ridges, a low sun in the east) is rendered
with shadows on and off, for `shadow.cull=none` (normal offset plus slope-scaled bias only)
and `shadow.cull=front` (the report's front-face culling of terrain casters, same biases).
A pixel counts as shadowed when shadows take away more than half of what the sun adds
there. The reference is a CPU ray march of the height field towards the sun from each
pixel's world position. Acne: the reference is lit but the render shadowed; peter-panning:
the reference is shadowed but the render lit. Only pixels facing the sun (n.l > 0.2) count.
"""

from __future__ import annotations

import argparse

import esper
import numpy as np
from common import parse_args

from engine.app import App
from engine.components import Camera, Sun
from engine.frame_data import FrameData
from engine.gpu.context import create_headless_context
from game.scene import core
from systems.terrain_mesh import TerrainMesh, terrain_mesh


def heights() -> np.ndarray:
    z, x = np.mgrid[0:129, 0:129].astype(np.float32) * 2.0 - 128.0
    return (25.0 * np.sin(x / 20.0)).astype(np.float32)


def ridge(app: App) -> None:
    terrain_mesh(app)
    esper.create_entity(TerrainMesh(heights(), 2.0, (-128.0, -128.0), uniform_albedo=(0.5,) * 3))
    esper.create_entity(Camera(position=(0.0, 60.0, 150.0), yaw=0.0, pitch=-0.25))
    esper.create_entity(Sun(time_of_day=0.30, azimuth=0.0, day_length_s=0.0))


def read(tex) -> np.ndarray:
    dtype = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[tex.dtype]
    return np.frombuffer(tex.read(), dtype).reshape(tex.height, tex.width, -1).astype(np.float32)


def render(gl, settings: dict, size: tuple[int, int]) -> dict:
    def plugin(app: App) -> None:
        core(app)
        for k, v in settings.items():
            app.settings.set(k, v)

    app = App(gl=gl, output_size=size)
    app.use(plugin, ridge)
    try:
        app.start()
        app.frame(1 / 60)
        fd = app.resources.get(FrameData)
        out = {"hdr": read(app.runtime.texture("hdr")), "normal": read(app.runtime.texture("normal")),
               "depth": read(app.runtime.texture("depth")), "inv_vp": np.array(fd.inv_view_proj.to_list()).T,
               "light": np.array(fd.light_dir)}
    finally:
        app.close()
    return out


def world_positions(depth: np.ndarray, inv_vp: np.ndarray) -> np.ndarray:
    h, w = depth.shape[:2]
    v, u = np.mgrid[0:h, 0:w].astype(np.float32)
    ndc = np.stack([(u + 0.5) / w * 2 - 1, (v + 0.5) / h * 2 - 1, depth[..., 0] * 2 - 1,
                    np.ones_like(u)], -1)
    p = ndc @ inv_vp.T
    return p[..., :3] / p[..., 3:4]


def reference_shadow(p: np.ndarray, light: np.ndarray) -> np.ndarray:
    hf = heights()
    shadowed = np.zeros(p.shape[:-1], bool)
    for t in np.arange(1.0, 400.0, 0.5):
        q = p + light * t
        gx = np.clip((q[..., 0] + 128.0) / 2.0, 0, 127.999)
        gz = np.clip((q[..., 2] + 128.0) / 2.0, 0, 127.999)
        x0, z0 = gx.astype(int), gz.astype(int)
        fx, fz = gx - x0, gz - z0
        h = (hf[z0, x0] * (1 - fx) * (1 - fz) + hf[z0, x0 + 1] * fx * (1 - fz)
             + hf[z0 + 1, x0] * (1 - fx) * fz + hf[z0 + 1, x0 + 1] * fx * fz)
        inside = (np.abs(q[..., 0]) < 128) & (np.abs(q[..., 2]) < 128)
        shadowed |= inside & (q[..., 1] < h - 0.05)
    return shadowed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="320x192", help="output WxH")
    args = parse_args(ap, smoke={"size": "64x36"})
    size = tuple(int(v) for v in args.size.split("x"))
    gl = create_headless_context()
    print(f"ridge scene {size[0]}x{size[1]}, sun 18 degrees up in the east")
    for cull in ("none", "front"):
        on = render(gl, {"sky.clouds": False, "shadow.cull": cull}, size)
        off = render(gl, {"sky.clouds": False, "shadow.enabled": False}, size)
        geo = on["normal"][..., 3] > 0.5
        n = on["normal"][..., :3]
        light = on["light"]
        ndl = (n * light).sum(-1)
        faces = geo & (ndl > 0.2)
        p = world_positions(on["depth"], on["inv_vp"])
        ref = reference_shadow(p + n * 0.05, light)
        lum_on, lum_off = on["hdr"][..., :3].mean(-1), off["hdr"][..., :3].mean(-1)
        # what the sun adds at a lit pixel: the off render minus its ambient estimate; a
        # pixel is shadowed when the on render lost more than half of that
        ambient = np.percentile(lum_on[faces & ref], 50) if (faces & ref).any() else 0.0
        rendered = (lum_off - lum_on) > 0.5 * np.maximum(lum_off - ambient, 1e-6)
        acne = faces & ~ref & rendered
        panning = faces & ref & ~rendered
        print(f"cull={cull:5s}: {faces.sum()} sun-facing pixels, reference shadowed "
              f"{(faces & ref).sum()}; acne {acne.sum()} ({acne.sum() / max(1, (faces & ~ref).sum()):.2%} "
              f"of lit), peter-panning {panning.sum()} ({panning.sum() / max(1, (faces & ref).sum()):.2%} "
              f"of shadowed)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
