"""Data types produced by the OBJ/MTL importer: materials, texture maps, drawable parts."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from engine.errors import TerraError

__all__ = ["ObjError", "TextureMap", "Material", "ModelPart", "Model", "default_material",
           "VERTEX_LAYOUT", "VERTEX_LAYOUT_TANGENT"]

# moderngl buffer formats of a part's interleaved vertex array.
VERTEX_LAYOUT = ("3f 2f 3f", ("in_position", "in_uv", "in_normal"))
VERTEX_LAYOUT_TANGENT = ("3f 2f 3f 4f", ("in_position", "in_uv", "in_normal", "in_tangent"))


class ObjError(TerraError):
    """A broken OBJ or MTL file; the message starts with `file:line:`."""


@dataclass(slots=True)
class TextureMap:
    """One `map_*` statement: the file as written, where it resolved to, and its options."""

    file: str
    path: Path | None
    options: dict[str, tuple[Any, ...]] = field(default_factory=dict)

    def option(self, name: str, default: tuple[Any, ...]) -> tuple[Any, ...]:
        """The values of option `-name`, or `default` when absent."""
        return self.options.get(name, default)


@dataclass(slots=True)
class Material:
    """The colours, factors and texture maps of one `newmtl` block."""

    name: str
    ka: tuple[float, float, float] = (0.0, 0.0, 0.0)
    kd: tuple[float, float, float] = (0.8, 0.8, 0.8)
    ks: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ke: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ns: float = 10.0
    ni: float = 1.0
    d: float = 1.0
    illum: int = 2
    maps: dict[str, TextureMap] = field(default_factory=dict)
    source: str = ""

    @property
    def normal_mapped(self) -> bool:
        """True when the material has a bump or normal map (its parts then carry tangents)."""
        return "bump" in self.maps or "norm" in self.maps

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready summary of the material."""
        return {
            "Ka": list(self.ka), "Kd": list(self.kd), "Ks": list(self.ks), "Ke": list(self.ke),
            "Ns": self.ns, "Ni": self.ni, "d": self.d, "illum": self.illum,
            "maps": {k: {"file": m.file, "found": m.path is not None,
                         "options": {o: list(v) for o, v in m.options.items()}}
                     for k, m in self.maps.items()},
        }


def default_material(name: str = "default") -> Material:
    """The material used when a file names none or names one that is missing."""
    return Material(name=name)


@dataclass(slots=True)
class ModelPart:
    """Everything to draw one material of a model: interleaved vertices, uint32 indices."""

    name: str
    material: Material
    vertices: np.ndarray  # float32 [n, 8] or [n, 12] (position, uv, normal[, tangent xyzw])
    indices: np.ndarray  # uint32 [3 * triangles]

    @property
    def has_tangents(self) -> bool:
        """True when each vertex carries a tangent (normal-mapped material)."""
        return self.vertices.shape[1] == 12

    @property
    def layout(self) -> tuple[str, tuple[str, ...]]:
        """The moderngl buffer format and attribute names of `vertices`."""
        return VERTEX_LAYOUT_TANGENT if self.has_tangents else VERTEX_LAYOUT

    @property
    def vertex_count(self) -> int:
        """Number of distinct vertices."""
        return int(self.vertices.shape[0])

    @property
    def triangle_count(self) -> int:
        """Number of triangles."""
        return int(self.indices.size // 3)

    @property
    def positions(self) -> np.ndarray:
        """View of the vertex positions, float32 [n, 3]."""
        return self.vertices[:, 0:3]

    @property
    def uvs(self) -> np.ndarray:
        """View of the texture coordinates, float32 [n, 2]."""
        return self.vertices[:, 3:5]

    @property
    def normals(self) -> np.ndarray:
        """View of the unit normals, float32 [n, 3]."""
        return self.vertices[:, 5:8]


@dataclass(slots=True)
class Model:
    """An imported OBJ: its parts (one per material), all materials, and the warnings."""

    source: str
    parts: list[ModelPart]
    materials: dict[str, Material]
    warnings: list[str]

    @property
    def triangle_count(self) -> int:
        """Triangles over all parts."""
        return sum(p.triangle_count for p in self.parts)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (min, max) of all parts' positions."""
        pts = np.concatenate([p.positions for p in self.parts]) if self.parts else np.zeros((1, 3))
        return pts.min(axis=0), pts.max(axis=0)

    def to_json(self) -> dict[str, Any]:
        """The summary printed by `terra obj info --json`."""
        return {
            "parts": [{"name": p.name, "material": p.material.name, "vertices": p.vertex_count,
                       "triangles": p.triangle_count} for p in self.parts],
            "materials": {k: m.to_json() for k, m in self.materials.items()},
            "warnings": list(self.warnings),
        }
