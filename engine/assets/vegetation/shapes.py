"""Low-poly shapes for plants: bent cylinders, folded alpha cards, ring cards, domes, rocks."""

from __future__ import annotations

import numpy as np

from .mesh import Geometry

__all__ = ["bent_cylinder", "folded_card", "ring_card", "dome", "disc", "rock", "frame",
           "rotation"]


def rotation(axis: np.ndarray | list[float], angle: float) -> np.ndarray:
    """3x3 rotation matrix about `axis` by `angle` radians."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    x, y, z = a
    c, s, t = np.cos(angle), np.sin(angle), 1 - np.cos(angle)
    return np.array([[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
                     [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
                     [t * x * z - s * y, t * y * z + s * x, t * z * z + c]])


def frame(direction: np.ndarray) -> np.ndarray:
    """A 3x3 matrix whose columns are (side, direction, other) — y mapped onto `direction`."""
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    helper = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 0, 1.0])
    side = np.cross(d, helper)
    side /= np.linalg.norm(side)
    other = np.cross(side, d)
    return np.stack([side, d, other], axis=1)


def bent_cylinder(path: np.ndarray, radii: np.ndarray, sides: int,
                  v_repeat: float = 1.0) -> Geometry:
    """A tube along the polyline `path` [m, 3] with ring radii [m]; rings use parallel transport."""
    path = np.asarray(path, float)
    m = len(path)
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = frame(tangent[0])[:, 0]
    rings, nrms = [], []
    ang = np.linspace(0, 2 * np.pi, sides + 1)
    for i in range(m):
        normal = normal - tangent[i] * np.dot(normal, tangent[i])
        normal /= np.linalg.norm(normal)
        binormal = np.cross(tangent[i], normal)
        dirs = np.cos(ang)[:, None] * normal + np.sin(ang)[:, None] * binormal
        rings.append(path[i] + radii[i] * dirs)
        nrms.append(dirs)
    pos = np.concatenate(rings)
    nrm = np.concatenate(nrms)
    length = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    u = np.tile(np.linspace(0, 1, sides + 1), m)
    v = np.repeat(length / max(float(length[-1]), 1e-9) * v_repeat, sides + 1)
    r = np.arange(m - 1)[:, None] * (sides + 1)
    s = np.arange(sides)[None, :]
    a = (r + s).ravel()
    faces = np.stack([a, a + 1, a + sides + 2, a + sides + 1], axis=1)
    return Geometry(pos, np.stack([u, v], 1), nrm, faces)


def folded_card(length: float, width: float, rows: int, fold: float, droop: float,
                curl: float = 0.0) -> Geometry:
    """A plane of 3 x `rows` vertices along +y, folded along its spine.

    The middle column (the spine) sits `fold` below the edges, which gives the
    leaf mass volume; `droop` bends the tip down (towards -z) quadratically.
    """
    t = np.linspace(0, 1, rows)
    x = np.array([-0.5, 0.0, 0.5]) * width
    yy = np.repeat(t * length, 3)
    xx = np.tile(x, rows)
    zz = np.tile([0.0, -fold, 0.0], rows) - np.repeat(droop * t**2 + curl * t, 3)
    pos = np.stack([xx, yy, zz], 1)
    uv = np.stack([np.tile([0.0, 0.5, 1.0], rows), np.repeat(t, 3)], 1)
    r = np.arange(rows - 1)[:, None] * 3
    c = np.arange(2)[None, :]
    a = (r + c).ravel()
    faces = np.stack([a, a + 1, a + 4, a + 3], axis=1)
    nrm = _vertex_normals(pos, faces)
    return Geometry(pos, uv, nrm, faces)


def ring_card(inner: float, outer: float, segments: int, droop: float) -> Geometry:
    """A square plane with a square hole (the trunk goes through), branch texture mapped 4 times.

    Each of the 4 sides runs outward in `segments` steps and droops by `droop` at the rim.
    """
    pieces_pos, pieces_uv, faces = [], [], []
    base = 0
    for side in range(4):
        rot = rotation([0, 1, 0], side * np.pi / 2)
        t = np.linspace(0, 1, segments + 1)
        dist = inner + (outer - inner) * t
        half = np.stack([dist, dist], 1) * np.array([-1.0, 1.0])  # trapezoid sides
        pos = np.zeros((segments + 1, 2, 3))
        pos[:, :, 0] = half
        pos[:, :, 2] = dist[:, None]
        pos[:, :, 1] = -(droop * t**2)[:, None]
        pos = pos.reshape(-1, 3) @ rot.T
        uv = np.stack([np.tile([0.0, 1.0], segments + 1), np.repeat(t, 2)], 1)
        a = np.arange(segments) * 2 + base
        faces.append(np.stack([a, a + 1, a + 3, a + 2], 1))
        pieces_pos.append(pos)
        pieces_uv.append(uv)
        base += len(pos)
    pos = np.concatenate(pieces_pos)
    f = np.concatenate(faces)
    return Geometry(pos, np.concatenate(pieces_uv), _vertex_normals(pos, f), f)


def dome(radius: float, height: float, sides: int, rings: int) -> Geometry:
    """A cap (mushroom, cactus top): rings of vertices from the rim up to the pole."""
    ang = np.linspace(0, 2 * np.pi, sides + 1)
    phi = np.linspace(0, np.pi / 2, rings + 1)
    rr = radius * np.cos(phi)
    hh = height * np.sin(phi)
    pos = np.stack([np.outer(rr, np.cos(ang)), np.repeat(hh[:, None], sides + 1, 1),
                    np.outer(rr, np.sin(ang))], -1).reshape(-1, 3)
    uv = np.stack([np.tile(ang / (2 * np.pi), rings + 1),
                   np.repeat(phi / (np.pi / 2), sides + 1)], 1)
    r = np.arange(rings)[:, None] * (sides + 1)
    s = np.arange(sides)[None, :]
    a = (r + s).ravel()
    faces = np.stack([a, a + sides + 1, a + sides + 2, a + 1], 1)
    nrm = pos / np.array([radius**2, max(height, 1e-6) ** 2, radius**2])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return Geometry(pos, uv, nrm, faces)


def disc(radius: float, sides: int, y: float, facing: float = -1.0) -> Geometry:
    """A flat fan of triangles (underside of a cap), normal along `facing` * y."""
    ang = np.linspace(0, 2 * np.pi, sides + 1)[:-1]
    pos = np.concatenate([[[0.0, y, 0.0]],
                          np.stack([radius * np.cos(ang), np.full(sides, y),
                                    radius * np.sin(ang)], 1)])
    uv = np.concatenate([[[0.5, 0.5]], np.stack([0.5 + 0.5 * np.cos(ang),
                                                 0.5 + 0.5 * np.sin(ang)], 1)])
    i = np.arange(sides)
    if facing < 0:
        faces = np.stack([np.zeros(sides, int), 1 + i, 1 + (i + 1) % sides], 1)
    else:
        faces = np.stack([np.zeros(sides, int), 1 + (i + 1) % sides, 1 + i], 1)
    nrm = np.tile([0.0, facing, 0.0], (sides + 1, 1))
    return Geometry(pos, uv, nrm, faces)


def rock(rng: np.random.Generator, radius: float, roughness: float) -> Geometry:
    """A subdivided icosahedron (80 triangles), displaced and flattened at the bottom."""
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]])
    verts = list(v / np.linalg.norm(v, axis=1, keepdims=True))
    cache: dict[tuple[int, int], int] = {}

    def mid(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in cache:
            p = verts[a] + verts[b]
            verts.append(p / np.linalg.norm(p))
            cache[key] = len(verts) - 1
        return cache[key]

    faces = []
    for a, b, c in f:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        faces += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
    unit = np.array(verts)
    scale = 1 + roughness * rng.uniform(-1, 1, len(unit))
    pos = unit * scale[:, None] * radius * np.array([1.0, 0.6, 0.8])
    pos[:, 1] = np.maximum(pos[:, 1], -0.15 * radius)  # sit on the ground
    faces_a = np.array(faces)
    u = 0.5 + np.arctan2(unit[:, 2], unit[:, 0]) / (2 * np.pi)
    uv = np.stack([u, 0.5 + unit[:, 1] * 0.5], 1)
    return Geometry(pos, uv, _vertex_normals(pos, faces_a), faces_a)


def _vertex_normals(pos: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of polygons (Newell)."""
    p = pos[faces]
    n = np.cross(p, np.roll(p, -1, axis=1)).sum(axis=1)
    acc = np.zeros_like(pos)
    for c in range(faces.shape[1]):
        np.add.at(acc, faces[:, c], n)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.where(length > 1e-12, acc / np.maximum(length, 1e-12), [[0.0, 1.0, 0.0]])
