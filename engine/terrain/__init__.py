"""Terrain generation (report chapter 1.1): noise octaves, diamond-square, smoothing, biomes,
rivers, materials and normals, as vectorised NumPy over structure-of-arrays vertex data."""

from .materials import MATERIAL_COLORS, MATERIAL_NAMES, Material
from .pipeline import TILE_EXACT, TerrainArrays, generate_tile, generate_world
from .recipe import DesertSpec, LakeSpec, MountainSpec, RiverSpec, WorldRecipe

__all__ = [
    "Material",
    "MATERIAL_NAMES",
    "MATERIAL_COLORS",
    "TerrainArrays",
    "WorldRecipe",
    "MountainSpec",
    "DesertSpec",
    "LakeSpec",
    "RiverSpec",
    "generate_world",
    "generate_tile",
    "TILE_EXACT",
]
