"""A set of imported models ready for instanced drawing: parts, material values, texture layers."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from .images import load_image
from .model import Material, Model
from .obj import load_obj

__all__ = ["PartDraw", "ModelLibrary", "load_library", "LAYER_SIZE"]

LAYER_SIZE = 128  # every texture becomes one layer of this size in a texture array


@dataclass(slots=True)
class PartDraw:
    """One drawable part: geometry, the model it belongs to, its layer and material values."""

    model: int
    name: str
    vertices: np.ndarray  # float32 [n, 8]
    indices: np.ndarray  # uint32 [3 t]
    layer: int  # texture array layer, -1 = untextured
    kd: tuple[float, float, float]
    dissolve: float
    specular: float
    shininess: float


def _layer(material: Material, size: int) -> np.ndarray | None:
    """RGBA layer of a material: map_Kd colour, alpha from map_d when it is another file."""
    kd = material.maps.get("Kd")
    if kd is None or kd.path is None:
        return None
    rgba = load_image(kd.path)
    d = material.maps.get("d")
    if d is not None and d.path is not None and d.path != kd.path:
        mask = load_image(d.path)
        alpha = mask[..., 3] if (mask[..., 3] < 255).any() else mask[..., :3].mean(-1)
        alpha = np.asarray(Image.fromarray(alpha.astype(np.uint8)).resize(rgba.shape[1::-1]))
        rgba = rgba.copy()
        rgba[..., 3] = alpha
    if rgba.shape[:2] != (size, size):
        rgba = np.asarray(Image.fromarray(rgba).resize((size, size), Image.Resampling.BILINEAR))
    return rgba


def _bleed(rgba: np.ndarray) -> np.ndarray:
    """Give fully transparent texels the mean colour of the visible ones (no dark fringes)."""
    clear = rgba[..., 3] == 0
    if clear.any() and not clear.all():
        rgba = rgba.copy()
        rgba[clear, :3] = rgba[~clear, :3].mean(axis=0).astype(np.uint8)
    return rgba


class ModelLibrary:
    """Models by id (their position in `models`), flattened into parts and texture layers."""

    def __init__(self, models: list[Model], names: list[str], layer_size: int = LAYER_SIZE):
        self.names = list(names)
        self.models = models
        self.layer_size = layer_size
        layers: list[np.ndarray] = []
        thresholds: list[float] = []
        keys: dict[object, int] = {}
        self.parts: list[PartDraw] = []
        for mid, model in enumerate(models):
            for part in model.parts:
                mat = part.material
                kd = mat.maps.get("Kd")
                key = (kd.path if kd else None, mat.maps["d"].path if "d" in mat.maps else None)
                if key not in keys:
                    img = _layer(mat, layer_size)
                    keys[key] = -1 if img is None else len(layers)
                    if img is not None:
                        layers.append(_bleed(img))
                        thresholds.append(mat.d)
                self.parts.append(PartDraw(
                    model=mid, name=f"{names[mid]}/{part.name}", vertices=part.vertices[:, :8],
                    indices=part.indices, layer=keys[key], kd=mat.kd, dissolve=mat.d,
                    specular=float(np.mean(mat.ks)), shininess=mat.ns))
        if not layers:
            layers.append(np.full((layer_size, layer_size, 4), 255, np.uint8))
            thresholds.append(1.0)
        self.layers = np.ascontiguousarray(np.stack(layers))
        self.thresholds = np.array(thresholds, np.float32)

    @property
    def triangles(self) -> list[int]:
        """Triangles of each model."""
        out = [0] * len(self.models)
        for p in self.parts:
            out[p.model] += p.indices.size // 3
        return out


def load_library(names: list[str] | tuple[str, ...], folder: Path,
                 root: Path | None = None) -> ModelLibrary:
    """Import folder/<name>/<name>.obj for each name into one library (ids = list positions)."""
    models = [load_obj(folder / n / f"{n}.obj", root=root or folder) for n in names]
    return ModelLibrary(models, list(names))
