"""Layouts shared by Python, GLSL and OpenCL, defined once here and injected as #defines.

Every shader gets `shader_defines()` (G-buffer attachment locations, material ids, the
atmosphere's constants);
a test fails if a shader or kernel restates one of these values as a literal.
"""

from __future__ import annotations

from engine.sky_model import atmosphere_defines
from engine.terrain.materials import Material

__all__ = ["GBUFFER_LAYOUT", "VEGETATION_MATERIAL_ID", "TERRAIN_MATERIALS",
           "CLIPMAP_MATERIAL_SLOTS", "shader_defines"]

# (name, format, clear): colour attachments in location order, then the depth target
GBUFFER_LAYOUT: tuple[tuple[str, str], ...] = (
    ("albedo", "rgba8"),    # rgb base colour (sRGB)
    ("normal", "rgba16f"),  # xyz world-space unit normal, w = 1 where geometry was drawn
    ("material", "rgba8"),  # r specular strength, g shininess / 256, b material id / 255
    ("depth", "depth24"),   # window-space depth
)
TERRAIN_MATERIALS = len(Material)  # terrain material ids are 0 .. TERRAIN_MATERIALS - 1
CLIPMAP_MATERIAL_SLOTS = 8  # material weights the clipmap vertex carries (two vec4)
VEGETATION_MATERIAL_ID = 17  # G-buffer material id of plants


def shader_defines() -> dict[str, object]:
    """The shared constants as GLSL #defines (every program gets them)."""
    out: dict[str, object] = {f"GBUFFER_{name.upper()}": i
                              for i, (name, fmt) in enumerate(GBUFFER_LAYOUT) if fmt != "depth24"}
    out.update(TERRAIN_MATERIALS=TERRAIN_MATERIALS, CLIPMAP_MATERIAL_SLOTS=CLIPMAP_MATERIAL_SLOTS,
               VEGETATION_MATERIAL_ID=float(VEGETATION_MATERIAL_ID))
    out.update(atmosphere_defines())
    return out
