"""Clipmap ring geometry: the patch meshes (built once) and where each level draws them.

A level is an n x n vertex grid (n = 2^k - 1) with spacing s_l = 2^l world cells.
With m = (n + 1) / 4 a ring (levels 1..L-1) is made of 12 m x m blocks, 4 fix-up
rectangles (m x 3 vertices) in the middle of each side, the L-shaped interior trim
(one cell wide, on the sides the finer level leaves free) and the outer degenerate
triangles that close T-junctions against the next coarser level. Level 0 is the
full grid: 16 blocks, 8 fix-ups and a 3 x 3 centre. Every patch's vertices are
small integer grid coordinates; a draw places a patch with an offset (in level
cells) and the level's scale, both uniforms (Asirvatham & Hoppe, GPU Gems 2 ch. 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.errors import TerraError

__all__ = [
    "ClipmapConfig", "Patch", "Draw", "build_patches", "level_draws", "level_counts",
    "expected_counts", "world_triangles", "PATCH_KINDS",
]

PATCH_KINDS = ("block", "fixup_h", "fixup_v", "centre", "trim_h", "trim_v", "degenerate")


@dataclass(frozen=True, slots=True)
class ClipmapConfig:
    """Clipmap shape: vertices per level side `n` (2^k - 1) and the number of levels."""

    n: int = 255
    levels: int = 6

    def __post_init__(self) -> None:
        n = self.n
        if n < 15 or (n + 1) & n != 0:
            raise TerraError(f"clipmap: n={n} must be 2^k - 1 with k >= 4 (15, 31, 63, 127, ...)")
        if not 1 <= self.levels <= 20:
            raise TerraError(f"clipmap: levels={self.levels} must be between 1 and 20")

    @property
    def m(self) -> int:
        """Block size in vertices: (n + 1) / 4."""
        return (self.n + 1) // 4

    @property
    def blend_width(self) -> float:
        """Width of the transition band at each level's outer border, in level cells (n / 10)."""
        return self.n / 10.0

    @property
    def texture_size(self) -> int:
        """Side of each level's toroidal texture: n + 1 (a power of two)."""
        return self.n + 1

    def extent_cells(self, level: int | None = None) -> int:
        """Side of a level's footprint in world cells (default: the coarsest, the view square)."""
        level = self.levels - 1 if level is None else level
        return (self.n - 1) << level


@dataclass(frozen=True, slots=True)
class Patch:
    """One patch mesh: integer grid vertices (V, 2) as (x, z) and triangle indices (T, 3)."""

    kind: str
    vertices: np.ndarray
    indices: np.ndarray

    @property
    def size(self) -> tuple[int, int]:
        """Extent in cells along x and z."""
        return int(self.vertices[:, 0].max()), int(self.vertices[:, 1].max())


@dataclass(frozen=True, slots=True)
class Draw:
    """One draw of a patch at `offset` (level cells, relative to the level origin)."""

    kind: str
    offset: tuple[int, int]


def _grid(kind: str, w: int, h: int) -> Patch:
    """A w x h vertex grid patch with two counter-clockwise (seen from +y) triangles per cell."""
    z, x = np.mgrid[0:h, 0:w]
    verts = np.stack([x.ravel(), z.ravel()], axis=1).astype(np.int32)
    i = np.arange(w * h, dtype=np.uint32).reshape(h, w)
    a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
    tris = np.stack([a, c, b, b, c, d], axis=-1).reshape(-1, 3)
    return Patch(kind, verts, tris)


def _degenerate(n: int) -> Patch:
    """Zero-area triangles (v_2i, v_2i+1, v_2i+2) along the four sides of an n x n border."""
    e = n - 1
    side = np.arange(e, dtype=np.int32)
    loop = np.concatenate([
        np.stack([side, np.zeros_like(side)], 1),            # z = 0, x rising
        np.stack([np.full_like(side, e), side], 1),          # x = e, z rising
        np.stack([e - side, np.full_like(side, e)], 1),      # z = e, x falling
        np.stack([np.zeros_like(side), e - side], 1),        # x = 0, z falling
    ])
    count = len(loop)
    k = np.arange(0, count, 2, dtype=np.uint32)
    tris = np.stack([k, (k + 1) % count, (k + 2) % count], 1)
    return Patch("degenerate", loop, tris)


def build_patches(cfg: ClipmapConfig) -> dict[str, Patch]:
    """The seven patch meshes every level draws (vertex buffers are built from these once)."""
    m = cfg.m
    return {
        "block": _grid("block", m, m),
        "fixup_h": _grid("fixup_h", m, 3),
        "fixup_v": _grid("fixup_v", 3, m),
        "centre": _grid("centre", 3, 3),
        "trim_h": _grid("trim_h", 2 * m + 1, 2),
        "trim_v": _grid("trim_v", 2, 2 * m),
        "degenerate": _degenerate(cfg.n),
    }


def level_draws(cfg: ClipmapConfig, level: int, trim: tuple[int, int] = (0, 0)) -> list[Draw]:
    """The patches level `level` draws and where; `trim` = (dx, dz) from the placement.

    `trim[i]` is 0 when the finer level sits at the low side of this ring's hole (so
    the trim strip lies on the high side) and 1 for the opposite. Level 0 ignores it.
    """
    m = cfg.m
    a, b, c, d = 0, m - 1, 2 * m, 3 * m - 1  # block starts along one axis; fix-up at 2m - 2
    f = 2 * m - 2
    outer = (a, d)
    draws: list[Draw] = []
    for z in (a, b, c, d):
        for x in (a, b, c, d):
            if level == 0 or x in outer or z in outer:
                draws.append(Draw("block", (x, z)))
    for z in ((a, b, c, d) if level == 0 else outer):
        draws.append(Draw("fixup_v", (f, z)))
    for x in ((a, b, c, d) if level == 0 else outer):
        draws.append(Draw("fixup_h", (x, f)))
    if level == 0:
        draws.append(Draw("centre", (f, f)))
    else:
        hole = m - 1
        dx, dz = trim
        tx = hole if dx else hole + 2 * m - 1
        tz = hole if dz else hole + 2 * m - 1
        draws.append(Draw("trim_h", (hole, tz)))
        draws.append(Draw("trim_v", (tx, hole + 1 if dz else hole)))
    if level < cfg.levels - 1:
        draws.append(Draw("degenerate", (0, 0)))
    return draws


def level_counts(cfg: ClipmapConfig, level: int, patches: dict[str, Patch] | None = None,
                 trim: tuple[int, int] = (0, 0)) -> tuple[int, int]:
    """(vertices, triangles) one level submits, summed over its draws."""
    patches = patches or build_patches(cfg)
    draws = level_draws(cfg, level, trim)
    verts = sum(len(patches[d.kind].vertices) for d in draws)
    tris = sum(len(patches[d.kind].indices) for d in draws)
    return verts, tris


def expected_counts(cfg: ClipmapConfig, level: int) -> tuple[int, int]:
    """(vertices, triangles) of a level from the closed formulas of the layout."""
    m, n = cfg.m, cfg.n
    degenerate = level < cfg.levels - 1
    if level == 0:
        verts = 16 * m * m + 8 * 3 * m + 9
        tris = 2 * (n - 1) ** 2
    else:
        verts = 12 * m * m + 4 * 3 * m + 2 * (2 * m + 1) + 2 * 2 * m
        tris = 24 * m * m - 24 * m + 6  # 2 x (ring area + trim area) in cells
    if degenerate:
        verts += 4 * (n - 1)
        tris += 2 * (n - 1)
    return verts, tris


def world_triangles(cfg: ClipmapConfig, level: int, origin: tuple[int, int],
                    trim: tuple[int, int] = (0, 0),
                    patches: dict[str, Patch] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of one level in world cells, (T, 3, 2) int64, and a degenerate flag per triangle.

    `origin` is the level's min corner in world cells; this is what the vertex shader
    computes, done on the CPU from the same index buffers for tests.
    """
    patches = patches or build_patches(cfg)
    scale = 1 << level
    tris, flags = [], []
    for d in level_draws(cfg, level, trim):
        p = patches[d.kind]
        v = (p.vertices.astype(np.int64) + np.array(d.offset)) * scale + np.array(origin)
        tris.append(v[p.indices.astype(np.int64)])
        flags.append(np.full(len(p.indices), d.kind == "degenerate"))
    return np.concatenate(tris), np.concatenate(flags)
