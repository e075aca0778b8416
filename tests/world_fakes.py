"""A tiny deterministic, tile-exact stand-in terrain generator for world-store tests."""

from __future__ import annotations

import numpy as np

from engine.world import VertexArrays


def fake_tile(recipe, x0: int, z0: int, w: int, h: int) -> VertexArrays:
    """Analytic hills: the value at (x, z) depends only on (x, z) and the recipe's seed."""
    seed = (recipe or {}).get("seed", 0) if isinstance(recipe, dict) else 0
    z, x = np.mgrid[z0 : z0 + h, x0 : x0 + w].astype(np.float64)
    a, b = 0.011 + seed * 1e-4, 0.017
    height = 60 * np.sin(x * a) * np.cos(z * b) + 5 * np.sin((x + z) * 0.1)
    dx = 60 * a * np.cos(x * a) * np.cos(z * b) + 0.5 * np.cos((x + z) * 0.1)
    dz = -60 * b * np.sin(x * a) * np.sin(z * b) + 0.5 * np.cos((x + z) * 0.1)
    normal = np.stack([-dx, np.ones_like(dx), -dz], -1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    material = np.digitize(height, [-30, 0, 30]).astype(np.uint8)
    return VertexArrays(height.astype(np.float32), normal.astype(np.float32), material)
