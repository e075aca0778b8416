"""The demo's plant catalogue: seeded generators for every biome's low-poly models.

Trunks are bent cylinders (10-vertex rings, 5 for branches), foliage is folded
alpha-textured planes, as in the modelling chapter of the report. Each model is
written to assets/models/<name>/ as OBJ + MTL + PNG textures.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from engine.assets.vegetation import shapes, textures
from engine.assets.vegetation.mesh import Geometry, MaterialSpec, MeshBuilder

__all__ = ["PLANTS", "TREE_BUDGET", "PROP_BUDGET", "budget", "build_plant", "build_all"]

TREE_BUDGET = 1500
PROP_BUDGET = 300
TEX = 128
LEAF_D = 0.5  # dissolve used as the alpha-test threshold (report: d != 1 and alpha <= d -> discard)


def _orient(geo: Geometry, direction: ArrayLike, at: np.ndarray, scale: float = 1.0,
            roll: float = 0.0) -> Geometry:
    """Turn a card built along +y (drooping to -z) so it points along `direction` from `at`."""
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    up = np.array([0.0, 1.0, 0.0])
    side = np.cross(d, up)
    if np.linalg.norm(side) < 1e-6:
        side = np.array([1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    m = np.stack([side, d, np.cross(side, d)], axis=1) @ shapes.rotation([0, 1, 0], roll)
    return geo.transformed(m * scale, np.asarray(at, float))


def _trunk_path(rng: np.random.Generator, height: float, rings: int, kink: float,
                lean: np.ndarray | None = None) -> np.ndarray:
    """Points up the y axis with a small random kink at every ring."""
    t = np.linspace(0, 1, rings)
    offs = np.cumsum(rng.normal(0, kink, (rings, 2)), axis=0)
    offs[0] = 0
    pts = np.stack([offs[:, 0], t * height, offs[:, 1]], 1)
    if lean is not None:
        pts += np.outer(t**2, lean)
    return pts


def _branch(rng: np.random.Generator, start: np.ndarray, direction: ArrayLike, length: float,
            radius: float) -> Geometry:
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    mid = start + d * length * 0.5 + rng.normal(0, 0.05 * length, 3) + [0, 0.1 * length, 0]
    end = start + d * length + [0, 0.25 * length, 0]
    return shapes.bent_cylinder(np.array([start, mid, end]), np.array([radius, radius * 0.6,
                                                                       radius * 0.25]), 5)


def _sphere_dirs(rng: np.random.Generator, n: int, min_y: float) -> np.ndarray:
    d = rng.normal(size=(n * 4, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d[d[:, 1] > min_y][:n]


def palm(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A curved palm trunk with nine drooping fronds."""
    lean = np.array([rng.uniform(0.6, 1.2), 0, rng.uniform(-0.3, 0.3)])
    path = _trunk_path(rng, 6.5, 9, 0.03, lean)
    b.add("trunk", "palm_bark", shapes.bent_cylinder(path, np.linspace(0.24, 0.15, 9), 8, 5.0))
    top = path[-1]
    for i in range(9):
        yaw = i * 2 * np.pi / 9 + rng.uniform(-0.2, 0.2)
        pitch = rng.uniform(0.15, 0.6)
        d = np.array([np.cos(yaw) * np.cos(pitch), np.sin(pitch), np.sin(yaw) * np.cos(pitch)])
        card = shapes.folded_card(2.8, 0.9, 5, 0.12, rng.uniform(0.9, 1.5))
        b.add("fronds", "palm_frond", _orient(card, d, top - [0, 0.1, 0], rng.uniform(0.85, 1.1)))
    return {"palm_bark": MaterialSpec(kd=(0.9, 0.85, 0.8), texture="palm_bark.png"),
            "palm_frond": MaterialSpec(d=LEAF_D, texture="palm_frond.png", alpha=True)}


def _crown(rng: np.random.Generator, b: MeshBuilder, centre: np.ndarray, radii: np.ndarray,
           cards: int, size: float, rows: int, droop: float, material: str) -> None:
    for d in _sphere_dirs(rng, cards, -0.5):
        at = centre + d * radii * rng.uniform(0.5, 0.95)
        out = d + rng.normal(0, 0.25, 3)
        card = shapes.folded_card(size, size, rows, 0.12 * size, droop * size)
        b.add("foliage", material, _orient(card, out, at, rng.uniform(0.8, 1.2),
                                           rng.uniform(-0.6, 0.6)))


def broadleaf(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A broad deciduous tree: kinked 10-sided trunk, five branches, a crown of leaf cards."""
    path = _trunk_path(rng, 4.6, 5, 0.08)
    b.add("trunk", "bark", shapes.bent_cylinder(path, np.linspace(0.3, 0.14, 5), 10, 3.0))
    for i in range(5):
        yaw = i * 2 * np.pi / 5 + rng.uniform(-0.3, 0.3)
        start = path[2] + (path[4] - path[2]) * rng.uniform(0.1, 0.8)
        d = np.array([np.cos(yaw), rng.uniform(0.4, 0.9), np.sin(yaw)])
        b.add("branches", "bark", _branch(rng, start, d, rng.uniform(1.3, 1.9), 0.09))
    _crown(rng, b, path[-1] + [0, 0.6, 0], np.array([2.3, 1.7, 2.3]), 72, 1.4, 3, 0.2, "leaves")
    return {"bark": MaterialSpec(texture="bark.png"),
            "leaves": MaterialSpec(d=LEAF_D, texture="leaves.png", alpha=True)}


def birch(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A slender white birch with light, drooping leaf cards."""
    path = _trunk_path(rng, 7.0, 7, 0.05)
    b.add("trunk", "birch_bark", shapes.bent_cylinder(path, np.linspace(0.17, 0.05, 7), 10, 4.0))
    for i in range(4):
        yaw = i * np.pi / 2 + rng.uniform(-0.4, 0.4)
        start = path[3 + i % 3]
        d = np.array([np.cos(yaw), rng.uniform(0.8, 1.4), np.sin(yaw)])
        b.add("branches", "birch_bark", _branch(rng, start, d, rng.uniform(1.0, 1.6), 0.05))
    _crown(rng, b, path[-2] + [0, 0.6, 0], np.array([1.5, 2.4, 1.5]), 50, 1.3, 4, 0.6,
           "birch_leaves")
    return {"birch_bark": MaterialSpec(texture="birch_bark.png"),
            "birch_leaves": MaterialSpec(d=LEAF_D, texture="birch_leaves.png", alpha=True)}


def fir(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A fir: kinked trunk with tiers of ring-shaped needle cards that droop at the rim."""
    path = _trunk_path(rng, 8.5, 6, 0.03)
    b.add("trunk", "fir_bark", shapes.bent_cylinder(path, np.linspace(0.22, 0.04, 6), 8, 4.0))
    tiers = 11
    for i in range(tiers):
        t = i / (tiers - 1)
        y = 1.0 + t * 7.0
        outer = 2.5 * (1 - t) + 0.45
        card = shapes.ring_card(0.05, outer, 2, rng.uniform(0.35, 0.6) * outer)
        for j in range(2):
            rot = shapes.rotation([0, 1, 0], j * np.pi / 4 + rng.uniform(-0.2, 0.2))
            at = np.array([np.interp(y, path[:, 1], path[:, 0]), y - 0.15 * j,
                           np.interp(y, path[:, 1], path[:, 2])])
            b.add("needles", "needles", card.transformed(rot * rng.uniform(0.9, 1.05), at))
    return {"fir_bark": MaterialSpec(kd=(0.8, 0.75, 0.7), texture="fir_bark.png"),
            "needles": MaterialSpec(d=LEAF_D, texture="needles.png", alpha=True)}


def cactus(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A saguaro: ribbed 10-sided trunk, two bent arms, domed tips and blossoms."""
    path = _trunk_path(rng, 3.0, 6, 0.02)
    b.add("body", "cactus", shapes.bent_cylinder(path, np.full(6, 0.32), 10, 2.0))
    tips = [(path[-1], 0.32)]
    for side in (-1, 1):
        h = rng.uniform(1.0, 1.8)
        yaw = rng.uniform(-0.4, 0.4) + (0 if side > 0 else np.pi)
        d = np.array([np.cos(yaw), 0, np.sin(yaw)])
        start = np.array([0, h, 0])
        pts = np.array([start, start + d * 0.45 + [0, 0.05, 0], start + d * 0.7 + [0, 0.3, 0],
                        start + d * 0.75 + [0, 0.8, 0], start + d * 0.75 + [0, 1.2, 0]])
        b.add("arms", "cactus", shapes.bent_cylinder(pts, np.full(5, 0.2), 8, 1.0))
        tips.append((pts[-1], 0.2))
    for at, r in tips:
        b.add("tips", "cactus", shapes.dome(r, r * 0.7, 8, 2).transformed(np.eye(3), at))
        flower = shapes.folded_card(0.3, 0.3, 2, 0.0, 0.0)
        b.add("blossoms", "cactus_flower",
              _orient(flower, [0.0, 0.15, 1.0], at + [0, r * 0.6, -0.15]))
    return {"cactus": MaterialSpec(ks=(0.1, 0.12, 0.1), texture="cactus.png"),
            "cactus_flower": MaterialSpec(d=LEAF_D, texture="cactus_flower.png", alpha=True)}


def bush(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A low bush: three short stems and twenty leaf cards around a flattened dome."""
    for i in range(3):
        yaw = i * 2 * np.pi / 3 + rng.uniform(-0.3, 0.3)
        b.add("stems", "twig", _branch(rng, np.zeros(3), [np.cos(yaw), 1.2, np.sin(yaw)],
                                       0.9, 0.05))
    _crown(rng, b, np.array([0, 0.7, 0]), np.array([1.0, 0.6, 1.0]), 20, 0.9, 3, 0.3,
           "bush_leaves")
    return {"twig": MaterialSpec(texture="twig.png"),
            "bush_leaves": MaterialSpec(d=LEAF_D, texture="bush_leaves.png", alpha=True)}


def mushroom(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A cluster of three toadstools: stem, red dotted cap, pale underside."""
    for i in range(3):
        s = [1.0, 0.7, 0.5][i]
        at = np.array([0.0, 0, 0]) if i == 0 else rng.normal(0, 0.12, 3) * [1, 0, 1]
        h = 0.22 * s
        path = np.array([at, at + [0.01, h * 0.5, 0], at + [0, h, 0.01]])
        b.add("stems", "mushroom_stem", shapes.bent_cylinder(path, np.array([0.03, 0.025, 0.028])
                                                             * s, 6))
        cap_at = path[-1]
        r = 0.11 * s
        b.add("caps", "mushroom_cap", shapes.dome(r, r * 0.7, 8, 3).transformed(np.eye(3), cap_at))
        b.add("caps", "mushroom_stem", shapes.disc(r, 8, 0.0).transformed(np.eye(3), cap_at))
    return {"mushroom_stem": MaterialSpec(texture="mushroom_stem.png"),
            "mushroom_cap": MaterialSpec(ks=(0.2, 0.2, 0.2), ns=40, texture="mushroom_cap.png")}


def flower(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """Three flowers: cylinder stems, a blossom card on top, two leaf planes at the base."""
    for i in range(3):
        at = np.zeros(3) if i == 0 else rng.normal(0, 0.1, 3) * [1, 0, 1]
        h = rng.uniform(0.3, 0.45)
        path = _trunk_path(rng, h, 4, 0.01) + at
        b.add("stems", "flower_stem", shapes.bent_cylinder(path, np.full(4, 0.008), 4))
        blossom = shapes.folded_card(0.14, 0.14, 3, -0.02, 0.0)
        b.add("blossoms", "petals", _orient(blossom, [0.05, 0.1, 1.0], path[-1] + [0, 0.01, -0.07],
                                            1.0, rng.uniform(0, np.pi)))
        for j in range(2):
            yaw = rng.uniform(0, 2 * np.pi)
            leaf = shapes.folded_card(0.18, 0.07, 3, 0.01, 0.05)
            b.add("leaves", "flower_leaf", _orient(leaf, [np.cos(yaw), 0.8, np.sin(yaw)],
                                                   at + [0, 0.02 * j, 0]))
    return {"flower_stem": MaterialSpec(texture="flower_stem.png"),
            "petals": MaterialSpec(d=LEAF_D, texture="petals.png", alpha=True),
            "flower_leaf": MaterialSpec(d=LEAF_D, texture="flower_leaf.png", alpha=True)}


def stone(rng: np.random.Generator, b: MeshBuilder) -> dict[str, MaterialSpec]:
    """A lichen-covered boulder and a small stone beside it (the deep-snow biome's model)."""
    b.add("stones", "lichen", shapes.rock(rng, 0.6, 0.18))
    small = shapes.rock(rng, 0.25, 0.25)
    b.add("stones", "lichen", small.transformed(np.eye(3), np.array([0.65, 0, 0.3])))
    return {"lichen": MaterialSpec(ks=(0.08, 0.08, 0.08), texture="lichen.png")}


_TEXTURES: dict[str, Callable[[np.random.Generator], np.ndarray]] = {
    "palm_bark.png": lambda r: textures.bark(r, TEX, (0.6, 0.48, 0.32)),
    "palm_frond.png": lambda r: textures.palm_frond(r, TEX),
    "bark.png": lambda r: textures.bark(r, TEX, (0.45, 0.33, 0.22)),
    "leaves.png": lambda r: textures.leaf_branch(r, TEX, (0.22, 0.5, 0.15), 16, 0.12),
    "birch_bark.png": lambda r: textures.birch_bark(r, TEX),
    "birch_leaves.png": lambda r: textures.leaf_branch(r, TEX, (0.45, 0.68, 0.2), 20, 0.09),
    "fir_bark.png": lambda r: textures.bark(r, TEX, (0.38, 0.28, 0.2)),
    "needles.png": lambda r: textures.needles(r, TEX),
    "cactus.png": lambda r: textures.cactus_ribs(r, TEX),
    "cactus_flower.png": lambda r: textures.petals(r, TEX, (0.95, 0.35, 0.55), 8),
    "twig.png": lambda r: textures.bark(r, TEX, (0.35, 0.27, 0.18)),
    "bush_leaves.png": lambda r: textures.leaf_branch(r, TEX, (0.2, 0.42, 0.14), 16, 0.12),
    "mushroom_stem.png": lambda r: textures.stem(r, TEX, (0.92, 0.9, 0.82)),
    "mushroom_cap.png": lambda r: textures.mushroom_cap(r, TEX),
    "flower_stem.png": lambda r: textures.stem(r, TEX, (0.25, 0.5, 0.18)),
    "petals.png": lambda r: textures.petals(r, TEX, (0.55, 0.35, 0.9), 6),
    "flower_leaf.png": lambda r: textures.leaf_branch(r, TEX, (0.25, 0.55, 0.2), 4, 0.2),
    "lichen.png": lambda r: textures.lichen_stone(r, TEX),
}

PLANTS: dict[str, tuple[Callable[[np.random.Generator, MeshBuilder], dict[str, MaterialSpec]],
                        int]] = {
    "palm": (palm, TREE_BUDGET), "broadleaf": (broadleaf, TREE_BUDGET),
    "birch": (birch, TREE_BUDGET), "fir": (fir, TREE_BUDGET), "cactus": (cactus, TREE_BUDGET),
    "bush": (bush, PROP_BUDGET), "mushroom": (mushroom, PROP_BUDGET),
    "flower": (flower, PROP_BUDGET), "stone": (stone, PROP_BUDGET),
}


def budget(name: str) -> int:
    """The triangle budget of plant `name` (trees 1,500, small props 300)."""
    return PLANTS[name][1]


def build_plant(name: str, out: Path, seed: int = 7) -> Path:
    """Generate plant `name` into out/<name>/ (OBJ, MTL, PNGs); return the OBJ path."""
    index = list(PLANTS).index(name)
    rng = np.random.default_rng([seed, index])
    builder = MeshBuilder(name)
    materials = PLANTS[name][0](rng, builder)
    folder = out / name
    obj = builder.write(folder, materials)
    for spec in materials.values():
        if spec.texture:
            tex_rng = np.random.default_rng([seed, index, sorted(_TEXTURES).index(spec.texture)])
            textures.save_png(_TEXTURES[spec.texture](tex_rng), folder / spec.texture)
    return obj


def build_all(out: Path, seed: int = 7) -> list[Path]:
    """Generate every plant of the catalogue under `out`; return the OBJ paths."""
    return [build_plant(name, out, seed) for name in PLANTS]
