"""Procedural plant textures (RGBA uint8 arrays): bark, leaves, needles, ribs, petals, lichen."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from engine.atomic import atomic_open

__all__ = ["value_noise", "bark", "birch_bark", "leaf_branch", "palm_frond", "needles",
           "cactus_ribs", "petals", "lichen_stone", "mushroom_cap", "stem", "save_png"]


def value_noise(rng: np.random.Generator, size: int, cells: tuple[int, int],
                octaves: int = 4) -> np.ndarray:
    """Tileable fractal value noise in [0, 1], shape [size, size]; `cells` = (x, y) base grid."""
    out = np.zeros((size, size))
    amp, total = 1.0, 0.0
    cx, cy = cells
    for _ in range(octaves):
        grid = rng.random((cy, cx))
        ys = np.arange(size) * cy / size
        xs = np.arange(size) * cx / size
        y0, x0 = np.floor(ys).astype(int), np.floor(xs).astype(int)
        fy, fx = ys - y0, xs - x0
        fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
        y1, x1 = (y0 + 1) % cy, (x0 + 1) % cx
        a = grid[y0][:, x0] * (1 - fx) + grid[y0][:, x1] * fx
        b = grid[y1][:, x0] * (1 - fx) + grid[y1][:, x1] * fx
        out += amp * (a * (1 - fy[:, None]) + b * fy[:, None])
        total += amp
        amp *= 0.5
        cx, cy = cx * 2, cy * 2
    return out / total


def _rgba(rgb: np.ndarray, alpha: np.ndarray | None = None) -> np.ndarray:
    a = np.full(rgb.shape[:2], 255.0) if alpha is None else alpha * 255.0
    return np.clip(np.dstack([rgb * 255.0, a]), 0, 255).astype(np.uint8)


def _grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel centre coordinates in [0, 1]: (u, v) with v = 0 at the bottom row."""
    c = (np.arange(size) + 0.5) / size
    return np.meshgrid(c, c[::-1])


def bark(rng: np.random.Generator, size: int, tint: tuple[float, float, float]) -> np.ndarray:
    """Seamless bark: vertical furrows from noise stretched along v."""
    n = value_noise(rng, size, (8, 2), 4)
    furrow = 0.55 + 0.45 * np.abs(np.sin(np.pi * (value_noise(rng, size, (12, 3), 2) * 6)))
    shade = (0.6 + 0.5 * n) * furrow
    return _rgba(np.dstack([shade * tint[0], shade * tint[1], shade * tint[2]]))


def birch_bark(rng: np.random.Generator, size: int) -> np.ndarray:
    """White bark with dark horizontal lenticels."""
    n = value_noise(rng, size, (4, 4), 3)
    base = 0.82 + 0.12 * n
    dash = value_noise(rng, size, (3, 24), 2)
    dark = (dash > 0.66).astype(float) * (value_noise(rng, size, (16, 4), 1) > 0.45)
    shade = base * (1 - 0.8 * dark)
    return _rgba(np.dstack([shade, shade * 0.98, shade * 0.93]))


def _ellipse(u: np.ndarray, v: np.ndarray, cu: float, cv: float, ru: float, rv: float,
             angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    du, dv = u - cu, v - cv
    x, y = c * du + s * dv, -s * du + c * dv
    return (x / ru) ** 2 + (y / rv) ** 2 <= 1.0


def leaf_branch(rng: np.random.Generator, size: int, green: tuple[float, float, float],
                count: int = 14, leaf: float = 0.09) -> np.ndarray:
    """A twig along v with alternating elliptical leaves; transparent around them."""
    u, v = _grid(size)
    alpha = np.zeros((size, size), bool)
    colour = np.zeros((size, size, 3))
    twig = np.abs(u - 0.5) < 0.012
    for i in range(count):
        t = 0.1 + 0.8 * i / max(count - 1, 1)
        side = -1 if i % 2 else 1
        ang = side * rng.uniform(0.3, 0.8)
        cu = 0.5 + side * rng.uniform(0.1, 0.3)
        m = _ellipse(u, v, cu, t + rng.uniform(-0.03, 0.03), leaf * 0.8, leaf * 1.2, ang)
        shade = rng.uniform(0.75, 1.15)
        colour[m] = np.array(green) * shade
        alpha |= m
    colour[twig & (v < 0.97)] = (0.35, 0.25, 0.15)
    alpha |= twig & (v < 0.97)
    light = 0.85 + 0.3 * value_noise(rng, size, (8, 8), 2)
    return _rgba(colour * light[..., None], alpha.astype(float))


def palm_frond(rng: np.random.Generator, size: int) -> np.ndarray:
    """A palm frond: central rib along v, thin leaflets slanting outward and back."""
    u, v = _grid(size)
    du = np.abs(u - 0.5)
    rib = du < 0.015
    phase = (v + du * 1.3) * 26
    leaflet = (np.abs(phase - np.round(phase)) < 0.22) & (du < 0.48 * np.sin(np.pi * v) ** 0.6)
    alpha = rib | leaflet
    shade = 0.8 + 0.25 * value_noise(rng, size, (6, 6), 2)
    colour = np.dstack([0.25 * shade, 0.55 * shade, 0.18 * shade])
    colour[rib] = (0.55, 0.5, 0.25)
    return _rgba(colour, alpha.astype(float))


def needles(rng: np.random.Generator, size: int) -> np.ndarray:
    """A fir branch: twig along v with short dark needles slanting to both sides."""
    u, v = _grid(size)
    du = u - 0.5
    width = 0.45 * (1 - v) ** 0.7 + 0.04
    twig = np.abs(du) < 0.01
    phase = (v + np.abs(du) * 0.9) * 60
    needle = (np.abs(phase - np.round(phase)) < 0.3) & (np.abs(du) < width)
    noise = value_noise(rng, size, (16, 16), 2)
    alpha = (twig | needle) & (noise > 0.2)
    shade = 0.7 + 0.4 * noise
    colour = np.dstack([0.1 * shade, 0.32 * shade, 0.15 * shade])
    colour[twig] = (0.3, 0.22, 0.12)
    return _rgba(colour, alpha.astype(float))


def cactus_ribs(rng: np.random.Generator, size: int, ribs: int = 10) -> np.ndarray:
    """Vertical light/dark green ribs with pale spine dots along the ridges."""
    u, v = _grid(size)
    ridge = 0.5 + 0.5 * np.cos(2 * np.pi * u * ribs)
    shade = 0.55 + 0.45 * ridge + 0.1 * (value_noise(rng, size, (4, 8), 2) - 0.5)
    colour = np.dstack([0.2 * shade, 0.5 * shade, 0.22 * shade])
    spine = (ridge > 0.93) & (np.abs(np.sin(np.pi * v * 40)) > 0.9)
    colour[spine] = (0.9, 0.88, 0.7)
    return _rgba(colour)


def petals(rng: np.random.Generator, size: int, colour: tuple[float, float, float],
           count: int = 6) -> np.ndarray:
    """A blossom seen from above: `count` rounded petals and a yellow centre, alpha outside."""
    u, v = _grid(size)
    x, y = u - 0.5, v - 0.5
    r = np.hypot(x, y) * 2
    a = np.arctan2(y, x)
    edge = 0.55 + 0.4 * np.abs(np.cos(a * count / 2)) ** 0.6
    petal = r < edge
    centre = r < 0.18
    shade = 0.8 + 0.3 * (1 - r) + 0.1 * value_noise(rng, size, (8, 8), 2)
    rgb = np.dstack([shade * colour[0], shade * colour[1], shade * colour[2]])
    rgb[centre] = (0.95, 0.8, 0.15)
    return _rgba(rgb, (petal | centre).astype(float))


def lichen_stone(rng: np.random.Generator, size: int) -> np.ndarray:
    """Grey granite noise with yellow-green lichen blotches."""
    n = value_noise(rng, size, (6, 6), 5)
    grey = 0.4 + 0.35 * n
    rgb = np.dstack([grey, grey, grey * 1.02])
    lichen = value_noise(rng, size, (5, 5), 3) > 0.62
    rgb[lichen] = np.array([0.62, 0.66, 0.3]) * (0.8 + 0.3 * n[lichen, None])
    return _rgba(rgb)


def mushroom_cap(rng: np.random.Generator, size: int) -> np.ndarray:
    """Red cap with white dots (uv: u around, v from the rim to the top)."""
    u, v = _grid(size)
    rgb = np.dstack([0.75 + 0.1 * v, 0.12 + 0.0 * u, 0.08 + 0.0 * u])
    for _ in range(18):
        cu, cv = rng.random(), rng.uniform(0.15, 0.85)
        d = np.hypot(np.minimum(np.abs(u - cu), 1 - np.abs(u - cu)) * 2.5, v - cv)
        rgb[d < rng.uniform(0.04, 0.07)] = (0.95, 0.93, 0.88)
    return _rgba(rgb)


def stem(rng: np.random.Generator, size: int, tint: tuple[float, float, float]) -> np.ndarray:
    """A plain fibrous stem texture (flowers, mushrooms)."""
    n = value_noise(rng, size, (16, 2), 3)
    shade = 0.8 + 0.3 * n
    return _rgba(np.dstack([shade * tint[0], shade * tint[1], shade * tint[2]]))


def save_png(rgba: np.ndarray, path: Path) -> None:
    """Write an RGBA array as PNG (deterministic bytes for the same pixels), atomically."""
    with atomic_open(path, "wb") as f:
        Image.fromarray(rgba, "RGBA").save(f, format="PNG", optimize=False, compress_level=9)
