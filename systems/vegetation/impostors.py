"""Impostors of a model library: two crossed alpha-tested cards per plant.

At start-up each model is drawn twice with the G-buffer program into a small offscreen
G-buffer, orthographically from the front (+z) and from the side (+x), over a square
around its bounding box. Albedo (alpha = coverage) and normals of both views go into two
texture arrays (layer `2 m` front, `2 m + 1` side). A plant far away is then drawn as
two quads crossing at its centre (4 triangles instead of thousands), placed by the same
per-instance attributes as the full mesh, into the G-buffer (with the captured normals)
and into the shadow cascades (depth only).
"""

from __future__ import annotations

from typing import Any

import moderngl
import numpy as np
from pyglm import glm

from engine.gpu.program import load_program

__all__ = ["ImpostorSet", "card_vertices"]

SIZE = 128  # texels per side of a captured view


def card_vertices(lo: np.ndarray, hi: np.ndarray, model: int) -> tuple[np.ndarray, np.ndarray]:
    """The two crossed quads of a model with bounds lo..hi: float32 [8, 6] (x, y, z, u, v,
    layer) and uint32 [12] indices. Both quads are squares around the bounds' centre."""
    c = (lo + hi) * 0.5
    hs = 0.5 * float(max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]))
    y0, y1 = c[1] - hs, c[1] + hs
    front, side = 2.0 * model, 2.0 * model + 1.0
    v = np.array([
        # front view (looking along -z): image u runs along +x
        [c[0] - hs, y0, c[2], 0.0, 0.0, front], [c[0] + hs, y0, c[2], 1.0, 0.0, front],
        [c[0] + hs, y1, c[2], 1.0, 1.0, front], [c[0] - hs, y1, c[2], 0.0, 1.0, front],
        # side view (looking along -x): image u runs along -z
        [c[0], y0, c[2] + hs, 0.0, 0.0, side], [c[0], y0, c[2] - hs, 1.0, 0.0, side],
        [c[0], y1, c[2] - hs, 1.0, 1.0, side], [c[0], y1, c[2] + hs, 0.0, 1.0, side],
    ], np.float32)
    idx = np.array([0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7], np.uint32)
    return v, idx


class ImpostorSet:
    """Captured views, card meshes and programs for every model of an `InstancedRenderer`."""

    def __init__(self, gl: moderngl.Context, renderer: Any) -> None:
        self.gl = gl
        lib = renderer.library
        n = len(lib.models)
        lo = np.full((n, 3), np.inf, np.float32)
        hi = np.full((n, 3), -np.inf, np.float32)
        for part in lib.parts:
            p = part.vertices[:, :3]
            lo[part.model] = np.minimum(lo[part.model], p.min(axis=0))
            hi[part.model] = np.maximum(hi[part.model], p.max(axis=0))
        lo[~np.isfinite(lo)] = 0.0
        hi[~np.isfinite(hi)] = 0.0
        albedo = gl.texture((SIZE, SIZE), 4)
        normal = gl.texture((SIZE, SIZE), 4, dtype="f2")
        material = gl.texture((SIZE, SIZE), 4)
        depth = gl.depth_texture((SIZE, SIZE))
        fbo = gl.framebuffer(color_attachments=[albedo, normal, material], depth_attachment=depth)
        one = gl.buffer(np.array([[0, 0, 0, 0, 1]], np.float32).tobytes())
        prog = renderer.program
        renderer.texture.use(location=0)
        if prog.get("t_vegetation_textures", None) is not None:
            prog["t_vegetation_textures"].value = 0
        views = np.zeros((2 * n, SIZE, SIZE, 4), np.uint8)
        normals = np.zeros((2 * n, SIZE, SIZE, 4), np.uint8)
        self.materials = np.zeros((n, 2), np.float32)  # specular, packed shininess (as captured)
        fbo.use()
        gl.enable_only(moderngl.DEPTH_TEST)
        for m in range(n):
            c = (lo[m] + hi[m]) * 0.5
            hs = 0.5 * float(max(*(hi[m] - lo[m]))) + 1e-3
            for k, eye in enumerate((glm.vec3(0, 0, 1), glm.vec3(1, 0, 0))):
                centre = glm.vec3(*c)
                view = glm.lookAt(centre + eye * (hs * 4), centre, glm.vec3(0, 1, 0))
                proj = glm.ortho(-hs, hs, -hs, hs, 0.0, hs * 8)
                fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
                prog["u_view_proj"].write(proj * view)
                for i, part in enumerate(lib.parts):
                    if part.model != m:
                        continue
                    vbo, ibo = renderer.buffers[i]
                    vao = prog.vertex_array([(vbo, "3f 2f 3f", "in_position", "in_uv",
                                              "in_normal"),
                                             (one, "3f 1f 1f/i", "in_offset", "in_yaw",
                                              "in_scale")],
                                            index_buffer=ibo, index_element_size=4)
                    for name, value in (("u_layer", part.layer), ("u_dissolve", part.dissolve),
                                        ("u_kd", part.kd), ("u_specular", part.specular),
                                        ("u_shininess", part.shininess)):
                        if prog.get(name, None) is not None:
                            prog[name].value = value
                    vao.render(instances=1)
                    vao.release()
                a = np.frombuffer(albedo.read(), np.uint8).reshape(SIZE, SIZE, 4)
                nr = np.frombuffer(normal.read(), np.float16).reshape(SIZE, SIZE, 4)
                mt = np.frombuffer(material.read(), np.uint8).reshape(SIZE, SIZE, 4)
                cover = nr[..., 3] > 0.5
                views[2 * m + k, ..., :3] = a[..., :3]
                views[2 * m + k, ..., 3] = np.where(cover, 255, 0)
                enc = np.clip((nr[..., :3].astype(np.float32) * 0.5 + 0.5) * 255, 0, 255)
                normals[2 * m + k, ..., :3] = enc.astype(np.uint8)
                normals[2 * m + k, ..., 3] = np.where(cover, 255, 0)
                if k == 0 and cover.any():
                    self.materials[m] = mt[cover][:, :2].mean(axis=0) / 255.0
        for obj in (fbo, albedo, normal, material, depth, one):
            obj.release()
        self.albedo = gl.texture_array((SIZE, SIZE, 2 * n), 4, _bleed(views).tobytes())
        self.normal = gl.texture_array((SIZE, SIZE, 2 * n), 4, normals.tobytes())
        for tex in (self.albedo, self.normal):
            tex.build_mipmaps()
            tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = False
        self.program = load_program(gl, "vegetation/impostor.vert", "vegetation/impostor.frag")
        self.depth_program = load_program(gl, "vegetation/impostor.vert",
                                          "vegetation/impostor_depth.frag")
        self.cards = []
        for m in range(n):
            v, idx = card_vertices(lo[m], hi[m], m)
            self.cards.append((gl.buffer(v.tobytes()), gl.buffer(idx.tobytes())))
        self.vaos: list[dict[str, Any]] = []
        self.bounds = (lo, hi)

    def build_vaos(self, instances: dict[str, list[Any]]) -> None:
        """(Re)make the card VAOs over the renderer's instance buffers (`impostor`, `depth`)."""
        for vaos in self.vaos:
            for vao in vaos.values():
                vao.release()
        self.vaos = []
        for m, (vbo, ibo) in enumerate(self.cards):
            vaos = {}
            for kind, prog, inst in (("gbuffer", self.program, instances["impostor"][m]),
                                     ("depth", self.depth_program, instances["depth"][m])):
                vaos[kind] = prog.vertex_array(
                    [(vbo, "3f 2f 1f", "in_position", "in_uv", "in_layer"),
                     (inst, "3f 1f 1f/i", "in_offset", "in_yaw", "in_scale")],
                    index_buffer=ibo, index_element_size=4)
            self.vaos.append(vaos)

    def draw(self, view_proj: Any, kind: str, counts: list[int]) -> int:
        """Draw every model's cards with `counts[m]` instances. The caller has bound the
        program (`ctx.bind`: the arrays are the graph's `vegetation.impostor_*` inputs)."""
        prog = self.program if kind == "gbuffer" else self.depth_program
        prog["u_view_proj"].write(view_proj)
        drawn = 0
        for m, vaos in enumerate(self.vaos):
            if counts[m] == 0:
                continue
            if prog.get("u_material", None) is not None:
                prog["u_material"].value = tuple(float(x) for x in self.materials[m])
            vaos[kind].render(instances=counts[m])
            drawn += counts[m]
        return drawn

    def release(self) -> None:
        """Free every GPU object."""
        for vaos in self.vaos:
            for vao in vaos.values():
                vao.release()
        for vbo, ibo in self.cards:
            vbo.release()
            ibo.release()
        for obj in (self.albedo, self.normal, self.program, self.depth_program):
            obj.release()


def _bleed(views: np.ndarray) -> np.ndarray:
    """Copy covered colours into uncovered neighbours so mip levels do not darken edges."""
    out = views.copy()
    for _ in range(4):
        cover = out[..., 3:4] > 0
        acc = np.zeros(out.shape[:-1] + (3,), np.float32)
        cnt = np.zeros(out.shape[:-1] + (1,), np.float32)
        for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            acc += np.roll(out[..., :3] * cover, (dy, dx), axis=(1, 2))
            cnt += np.roll(cover, (dy, dx), axis=(1, 2))
        fill = (~cover) & (cnt > 0)
        rgb = np.where(fill, acc / np.maximum(cnt, 1), out[..., :3])
        out[..., :3] = rgb.astype(np.uint8)
        out[..., 3:4] = np.where(fill, 1, out[..., 3:4])
    out[..., 3] = np.where(views[..., 3] > 0, 255, 0)
    return out
