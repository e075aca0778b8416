"""World data for the world-store benchmarks: the real generator when present, else hills."""

from __future__ import annotations

import numpy as np

from engine.world import VertexArrays

__all__ = ["tile_source", "synthetic_tile"]


def synthetic_tile(recipe, x0: int, z0: int, w: int, h: int) -> VertexArrays:
    """Six octaves of sines with a little roughness (a stand-in when no generator is found)."""
    z, x = np.mgrid[z0 : z0 + h, x0 : x0 + w].astype(np.float64)
    height = np.zeros_like(x)
    for o in range(6):
        f, a = 0.002 * 2**o, 300 / 2**o
        height += a * np.sin(x * f * 1.3 + o) * np.cos(z * f + 2 * o)
    gz, gx = np.gradient(height)
    normal = np.stack([-gx, np.ones_like(gx), -gz], -1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    material = np.digitize(height, [-100, 0, 100, 250]).astype(np.uint8)
    return VertexArrays(height.astype(np.float32), normal.astype(np.float32), material)


def tile_source(size: int, seed: int = 1):
    """(tile_fn, recipe, name): engine.terrain's default recipe if importable, else synthetic."""
    try:
        from engine.terrain import default_recipe, generate_tile

        return generate_tile, default_recipe(size, seed), "engine.terrain default recipe"
    except ImportError:
        return synthetic_tile, {"synthetic": True, "seed": seed}, "synthetic hills"
