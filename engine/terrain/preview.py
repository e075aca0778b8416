"""Shaded-relief preview pictures coloured by material, and summary statistics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from engine.atomic import atomic_path
from engine.errors import TerraError

from .materials import MATERIAL_COLORS, MATERIAL_NAMES
from .pipeline import TerrainArrays

__all__ = ["relief_image", "save_relief", "terrain_stats"]

_SUN = np.array([-0.55, 0.65, -0.52])


def relief_image(t: TerrainArrays, max_px: int = 2048) -> np.ndarray:
    """RGB uint8 picture (rows = z): material colour times Lambert shading from the north-west."""
    step = max(1, -(-max(t.height.shape) // max_px))
    mat = t.material[::step, ::step]
    nrm = t.normal[::step, ::step]
    lut = np.zeros((256, 3), np.float32)
    for k, rgb in MATERIAL_COLORS.items():
        lut[int(k)] = rgb
    sun = (_SUN / np.linalg.norm(_SUN)).astype(np.float32)
    lam = np.clip(nrm @ sun, 0.0, 1.0)
    shade = 0.35 + 0.75 * lam
    img = lut[mat] * shade[..., None]
    return np.clip(img, 0, 255).astype(np.uint8)


def save_relief(t: TerrainArrays, path: str | Path, max_px: int = 2048) -> Path:
    """Write the relief picture as PNG; raise TerraError if the file cannot be written."""
    p = Path(path)
    try:
        with atomic_path(p) as tmp:
            Image.fromarray(relief_image(t, max_px), "RGB").save(tmp, compress_level=2)
    except OSError as exc:
        raise TerraError(f"{p}: cannot write preview: {exc}") from None
    return p


def terrain_stats(t: TerrainArrays) -> dict[str, object]:
    """min, max, mean height (metres) and the fraction of vertices of each material."""
    counts = np.bincount(t.material.ravel(), minlength=len(MATERIAL_NAMES))
    total = max(1, t.material.size)
    mean = float(np.mean(t.height, dtype=np.float64))
    return {
        "min": float(t.height.min()),
        "max": float(t.height.max()),
        "mean": mean,
        "materials": {MATERIAL_NAMES[i]: round(float(counts[i]) / total, 6) for i in MATERIAL_NAMES},
    }
