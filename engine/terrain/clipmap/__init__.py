"""Geometry clipmaps: ring geometry, level placement, toroidal updates, culling, splat textures.

Pure NumPy; the GL side lives in `systems.clipmap`, `systems.clipmap_levels` and `systems.clipmap_draw`.
"""

from engine.terrain.clipmap.culling import boxes_visible, frustum_planes
from engine.terrain.clipmap.geometry import (
    ClipmapConfig,
    Draw,
    Patch,
    build_patches,
    expected_counts,
    level_counts,
    level_draws,
    world_triangles,
)
from engine.terrain.clipmap.placement import Placement, place_levels
from engine.terrain.clipmap.source import (
    ArrayHeightSource,
    FunctionHeightSource,
    HeightSource,
    ViewHeightSource,
    mirror_index,
)
from engine.terrain.clipmap.toroidal import ToroidalCache, Upload, plan_update, split_wrap

__all__ = [
    "ClipmapConfig", "Draw", "Patch", "build_patches", "expected_counts", "level_counts",
    "level_draws", "world_triangles", "Placement", "place_levels", "ArrayHeightSource",
    "FunctionHeightSource", "HeightSource", "ViewHeightSource", "mirror_index", "ToroidalCache", "Upload",
    "plan_update", "split_wrap", "boxes_visible", "frustum_planes",
]
