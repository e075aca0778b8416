"""Layouts shared by Python, GLSL and OpenCL, defined once here and injected as #defines.

Every shader gets `shader_defines()` (G-buffer attachment locations and encoding, material
ids, array lengths shared with uniforms, the atmosphere's constants);
a test fails if a shader or kernel restates one of these values as a literal.
"""

from __future__ import annotations

from engine.sky_model import atmosphere_defines
from engine.terrain.materials import Material

__all__ = ["GBUFFER_LAYOUT", "VEGETATION_MATERIAL_ID", "TERRAIN_MATERIALS",
           "CLIPMAP_MATERIAL_SLOTS", "CLIPMAP_SPLAT_LAYERS", "CLIPMAP_SPLAT_TAPS",
           "GBUFFER_SHININESS_SCALE", "GBUFFER_MATERIAL_ID_SCALE",
           "SHADOW_CASCADES_MAX", "SSAO_MAX_SAMPLES", "shader_defines"]

# (name, format, clear): colour attachments in location order, then the depth target
GBUFFER_LAYOUT: tuple[tuple[str, str], ...] = (
    ("albedo", "rgba8"),    # rgb base colour (sRGB)
    ("normal", "rgba16f"),  # xyz world-space unit normal, w = 1 where geometry was drawn
    ("material", "rgba8"),  # r specular strength, g shininess / 256, b material id / 255
    ("depth", "depth24"),   # window-space depth
)
TERRAIN_MATERIALS = len(Material)  # terrain material ids are 0 .. TERRAIN_MATERIALS - 1
CLIPMAP_MATERIAL_SLOTS = 8  # material weights the clipmap vertex carries (two vec4)
CLIPMAP_SPLAT_LAYERS = 6  # splat texture layers (engine.terrain.clipmap.splat.LAYERS)
CLIPMAP_SPLAT_TAPS = 3  # layers a clipmap pixel samples at most: those of largest weight
VEGETATION_MATERIAL_ID = 17  # G-buffer material id of plants
# the material target stores shininess / GBUFFER_SHININESS_SCALE and the material id /
# GBUFFER_MATERIAL_ID_SCALE (ids 0..255 land on the unorm8 steps exactly)
GBUFFER_SHININESS_SCALE = 256.0
GBUFFER_MATERIAL_ID_SCALE = 255.0
SHADOW_CASCADES_MAX = 4  # tiles of the shadow atlas; the lighting uniforms' array length
SSAO_MAX_SAMPLES = 64  # the report SSAO's kernel (a uniform array of this length)


def shader_defines() -> dict[str, object]:
    """The shared constants as GLSL #defines (every program gets them)."""
    out: dict[str, object] = {f"GBUFFER_{name.upper()}": i
                              for i, (name, fmt) in enumerate(GBUFFER_LAYOUT) if fmt != "depth24"}
    out.update(TERRAIN_MATERIALS=TERRAIN_MATERIALS, CLIPMAP_MATERIAL_SLOTS=CLIPMAP_MATERIAL_SLOTS,
               CLIPMAP_SPLAT_LAYERS=CLIPMAP_SPLAT_LAYERS, CLIPMAP_SPLAT_TAPS=CLIPMAP_SPLAT_TAPS,
               VEGETATION_MATERIAL_ID=float(VEGETATION_MATERIAL_ID),
               GBUFFER_SHININESS_SCALE=GBUFFER_SHININESS_SCALE,
               GBUFFER_MATERIAL_ID_SCALE=GBUFFER_MATERIAL_ID_SCALE,
               SHADOW_CASCADES_MAX=SHADOW_CASCADES_MAX, SSAO_MAX_SAMPLES=SSAO_MAX_SAMPLES)
    out.update(atmosphere_defines())
    return out
