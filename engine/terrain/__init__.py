"""Terrain generation (report chapter 1.1): noise octaves, diamond-square, smoothing, biomes,
rivers, materials and normals, as vectorised NumPy over structure-of-arrays vertex data."""

from .diamond_square import diamond_square, flatland
from .interp import bilin_ipol, bilinear_grid, bilinear_points
from .materials import MATERIAL_COLORS, MATERIAL_NAMES, Material
from .normals import normals_from_heights
from .pipeline import TILE_EXACT, TerrainArrays, generate_tile, generate_world
from .placement import default_recipe
from .recipe import DesertSpec, LakeSpec, MountainSpec, RiverSpec, WorldRecipe
from .smoothing import smooth_by_material

# Bumped whenever the same recipe generates a different world (cached worlds carry it):
# 2: lakes are basins holding water at their level
GENERATOR_REVISION = 3

__all__ = [
    "GENERATOR_REVISION",
    "Material",
    "MATERIAL_NAMES",
    "MATERIAL_COLORS",
    "TerrainArrays",
    "WorldRecipe",
    "default_recipe",
    "MountainSpec",
    "DesertSpec",
    "LakeSpec",
    "RiverSpec",
    "generate_world",
    "generate_tile",
    "TILE_EXACT",
    "bilin_ipol",
    "bilinear_grid",
    "bilinear_points",
    "diamond_square",
    "flatland",
    "normals_from_heights",
    "smooth_by_material",
]
