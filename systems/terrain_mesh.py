"""A static terrain mesh from a height function, drawn into the G-buffer.

This is the engine's simplest terrain: one grid mesh with per-vertex normals
and material colours, good for small scenes and tests. Large worlds use the
clipmap instead.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import esper
import moderngl
import numpy as np

from engine.app import App
from engine.gpu.pass_context import PassContext
from engine.gpu.program import load_program
from engine.gpu.resources import OPAQUE, Stage
from engine.schedule import Phase, System
from engine.terrain.clipmap.source import slope_materials
from engine.terrain.materials import MATERIAL_COLORS, Material
from systems.gbuffer import GBUFFER_WRITES
from systems.shadow import add_caster, each_cascade

__all__ = ["TerrainMesh", "TerrainMeshSystem", "terrain_mesh", "grid_mesh", "rolling_hills"]

HeightFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

# albedo (sRGB) per Material id; the sea bed is drawn as wet sand under the water
_ALBEDO = {int(m): tuple(c / 255.0 for c in rgb) for m, rgb in MATERIAL_COLORS.items()}
_ALBEDO[int(Material.SEA_BED)] = (0.45, 0.42, 0.32)
_LUT = np.array([_ALBEDO[i] for i in range(max(_ALBEDO) + 1)], np.float32)


@dataclass(slots=True)
class TerrainMesh:
    """A height field drawn as one mesh: heights (rows = z), spacing, origin, colours."""

    heights: np.ndarray
    spacing: float = 2.0
    origin: tuple[float, float] = (0.0, 0.0)
    uniform_albedo: tuple[float, float, float] | None = None  # tests: one colour everywhere
    normals: np.ndarray | None = None  # float32[h, w, 3]; computed from heights when None
    materials: np.ndarray | None = None  # uint8[h, w] Material ids; from height/slope when None
    gpu: dict[str, Any] = field(default_factory=dict)

    def height_at(self, x: float, z: float) -> float:
        """Bilinearly interpolated height at world (x, z), clamped to the mesh."""
        h = self.heights
        fx = np.clip((x - self.origin[0]) / self.spacing, 0, h.shape[1] - 1.001)
        fz = np.clip((z - self.origin[1]) / self.spacing, 0, h.shape[0] - 1.001)
        i, j = int(fz), int(fx)
        tz, tx = fz - i, fx - j
        top = h[i, j] * (1 - tx) + h[i, j + 1] * tx
        bottom = h[i + 1, j] * (1 - tx) + h[i + 1, j + 1] * tx
        return float(top * (1 - tz) + bottom * tz)


def rolling_hills(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """A smooth test landscape: long ridges, a few hills and a valley, in metres."""
    h = 28.0 * np.sin(x / 67.0) * np.cos(z / 53.0)
    h += 14.0 * np.sin((x + z) / 31.0) + 6.0 * np.cos(x / 13.0 - z / 17.0)
    for cx, cz, r, a in ((120, -80, 70, 60), (-150, -200, 90, 80), (60, -260, 50, -25)):
        h += a * np.exp(-((x - cx) ** 2 + (z - cz) ** 2) / (2 * r * r))
    return h.astype(np.float32)


def grid_mesh(heights: np.ndarray, spacing: float, origin: tuple[float, float],
              normals: np.ndarray | None = None,
              materials: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Vertices (position, normal, albedo, material) and triangle indices of a height grid."""
    rows, cols = heights.shape
    z, x = np.mgrid[0:rows, 0:cols].astype(np.float32)
    x = origin[0] + x * spacing
    z = origin[1] + z * spacing
    if normals is None:
        dz, dx = np.gradient(heights.astype(np.float32), spacing)
        n = np.stack([-dx, np.ones_like(dx), -dz], axis=-1)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
    else:
        n = normals.astype(np.float32)
    mat = slope_materials(heights, n) if materials is None else materials
    albedo = _LUT[mat]
    pos = np.stack([x, heights, z], axis=-1)
    verts = np.concatenate([pos, n, albedo, mat[..., None].astype(np.float32)], axis=-1)
    i = np.arange(rows * cols, dtype=np.uint32).reshape(rows, cols)
    a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
    tris = np.stack([a, c, b, b, c, d], axis=-1).reshape(-1)
    return {"vertices": verts.reshape(-1, 10).astype(np.float32), "indices": tris}


class TerrainMeshSystem(System):
    """Uploads every `TerrainMesh` once and hands the frame's meshes to its two passes."""

    name = "terrain_mesh"
    phase = Phase.RENDER
    writes = (TerrainMesh,)  # its GPU buffers, uploaded once into `mesh.gpu`
    before = ("present",)

    def __init__(self) -> None:
        self.program: Any = None
        self.depth_program: Any = None
        self.meshes: list[TerrainMesh] = []

    def prepare(self, gl: moderngl.Context) -> None:
        """The G-buffer and depth programs."""
        if self.program is None:
            self.program = load_program(gl, "terrain_mesh/mesh.vert", "terrain_mesh/mesh.frag")
            self.depth_program = load_program(gl, "terrain_mesh/depth.vert",
                                              "common/depth_only.frag")

    def run(self, app: App, dt: float) -> None:
        """Upload meshes that have no GPU buffers yet; remember this frame's meshes."""
        self.meshes = [mesh for _, mesh in esper.get_component(TerrainMesh)]
        if app.gl is None:
            return
        self.prepare(app.gl)
        for mesh in self.meshes:
            if "vao" not in mesh.gpu:
                self._upload(app.gl, mesh)

    def draw(self, ctx: PassContext) -> None:
        """Draw the meshes into the G-buffer."""
        frame = ctx.frame
        if frame is None or self.program is None:
            return
        frame.apply(self.program)
        for mesh in self.meshes:
            if "vao" in mesh.gpu:
                mesh.gpu["vao"].render()

    def draw_depth(self, ctx: PassContext) -> None:
        """Draw the meshes' depth into each cascade redrawn now (shadow caster)."""
        frame = ctx.frame
        if frame is None or self.depth_program is None:
            return
        frame.apply(self.depth_program)
        for cas in each_cascade(ctx):
            self.depth_program["u_light_view_proj"].write(cas.matrix)
            for mesh in self.meshes:
                if "depth_vao" in mesh.gpu:
                    mesh.gpu["depth_vao"].render()

    def _upload(self, gl: moderngl.Context, mesh: TerrainMesh) -> Any:
        """Create the mesh's vertex and index buffers once."""
        data = grid_mesh(mesh.heights, mesh.spacing, mesh.origin, mesh.normals, mesh.materials)
        if mesh.uniform_albedo is not None:
            data["vertices"][:, 6:9] = mesh.uniform_albedo
        vbo = gl.buffer(data["vertices"].tobytes())
        ibo = gl.buffer(data["indices"].tobytes())
        vao = self.program.vertex_array([(vbo, "3f 3f 3f 1f", "in_position", "in_normal",
                                          "in_albedo", "in_material")], index_buffer=ibo,
                                        index_element_size=4)
        depth_vao = self.depth_program.vertex_array([(vbo, "3f 28x", "in_position")],
                                                    index_buffer=ibo, index_element_size=4)
        mesh.gpu.update(vbo=vbo, ibo=ibo, vao=vao, depth_vao=depth_vao)
        return vao

    def teardown(self, app: App) -> None:
        """Free GPU buffers."""
        for mesh in self.meshes:
            for obj in mesh.gpu.values():
                obj.release()
            mesh.gpu.clear()
        for program in (self.program, self.depth_program):
            if program is not None:
                program.release()
        self.program = self.depth_program = None


def terrain_mesh(app: App) -> None:
    """Feature: the mesh system, its `gbuffer.terrain` pass and its shadow caster."""
    system = app.add_system(TerrainMeshSystem())
    assert isinstance(system, TerrainMeshSystem)
    app.graph.add_pass("gbuffer.terrain", system.draw, stage=Stage.GEOMETRY,
                       writes=GBUFFER_WRITES, state=OPAQUE, prepare=system.prepare)
    add_caster(app, "terrain", system.draw_depth, prepare=system.prepare, terrain=True)
