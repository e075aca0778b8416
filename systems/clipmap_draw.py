"""The clipmap draw system: toroidal texture uploads and the "gbuffer.clipmap" pass.

Vertex buffers of the seven patch kinds are built once; each draw sets the patch
corner, level and scale as uniforms. Heights live in an r32f texture array (one
layer per level), normals with the material id in alpha in an rgba8 array; both
are imported into the frame graph, as is the packed splat texture array (colour
parameter and normal of each layer in one texel), so the pass gets its units from
the graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import esper
import moderngl
import numpy as np

from engine.app import App
from engine.components import Camera
from engine.frame_data import FrameData
from engine.gpu.pass_context import PassContext
from engine.gpu.program import load_program
from engine.gpu.resources import OPAQUE, PassState, Stage
from engine.schedule import Phase, System
from engine.settings import SettingsGroup, setting
from engine.terrain.clipmap.culling import boxes_visible, frustum_planes
from engine.terrain.clipmap.geometry import build_patches, level_draws
from engine.terrain.clipmap.splat import material_defines, material_uniforms, splat_packed
from systems.clipmap_levels import Clipmap, update_clipmap
from systems.gbuffer import GBUFFER_WRITES
from systems.shadow import add_caster, each_cascade

__all__ = ["ClipmapDrawSystem", "TerrainSettings", "TEXTURES", "BYTES_PER_TEXEL", "encode_normals"]

TEXTURES = ("clipmap.height", "clipmap.normal", "clipmap.splat")
BYTES_PER_TEXEL = 4 + 4  # r32f height + rgba8 normal/material
SPLAT_SIZE = 128  # texels per side of each splat layer


def encode_normals(normal: np.ndarray, material: np.ndarray) -> np.ndarray:
    """Normals (h, w, 3) and material ids (h, w) as rgba8 texels: xyz * 0.5 + 0.5, id."""
    out = np.empty(normal.shape[:2] + (4,), np.uint8)
    out[..., :3] = np.clip(np.rint((normal * 0.5 + 0.5) * 255.0), 0, 255)
    out[..., 3] = material
    return out


def _set(program: Any, name: str, value: Any) -> None:
    """Set a uniform when the compiled program still has it (the driver drops unused ones)."""
    uniform = program.get(name, None)
    if uniform is not None:
        uniform.value = value


@dataclass(slots=True)
class TerrainSettings(SettingsGroup):
    """How the clipmap terrain maps its splat layers."""

    group = "terrain"
    mapping: str = setting("planar", "planar: the report's top projection alone (cliffs "
                           "streak); triplanar (the high preset): steep ground also sampled in "
                           "the two vertical planes, so cliffs keep flat ground's texel "
                           "density (1.6x the pass on llvmpipe, which runs the branch's taps "
                           "everywhere)", choices=("planar", "triplanar"))


class ClipmapDrawSystem(System):
    """Uploads newly exposed texels of each level and picks the patches its passes draw."""

    name = "clipmap_draw"
    phase = Phase.RENDER
    reads = (Clipmap, Camera, FrameData)
    after = ("view",)
    before = ("present",)

    def __init__(self, clip: Clipmap, seed: int) -> None:
        self.clip = clip
        self.seed = seed
        self.patches = build_patches(clip.config)
        self.program: Any = None
        self.depth_program: Any = None
        self.textures: dict[str, Any] = {}
        self.draws: list[tuple[int, Any, tuple[int, int]]] = []
        self.light_draws: dict[int, list[tuple[int, Any, tuple[int, int]]]] = {}
        self.settings: TerrainSettings | None = None
        self._mapping = "planar"  # what the G-buffer program was compiled for

    def declare(self, app: App) -> None:
        """Import the level and splat textures into the graph; declare the two passes."""
        self.settings = app.settings.add(TerrainSettings)
        size = self.clip.config.texture_size
        fmt = {"clipmap.height": "r32f", "clipmap.normal": "rgba8", "clipmap.splat": "rgba8"}
        for name in TEXTURES:
            side = SPLAT_SIZE if "splat" in name else size
            app.graph.import_texture(name, fmt[name], (side, side),
                                     lambda n=name: self.textures.get(n), kind="array")
        app.graph.add_pass("gbuffer.clipmap", self.draw, stage=Stage.GEOMETRY, reads=TEXTURES,
                           writes=GBUFFER_WRITES, state=OPAQUE, prepare=self.prepare)
        add_caster(app, "clipmap", self.draw_depth, reads=TEXTURES[:2], prepare=self.prepare,
                   terrain=True)

    def prepare(self, gl: moderngl.Context) -> None:
        """Create textures, buffers and programs once."""
        if self.program is None:
            self._create_gl(gl, self.clip.config)

    def set_debug(self, app: App, mode: str | None) -> None:
        """Show levels in colour or as wireframe: the G-buffer pass's declared state changes."""
        self.clip.debug = mode
        app.graph.get_pass("gbuffer.clipmap").state = PassState(
            depth_test=True, wireframe=mode == "wireframe")

    def _mapping_wanted(self) -> str:
        return self.settings.mapping if self.settings is not None else "planar"

    @staticmethod
    def _shading_defines(mapping: str) -> dict[str, object]:
        """The G-buffer program's #defines: the material table and the mapping."""
        return {**material_defines(), "TRIPLANAR": int(mapping == "triplanar")}

    def _create_gl(self, gl: moderngl.Context, cfg: Any) -> None:
        """GL objects: patch VAOs, level texture arrays, the splat texture array, programs."""
        defines = material_defines()
        self._mapping = self._mapping_wanted()
        self.program = load_program(gl, "clipmap/clipmap.vert", "clipmap/clipmap.frag",
                                    self._shading_defines(self._mapping))
        self.depth_program = load_program(gl, "clipmap/clipmap.vert", "common/depth_only.frag",
                                          defines)
        constants: dict[str, Any] = {"u_clip_n": cfg.n, "u_tex_mask": cfg.texture_size - 1,
                                     "u_blend_w": float(cfg.blend_width),
                                     "u_tile_m": float(self.clip.tile_m), **material_uniforms()}
        for prog in (self.program, self.depth_program):
            for name, value in constants.items():
                _set(prog, name, value)
        self.vaos, self.depth_vaos = {}, {}
        self.buffers = []
        for kind, patch in self.patches.items():
            vbo = gl.buffer(patch.vertices.astype(np.float32).tobytes())
            ibo = gl.buffer(patch.indices.astype(np.uint32).tobytes())
            self.buffers += [vbo, ibo]
            self.vaos[kind] = self.program.vertex_array([(vbo, "2f", "in_grid")],
                                                        index_buffer=ibo, index_element_size=4)
            self.depth_vaos[kind] = self.depth_program.vertex_array(
                [(vbo, "2f", "in_grid")], index_buffer=ibo, index_element_size=4)
        size, levels = cfg.texture_size, cfg.levels
        height = gl.texture_array((size, size, levels), 1, dtype="f4")
        normal = gl.texture_array((size, size, levels), 4, dtype="f1")
        for tex in (height, normal):
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        packed = splat_packed(SPLAT_SIZE, seed=self.seed)
        splat = gl.texture_array((SPLAT_SIZE, SPLAT_SIZE, packed.shape[0]), 4, packed.tobytes())
        splat.build_mipmaps()
        splat.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        splat.repeat_x = splat.repeat_y = True
        self.textures = dict(zip(TEXTURES, (height, normal, splat), strict=True))

    def run(self, app: App, dt: float) -> None:
        """Write the planned uploads into the level textures; cull the patches to draw."""
        clip = self.clip
        if app.gl is None:
            return
        self.prepare(app.gl)
        if clip.placement is None:
            cams = [c for _, c in esper.get_component(Camera)]
            if not cams:
                return
            update_clipmap(clip, cams[0].position)
        self._upload()
        frame = app.resources.get(FrameData)
        self.draws = self.visible_draws(frame)
        self.light_draws = {} if frame is None else \
            {c.index: self.visible_draws(frame, c.matrix) for c in frame.cascades if c.redraw}
        cfg = clip.config
        total = sum(len(level_draws(cfg, lvl)) for lvl in range(cfg.levels))
        clip.stats.draws, clip.stats.culled = len(self.draws), total - len(self.draws)
        clip.stats.triangles = sum(len(self.patches[d.kind].indices) for _, d, _ in self.draws
                                   if d.kind != "degenerate" or clip.close_seams)

    def _upload(self) -> None:
        """Write every level's planned uploads; count the bytes."""
        clip = self.clip
        assert clip.placement is not None
        written = 0
        src = clip.source
        height, normal = self.textures["clipmap.height"], self.textures["clipmap.normal"]
        for lvl, plan in enumerate(clip.pending):
            step = 1 << lvl
            for u in plan:
                h, n, mat = src.sample(u.x0 * step, u.z0 * step, u.w, u.h, step)
                viewport = (u.tx, u.tz, lvl, u.w, u.h, 1)
                height.write(np.ascontiguousarray(h, np.float32).tobytes(), viewport=viewport)
                normal.write(encode_normals(n, mat).tobytes(), viewport=viewport)
                written += u.texels * BYTES_PER_TEXEL
            origin = clip.placement.origins[lvl]
            clip.uploaded[lvl] = (int(origin[0]) >> lvl, int(origin[1]) >> lvl)
        clip.pending = [[] for _ in clip.pending]
        clip.dirty.clear()
        clip.stats.bytes_uploaded = written
        clip.stats.bytes_total += written
        clip.stats.frames += 1

    def visible_draws(self, frame: FrameData | None,
                      view_proj: Any = None) -> list[tuple[int, Any, tuple[int, int]]]:
        """(level, draw, absolute patch corner in level cells) of every patch to draw.

        Patches outside the frustum of `view_proj` (default: the camera's) are left out.
        """
        clip = self.clip
        cfg, place, src = clip.config, clip.placement, clip.source
        assert place is not None, "visible_draws before the levels were placed"
        out, lo, hi = [], [], []
        ymin, ymax = src.height_range
        for lvl in range(cfg.levels):
            base = place.origins[lvl] >> lvl
            scale = src.spacing * (1 << lvl)
            for d in level_draws(cfg, lvl, tuple(place.trims[lvl])):
                corner = (int(base[0] + d.offset[0]), int(base[1] + d.offset[1]))
                w, h = self.patches[d.kind].size
                x0 = src.origin[0] + corner[0] * scale
                z0 = src.origin[1] + corner[1] * scale
                lo.append((x0, ymin, z0))
                hi.append((x0 + w * scale, ymax, z0 + h * scale))
                out.append((lvl, d, corner))
        if not clip.culling or frame is None:
            return out
        planes = frustum_planes(frame.view_proj if view_proj is None else view_proj)
        keep = boxes_visible(planes, np.array(lo), np.array(hi))
        return [item for item, k in zip(out, keep, strict=True) if k]

    def _prepare(self, ctx: PassContext, prog: Any, frame: FrameData) -> None:
        """Bind the pass's textures and set the per-frame uniforms of `prog`."""
        clip = self.clip
        ctx.bind(prog)
        frame.apply(prog)
        src, cfg = clip.source, clip.config
        _set(prog, "u_world_origin", src.origin)
        _set(prog, "u_spacing", src.spacing)
        _set(prog, "u_viewer", (clip.viewer_used[0], clip.viewer_used[2]))
        _set(prog, "u_coarsest", cfg.levels - 1)
        _set(prog, "u_debug", {"clipmap-levels": 1, "texel-density": 2}.get(clip.debug or "", 0))
        _set(prog, "u_morph", int(clip.morph))

    def _draw_patches(self, prog: Any, vaos: dict[str, Any],
                      draws: list[tuple[int, Any, tuple[int, int]]]) -> int:
        """Draw the given patches with `prog`; return the triangles submitted."""
        tris = 0
        for lvl, d, corner in draws:
            if d.kind == "degenerate" and not self.clip.close_seams:
                continue
            prog["u_level"].value = lvl
            prog["u_scale"].value = float(1 << lvl)
            prog["u_patch"].value = corner
            vaos[d.kind].render()
            tris += len(self.patches[d.kind].indices)
        return tris

    def draw(self, ctx: PassContext) -> None:
        """Draw the patches picked this frame into the G-buffer."""
        frame = ctx.frame
        if self.program is None or frame is None or self.clip.placement is None:
            return
        if self._mapping_wanted() != self._mapping:  # the mapping is compiled in
            self.program.rebuild(self._shading_defines(self._mapping_wanted()))
            self._mapping = self._mapping_wanted()
        self._prepare(ctx, self.program, frame)
        self._draw_patches(self.program, self.vaos, self.draws)

    def draw_depth(self, ctx: PassContext) -> None:
        """Shadow caster: into each cascade redrawn now, the patches inside its frustum."""
        frame = ctx.frame
        if self.depth_program is None or self.clip.placement is None or frame is None:
            return
        prog = self.depth_program
        self._prepare(ctx, prog, frame)
        for cas in each_cascade(ctx):
            prog["u_view_proj"].write(cas.matrix)
            self._draw_patches(prog, self.depth_vaos, self.light_draws.get(cas.index, []))

    def teardown(self, app: App) -> None:
        """Free GL objects."""
        if self.program is None:
            return
        for obj in [*self.vaos.values(), *self.depth_vaos.values(), *self.buffers,
                    *self.textures.values(), self.program, self.depth_program]:
            obj.release()
        self.program = None
