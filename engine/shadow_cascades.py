"""Cascaded shadow maps: splits, stable cascade cameras and the cache that decides redraws.

The cascades share one depth atlas (`count` tiles of `texels`² side by side). Cascade
`i` covers the view-depth slice `[split[i], split[i+1]]` (a practical split scheme:
`lam` of the logarithmic split plus `1 - lam` of the linear one) with the bounding sphere
of that slice, so its size, and hence its texel, never changes while the camera turns.

Caching: a cascade's light camera is centred on the sphere's centre *snapped* to a grid of
`step` metres in light space (a whole number of texels: no shimmering). The tile is kept
until the snapped centre moves, the sun turns more than `sun_step_deg`, or its casters
change (`version`); of the cascades that want a redraw only the stalest is redrawn per
frame, unless the camera has moved so far that the kept tile no longer covers the slice
(the tile's radius has one `step` of margin for that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pyglm import glm

__all__ = ["Cascade", "CascadeCache", "practical_splits", "slice_sphere"]


def practical_splits(near: float, far: float, count: int, lam: float) -> list[float]:
    """`count + 1` view distances from `near` to `far`: lam * log + (1 - lam) * linear."""
    out = []
    for i in range(count + 1):
        f = i / count
        log = near * (far / near) ** f
        lin = near + (far - near) * f
        out.append(lam * log + (1.0 - lam) * lin)
    return out


def slice_sphere(near: float, far: float, tan_x: float, tan_y: float) -> tuple[float, float]:
    """(distance of the centre along the view axis, radius) of a sphere around a slice."""
    kk = tan_x * tan_x + tan_y * tan_y
    c = min(far, 0.5 * (near + far) * (1.0 + kk))
    r = max(math.sqrt((far - c) ** 2 + far * far * kk), math.sqrt((c - near) ** 2 + near * near * kk))
    return c, r


@dataclass(slots=True)
class Cascade:
    """One cascade this frame: the matrix its tile was drawn with, where the tile is, whether
    the casters draw it this frame."""

    index: int
    near: float  # view distance where the slice starts
    far: float  # and ends
    matrix: Any  # light view-projection the tile holds (drawn now or earlier)
    viewport: tuple[int, int, int, int]  # the tile in the atlas, texels
    texel: float  # metres per texel
    centre: Any  # world-space centre of the tile's light camera
    radius: float  # half the tile's width, metres
    redraw: bool = False
    depth: float = 1.0  # metres of light depth the tile's 0..1 depth range spans


@dataclass(slots=True)
class _Kept:
    key: tuple[int, int, int]
    sun: Any
    version: int
    centre_ls: Any
    matrix: Any
    centre: Any
    age: int = 0


def _light_view(sun_dir: Any) -> Any:
    up = glm.vec3(0, 1, 0) if abs(sun_dir.y) < 0.99 else glm.vec3(1, 0, 0)
    return glm.lookAt(glm.vec3(0), -sun_dir, up)


@dataclass
class CascadeCache:
    """Per-cascade kept tiles; `update` returns this frame's cascades and which to redraw."""

    kept: list[_Kept | None] = field(default_factory=list)
    redraws: int = 0  # tiles redrawn so far (a statistic)
    depth_reach: float = 1500.0  # metres of casters kept towards the sun beyond the sphere

    def invalidate(self) -> None:
        """Forget every tile (the atlas was reallocated, or the settings changed)."""
        self.kept = []

    def update(self, camera_pos: Any, forward: Any, fov_deg: float, aspect: float, near: float,
               sun_dir: Any, count: int, texels: int, distance: float, lam: float,
               sun_step_deg: float, version: int = 0, max_redraws: int = 1) -> list[Cascade]:
        """This frame's cascades (each tile's matrix and whether to redraw it now)."""
        if len(self.kept) != count:
            self.kept = [None] * count
        tan_y = math.tan(math.radians(fov_deg) * 0.5)
        splits = practical_splits(max(near, 0.1), max(distance, near + 1.0), count, lam)
        sun_dir = glm.normalize(glm.vec3(sun_dir))
        cos_step = math.cos(math.radians(sun_step_deg))
        out, wanted = [], []
        for i in range(count):
            c, r = slice_sphere(splits[i], splits[i + 1], tan_y * aspect, tan_y)
            centre = glm.vec3(camera_pos) + glm.vec3(forward) * c
            radius = 1.25 * r  # the kept tile covers the slice while it moved < 0.25 r
            texel = 2.0 * radius / texels
            step = texel * max(1, math.floor(0.25 * r / texel))  # whole texels, <= the margin
            kept = self.kept[i]
            sun = kept.sun if kept is not None else sun_dir
            ls = _light_view(sun) * glm.vec4(centre, 1.0)  # type: ignore[call-overload]
            key = (math.floor(ls.x / step + 0.5), math.floor(ls.y / step + 0.5),
                   math.floor(ls.z / step + 0.5))
            must = kept is None or math.hypot(ls.x - kept.centre_ls.x,
                                              ls.y - kept.centre_ls.y) > step
            want = must or kept is None or key != kept.key or kept.version != version \
                or glm.dot(sun_dir, kept.sun) < cos_step
            if kept is not None:
                kept.age += 1
            out.append(Cascade(i, splits[i], splits[i + 1], None, (i * texels, 0, texels, texels),
                               texel, centre, radius, depth=2.0 * radius + self.depth_reach + 200.0))
            if want:
                wanted.append((must, kept.age if kept else 1 << 30, i, step, centre))
        wanted.sort(key=lambda w: (not w[0], -w[1], w[2]))
        budget = max_redraws
        for must, _, i, step, centre in wanted:
            if not must and budget <= 0:
                continue
            budget -= 0 if must else 1
            view = _light_view(sun_dir)
            ls = view * glm.vec4(centre, 1.0)  # type: ignore[call-overload]
            key = (math.floor(ls.x / step + 0.5), math.floor(ls.y / step + 0.5),
                   math.floor(ls.z / step + 0.5))
            snapped = glm.vec3(key[0] * step, key[1] * step, key[2] * step)
            radius = out[i].radius
            proj = glm.ortho(snapped.x - radius, snapped.x + radius, snapped.y - radius,
                             snapped.y + radius, -snapped.z - radius - self.depth_reach,
                             -snapped.z + radius + 200.0)
            world = glm.vec3(glm.inverse(view) * glm.vec4(snapped, 1.0))  # type: ignore[call-overload]
            self.kept[i] = _Kept(key, glm.vec3(sun_dir), version, snapped, proj * view, world)
            out[i].redraw = True
            self.redraws += 1
        for i, cas in enumerate(out):
            kept = self.kept[i]
            assert kept is not None
            cas.matrix, cas.centre = kept.matrix, kept.centre
        return out
