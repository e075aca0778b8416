"""Headless video of a scene: particles splatted into a side view, coloured by speed."""

from __future__ import annotations

import numpy as np

from engine.sph.setup import Box

__all__ = ["splat_side_view"]


def splat_side_view(pos: np.ndarray, vel: np.ndarray, box: Box, width: int = 640,
                    v_ref: float = 2.0) -> np.ndarray:
    """An RGB frame (h, width, 3) of the x-y plane; nearer z draws over farther z."""
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    size = hi - lo
    height = max(8, int(round(width * size[1] / size[0])) // 2 * 2)
    img = np.full((height, width, 3), (18, 22, 30), np.uint8)
    act = pos[:, 3] >= 0
    if not act.any():
        return img
    p, v = pos[act, :3], vel[act, :3]
    order = np.argsort(-p[:, 2])  # far first
    p, v = p[order], v[order]
    px = ((p[:, 0] - lo[0]) / size[0] * (width - 1)).astype(int)
    py = ((1.0 - (p[:, 1] - lo[1]) / size[1]) * (height - 1)).astype(int)
    s = np.clip(np.linalg.norm(v, axis=1) / v_ref, 0.0, 1.0)[:, None]
    colour = ((1 - s) * np.array([40, 110, 230]) + s * np.array([235, 245, 255])).astype(np.uint8)
    r = max(1, width // 160)
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            if dx * dx + dy * dy > r * r:
                continue
            x, y = np.clip(px + dx, 0, width - 1), np.clip(py + dy, 0, height - 1)
            img[y, x] = colour
    return img
