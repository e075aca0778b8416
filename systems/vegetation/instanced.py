"""Instanced drawing of a `ModelLibrary`: one VAO per part, one instance buffer per model.

Each frame the instance arrays of all batches are culled by distance (per model)
and uploaded once per model; every part of that model is then drawn with one
instanced call. The same VAOs serve the G-buffer pass and a depth-only (shadow)
pass. The texture array of all material layers is sampled as
`t_vegetation_textures`; its unit comes from the frame graph (`ctx.bind`).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import moderngl
import numpy as np

from engine.assets.library import ModelLibrary
from engine.gpu.program import load_program
from engine.layouts import VEGETATION_MATERIAL_ID as VEGETATION_MATERIAL
from systems.vegetation.impostors import ImpostorSet

__all__ = ["InstancedRenderer", "InstanceCache", "gather_instances", "VEGETATION_MATERIAL", "TEXTURES"]

TEXTURES = "vegetation.textures"  # frame-graph name of the texture array
_INSTANCE = ("3f 1f 1f/i", "in_offset", "in_yaw", "in_scale")


class InstanceCache:
    """All batches' instances packed and sorted by model; rebuilt only when the batches change.

    A batch's arrays are never edited in place (a re-scattered chunk is a new
    batch), so the batch objects, their sizes and chunks identify the content.
    """

    def __init__(self, n_models: int) -> None:
        self.n_models = n_models
        self.key: tuple[tuple[Any, ...], ...] | None = None
        self.generation = 0  # counts the repacks: a change of the instance set
        self.packed = np.empty((0, 5), np.float32)
        self.bounds = np.zeros(n_models + 1, np.int64)

    def update(self, batches: Iterable[Any]) -> None:
        """Repack when the set of batches (or their sizes) differs from last time."""
        parts = [b for b in batches if len(b.model)]
        key = tuple((id(b), len(b.model), getattr(b, "chunk", None)) for b in parts)
        if key == self.key:
            return
        self.key = key
        self.generation += 1
        if not parts:
            self.packed = np.empty((0, 5), np.float32)
            self.bounds = np.zeros(self.n_models + 1, np.int64)
            return
        model = np.concatenate([b.model for b in parts]).astype(np.int64)
        packed = np.concatenate([np.concatenate([b.position for b in parts]),
                                 np.concatenate([b.yaw for b in parts])[:, None],
                                 np.concatenate([b.scale for b in parts])[:, None]], axis=1)
        keep = model < self.n_models
        model, packed = model[keep], packed[keep]
        order = np.argsort(model, kind="stable")
        self.packed = np.ascontiguousarray(packed[order], np.float32)
        self.bounds = np.searchsorted(model[order], np.arange(self.n_models + 1))

    def visible(self, camera: np.ndarray, cull: np.ndarray, centre: Any = None,
                radius: float = 0.0) -> list[np.ndarray]:
        """Per model id: float32 [n, 5] (x, y, z, yaw, scale) within its cull distance, and,
        given a `centre`, within `radius` of it on the ground plane (a shadow cascade)."""
        d2 = ((self.packed[:, :3] - np.asarray(camera, np.float32)) ** 2).sum(axis=1)
        keep_c = None
        if centre is not None:
            c = np.asarray(centre, np.float32)
            keep_c = ((self.packed[:, [0, 2]] - c[[0, 2]]) ** 2).sum(axis=1) <= radius * radius
        out = []
        for m in range(self.n_models):
            lo, hi = self.bounds[m], self.bounds[m + 1]
            keep = d2[lo:hi] <= float(cull[m]) ** 2
            if keep_c is not None:
                keep &= keep_c[lo:hi]
            out.append(self.packed[lo:hi][keep])
        return out


def gather_instances(batches: Iterable[Any], n_models: int, camera: np.ndarray,
                     cull: np.ndarray) -> list[np.ndarray]:
    """Per model id: float32 [n, 5] (x, y, z, yaw, scale) of instances within its cull distance.

    `batches` have `model`, `position`, `yaw`, `scale` arrays; `cull` [n_models] in metres.
    """
    cache = InstanceCache(n_models)
    cache.update(batches)
    return cache.visible(camera, cull)


class InstancedRenderer:
    """GPU side of a model library: buffers, VAOs, texture array, the two programs."""

    def __init__(self, gl: moderngl.Context, library: ModelLibrary, cull: np.ndarray | None = None) -> None:
        self.gl = gl
        self.library = library
        n = len(library.models)
        self.cull = np.full(n, 500.0, np.float32) if cull is None else np.asarray(cull, np.float32)
        self.program = load_program(gl, "vegetation/gbuffer.vert", "vegetation/gbuffer.frag")
        self.depth_program = load_program(gl, "vegetation/shadow.vert", "vegetation/shadow.frag")
        layers = library.layers
        size = library.layer_size
        self.texture = gl.texture_array((size, size, layers.shape[0]), 4, layers.tobytes())
        self.texture.build_mipmaps()
        self.texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        # one instance buffer per model for each kind: the G-buffer's set (culled around the
        # camera) and the depth set (culled around the shadow cascade being drawn)
        # (and the impostor set: the G-buffer's plants beyond the impostor distance)
        kinds = ("gbuffer", "depth", "impostor")
        self.instances = {k: [gl.buffer(reserve=5 * 4 * 64, dynamic=True) for _ in range(n)]
                          for k in kinds}
        self.capacity = {k: [64] * n for k in kinds}
        self.counts_by_kind = {k: [0] * n for k in kinds}
        self.impostors: Any = None  # an ImpostorSet once `enable_impostors` ran
        self.counts = self.counts_by_kind["gbuffer"]
        self.cache = InstanceCache(n)
        self.buffers = [(gl.buffer(p.vertices.tobytes()), gl.buffer(p.indices.tobytes()))
                        for p in library.parts]
        self.vaos: list[dict[str, Any]] = [{} for _ in library.parts]
        self._build_vaos(range(n))

    def _build_vaos(self, models: Iterable[int]) -> None:
        wanted = set(models)
        for i, part in enumerate(self.library.parts):
            if part.model not in wanted:
                continue
            for vao in self.vaos[i].values():
                vao.release()
            vbo, ibo = self.buffers[i]
            self.vaos[i] = {
                "gbuffer": self.program.vertex_array(
                    [(vbo, "3f 2f 3f", "in_position", "in_uv", "in_normal"),
                     (self.instances["gbuffer"][part.model], *_INSTANCE)],
                    index_buffer=ibo, index_element_size=4),
                "depth": self.depth_program.vertex_array(
                    [(vbo, "3f 2f 3x4", "in_position", "in_uv"),
                     (self.instances["depth"][part.model], *_INSTANCE)],
                    index_buffer=ibo, index_element_size=4),
            }

    def enable_impostors(self) -> None:
        """Capture every model's impostor cards (once)."""
        if self.impostors is None:
            self.impostors = ImpostorSet(self.gl, self)
            self.impostors.build_vaos(self.instances)

    def upload(self, batches: Iterable[Any], camera: np.ndarray,
               impostor_distance: float = 0.0) -> list[int]:
        """Cull and upload this frame's instances; return the count per model drawn as
        meshes. With impostors enabled and `impostor_distance` > 0, plants beyond it go to
        the impostor set instead."""
        self.cache.update(batches)
        visible = self.cache.visible(camera, self.cull)
        if self.impostors is None or impostor_distance <= 0.0:
            self.write_instances([v[:0] for v in visible], "impostor")
            return self.write_instances(visible, "gbuffer")
        cam = np.asarray(camera, np.float32)
        near, far = [], []
        for v in visible:
            close = ((v[:, :3] - cam) ** 2).sum(axis=1) <= impostor_distance ** 2
            near.append(v[close])
            far.append(v[~close])
        self.write_instances(far, "impostor")
        return self.write_instances(near, "gbuffer")

    def write_instances(self, per_model: list[np.ndarray], kind: str) -> list[int]:
        """Upload per-model instance arrays as the `kind` set; return the count per model."""
        grown = []
        buffers, capacity, counts = self.instances[kind], self.capacity[kind], \
            self.counts_by_kind[kind]
        for m, data in enumerate(per_model):
            n = len(data)
            if n > capacity[m]:
                capacity[m] = max(n, 2 * capacity[m])
                buffers[m].release()
                buffers[m] = self.gl.buffer(reserve=capacity[m] * 20, dynamic=True)
                grown.append(m)
            if n:
                buffers[m].write(data.tobytes())
            counts[m] = n
        if grown:
            self._build_vaos(grown)
            if self.impostors is not None:
                self.impostors.build_vaos(self.instances)
        return list(counts)

    def draw(self, view_proj: Any, kind: str = "gbuffer") -> int:
        """Draw every part with its model's uploaded instances; return the instances drawn.

        `kind` is "gbuffer" (colour targets) or "depth" (shadow map). The caller
        has bound the texture array (ctx.bind) and the framebuffer; the pass's declared state
        sets depth testing.
        """
        prog = self.program if kind == "gbuffer" else self.depth_program
        matrix = "u_view_proj" if kind == "gbuffer" else "u_light_view_proj"
        prog[matrix].write(view_proj)
        drawn = set()
        counts = self.counts_by_kind[kind]
        for i, part in enumerate(self.library.parts):
            n = counts[part.model]
            if n == 0:
                continue
            _set(prog, "u_layer", part.layer)
            _set(prog, "u_dissolve", part.dissolve)
            if kind == "gbuffer":
                _set(prog, "u_kd", part.kd)
                _set(prog, "u_specular", part.specular)
                _set(prog, "u_shininess", part.shininess)
            self.vaos[i][kind].render(instances=n)
            drawn.add(part.model)
        return sum(counts[m] for m in drawn)

    def release(self) -> None:
        """Free every GPU object."""
        for vaos in self.vaos:
            for vao in vaos.values():
                vao.release()
        for vbo, ibo in self.buffers:
            vbo.release()
            ibo.release()
        if self.impostors is not None:
            self.impostors.release()
            self.impostors = None
        for bufs in self.instances.values():
            for b in bufs:
                b.release()
        self.texture.release()
        self.program.release()
        self.depth_program.release()


def _set(program: Any, name: str, value: Any) -> None:
    uniform = program.get(name, None)
    if uniform is not None:
        uniform.value = value
