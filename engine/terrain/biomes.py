"""Biome stamps (report 1.1.6): mountains, diamond-square mountains, deserts, lakes, rivers.

A stamp changes heights (and marks biome materials) inside its bounding box as a function
of world coordinates and the height already there, so a stamp gives the same values in any
tile that contains a vertex. Stamps are built once per recipe by the plan (`plan.py`),
which also draws their random parts (diamond-square maps, river midpoints).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .interp import bilinear_grid, bilinear_points
from .maps import MAP_SIZE
from .materials import Material
from .noise import Octave, gradient_grid

__all__ = [
    "NO_BIOME",
    "Band",
    "Stamp",
    "MapMountain",
    "DSMountain",
    "Desert",
    "Lake",
    "apply_stamps",
    "bezier",
    "bezier_chain",
    "river_controls",
    "LAKE_BED_W",
    "SHORE_W",
    "BANK_W",
]

NO_BIOME = 255
LAKE_BED_W = 0.3  # weight from which a lake (or river lake) is bed
PIT_NEIGHBOURS = 4  # of the 8 around it, bed vertices a bent lake's bed vertex needs
SHORE_W = 0.06  # weight from which a lake's rim is shore
BANK_W = 0.02  # weight from which a river's rim is bank


@dataclass(slots=True)
class Band:
    """A grid of vertices being generated: heights, biome material marks and world indices."""

    h: np.ndarray  # float32 [rows, cols], metres
    bio: np.ndarray  # uint8, NO_BIOME or the material a biome asks for
    bank: np.ndarray  # bool, river bank (earth unless bed or sea)
    zs: np.ndarray  # int64 world row of each band row (non-decreasing)
    xs: np.ndarray  # int64 world column of each band column (non-decreasing)

    @classmethod
    def empty(cls, zs: np.ndarray, xs: np.ndarray) -> Band:
        """A band of zero heights over rows zs x columns xs."""
        shape = (len(zs), len(xs))
        return cls(
            np.zeros(shape, np.float32),
            np.full(shape, NO_BIOME, np.uint8),
            np.zeros(shape, bool),
            np.asarray(zs, np.int64),
            np.asarray(xs, np.int64),
        )

    def window(self, z0: float, z1: float, x0: float, x1: float) -> tuple[slice, slice] | None:
        """Band index slices of the world box [z0, z1] x [x0, x1], or None if they miss."""
        ra, rb = np.searchsorted(self.zs, z0, "left"), np.searchsorted(self.zs, z1, "right")
        ca, cb = np.searchsorted(self.xs, x0, "left"), np.searchsorted(self.xs, x1, "right")
        if ra >= rb or ca >= cb:
            return None
        return slice(int(ra), int(rb)), slice(int(ca), int(cb))


class Stamp:
    """Base of a biome stamp: a centre, a half-size and `apply(band)`."""

    __slots__ = ("cx", "cz", "rx", "rz")

    def __init__(self, cx: float, cz: float, rx: float, rz: float) -> None:
        self.cx, self.cz, self.rx, self.rz = float(cx), float(cz), float(rx), float(rz)

    def bbox(self) -> tuple[float, float, float, float]:
        """World box (z0, z1, x0, x1) outside which the stamp changes nothing."""
        return self.cz - self.rz, self.cz + self.rz, self.cx - self.rx, self.cx + self.rx

    def apply(self, band: Band) -> None:
        """Change the band where the stamp reaches (see also `apply_stamps`)."""
        win = band.window(*self.bbox())
        if win is not None:
            self._apply(band, *win)

    def _apply(self, band: Band, rows: slice, cols: slice) -> None:
        raise NotImplementedError

    def _local(self, band: Band, rows: slice, cols: slice, n: int,
               reach: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Map coordinates (0..n) of the window's rows and columns across the stamp (across
        `reach` cells either side of its centre, when the box reaches further)."""
        rz, rx = (self.rz, self.rx) if reach is None else (reach, reach)
        u = (band.zs[rows] - (self.cz - rz)) * (n / (2 * rz))
        v = (band.xs[cols] - (self.cx - rx)) * (n / (2 * rx))
        return u, v


def outline_warp(rng: np.random.Generator, radius: float, warp: float) -> list[Octave]:
    """Two octaves of gradient noise per axis that bend a stamp's outline: wavelengths of
    0.6 and 0.3 of the radius, amplitudes `warp` and half of it in units of the radius (so
    the outline moves by up to about 1.5 warp radii); [] for `warp` 0 (the report's shapes)."""
    if warp <= 0.0:
        return []
    out = []
    for _axis in range(2):
        for wavelength, amp in ((0.6, warp), (0.3, 0.5 * warp)):
            off = rng.random(2) * 4096.0
            out.append(Octave(1.0 / (wavelength * radius), amp, float(off[0]), float(off[1]),
                              int(rng.integers(1, 2**32))))
    return out


def warp_reach(octaves: list[Octave]) -> float:
    """How far, in radii, the warp can move an outline: the larger axis's sum of amplitudes
    (gradient noise stays within about +-1); 0 without a warp."""
    half = len(octaves) // 2
    return max(sum((o.amp for o in octaves[:half]), 0.0), sum((o.amp for o in octaves[half:]), 0.0))


def warp_offsets(octaves: list[Octave], zs: np.ndarray, xs: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray] | None:
    """The outline warp (`outline_warp`) on the grid zs x xs: offsets of the two local
    coordinates in units of the radius (float32), or None without a warp. Each value depends
    only on its own world coordinates, so every band of the world gets the same bits."""
    if not octaves:
        return None
    half = len(octaves) // 2
    du, dv = (sum(gradient_grid(o, zs, xs) for o in part)
              for part in (octaves[:half], octaves[half:]))
    return du, dv  # type: ignore[return-value]



class MapMountain(Stamp):
    """`height` times mountain map 1, 2 or 3 spread over [x - range, x + range]."""

    __slots__ = ("height", "model")

    def __init__(self, cx: float, cz: float, r: float, height: float, model: np.ndarray) -> None:
        super().__init__(cx, cz, r, r)
        self.height, self.model = height, model

    def _apply(self, band: Band, rows: slice, cols: slice) -> None:
        u, v = self._local(band, rows, cols, MAP_SIZE)
        band.h[rows, cols] += bilinear_grid(self.model, u, v, "clamp", self.height)


class DSMountain(Stamp):
    """`putDSMountain`: a diamond-square map weighted by mountain map 3 (0 at the rim)."""

    __slots__ = ("height", "roughness", "ds", "weight")

    def __init__(
        self,
        cx: float,
        cz: float,
        r: float,
        height: float,
        roughness: float,
        ds: np.ndarray,
        weight: np.ndarray,
    ) -> None:
        super().__init__(cx, cz, r, r)
        self.height, self.roughness, self.ds, self.weight = height, roughness, ds, weight

    def _apply(self, band: Band, rows: slice, cols: slice) -> None:
        u, v = self._local(band, rows, cols, MAP_SIZE)
        w = bilinear_grid(self.weight, u, v, "clamp")
        n = self.ds.shape[0] - 1
        d = bilinear_grid(self.ds, u * (n / MAP_SIZE), v * (n / MAP_SIZE), "clamp", self.roughness)
        d += np.float32(1)
        np.maximum(d, np.float32(0), out=d)
        d *= w
        d *= np.float32(self.height)
        band.h[rows, cols] += d


class Desert(Stamp):
    """Flatten towards `level` with mountain map 3 as weight, add dunes, mark sand."""

    __slots__ = ("level", "dune_height", "dunes", "weight", "dune_map", "r", "warp")

    def __init__(
        self,
        cx: float,
        cz: float,
        r: float,
        level: float,
        dune_height: float,
        dunes: float,
        weight: np.ndarray,
        dune_map: np.ndarray,
        warp: list[Octave] | None = None,
    ) -> None:
        self.warp = warp or []
        reach = r * (1.0 + warp_reach(self.warp))
        super().__init__(cx, cz, reach, reach)
        self.r = float(r)
        self.level, self.dune_height, self.dunes = level, dune_height, dunes
        self.weight, self.dune_map = weight, dune_map

    def _apply(self, band: Band, rows: slice, cols: slice) -> None:
        u, v = self._local(band, rows, cols, MAP_SIZE, self.r)  # the map across r, not the box
        offsets = warp_offsets(self.warp, band.zs[rows], band.xs[cols])
        if offsets is None:
            w = bilinear_grid(self.weight, u, v, "clamp", 2.5)
        else:  # the outline bent: the map read at warped points (a radius: MAP_SIZE / 2)
            du, dv = offsets
            n = MAP_SIZE / 2
            w = bilinear_points(self.weight, u[:, None] + du * n, v[None, :] + dv * n,
                                "clamp").astype(np.float32)
            w *= np.float32(2.5)
        np.minimum(w, np.float32(1), out=w)
        h = band.h[rows, cols]
        h *= np.float32(1) - w
        h += w * np.float32(self.level)
        k = self.dunes  # dune periods across the desert; the dune map wraps
        dune = bilinear_grid(self.dune_map, u * k, v * k, "wrap", self.dune_height)
        dune *= w
        h += dune
        band.bio[rows, cols][w > 0.15] = Material.SAND


class Lake(Stamp):
    """`putLake`: the negative 17x17 Gaussian, rotated and scaled, lerped towards `bottom`.

    In river mode (`carve`), the lake only ever lowers the ground and marks river bed and
    banks instead of lake bed and shore.
    """

    __slots__ = ("bottom", "cos", "sin", "ax", "az", "gauss", "shore", "carve", "level", "warp")

    def __init__(
        self,
        cx: float,
        cz: float,
        radius: float,
        stretch: float,
        rotation_deg: float,
        bottom: float,
        gauss: np.ndarray,
        shore: bool = True,
        carve: bool = False,
        level: float | None = None,
        warp: list[Octave] | None = None,
    ) -> None:
        ax, az = float(radius), float(radius) * float(stretch)
        self.warp = warp or []
        ext = float(np.hypot(ax, az)) * (1.0 + warp_reach(self.warp))
        super().__init__(cx, cz, ext, ext)
        t = np.deg2rad(rotation_deg)
        self.cos, self.sin, self.ax, self.az = float(np.cos(t)), float(np.sin(t)), ax, az
        self.bottom, self.gauss, self.shore, self.carve = float(bottom), gauss, shore, carve
        # the water level: a lake with one is shaped into a basin that holds water up to it
        # (bed below, rim above, however the ground slopes); a river stamp's is its surface
        self.level = None if level is None else float(level)

    def weights(self, zs: np.ndarray, xs: np.ndarray) -> np.ndarray:
        """Lake weight (1 in the centre, 0 at and beyond the rim) on the grid zs x xs, float32.

        A bent outline (`warp`) can cross the bed's weight in pockets a vertex or two wide:
        a bed vertex with fewer than PIT_NEIGHBOURS bed vertices around it is moved to the
        shore (its weight just under LAKE_BED_W), since smoothing the ground would lift it to
        the rim around it, a dry pit in the lake."""
        zs, xs = np.asarray(zs, np.float64), np.asarray(xs, np.float64)
        if not self.warp or len(zs) == 0 or len(xs) == 0:
            return self._weights(zs, xs)
        dz = zs[1] - zs[0] if len(zs) > 1 else 1.0
        dx = xs[1] - xs[0] if len(xs) > 1 else 1.0
        pz = np.concatenate([[zs[0] - dz], zs, [zs[-1] + dz]])
        px = np.concatenate([[xs[0] - dx], xs, [xs[-1] + dx]])
        w = self._weights(pz, px)
        bed = w >= np.float32(LAKE_BED_W)
        around = sum(bed[1 + a:bed.shape[0] - 1 + a, 1 + b:bed.shape[1] - 1 + b].astype(np.int8)
                     for a in (-1, 0, 1) for b in (-1, 0, 1) if a or b)
        w = w[1:-1, 1:-1]
        pit = bed[1:-1, 1:-1] & (around < PIT_NEIGHBOURS)
        w[pit] = np.float32(LAKE_BED_W) - np.float32(1e-3)
        return w

    def _weights(self, zs: np.ndarray, xs: np.ndarray) -> np.ndarray:
        dx = (np.asarray(xs, np.float64) - self.cx)[None, :]
        dz = (np.asarray(zs, np.float64) - self.cz)[:, None]
        lu = (self.cos * dx + self.sin * dz) / self.ax
        lv = (-self.sin * dx + self.cos * dz) / self.az
        offsets = warp_offsets(self.warp, zs, xs)
        if offsets is not None:  # the outline bent by noise (the report's is an ellipse)
            lu = lu + offsets[0]
            lv = lv + offsets[1]
        inside = (np.abs(lu) < 1) & (np.abs(lv) < 1)
        n = self.gauss.shape[0] - 1
        w = bilinear_points(self.gauss, (lv + 1) * (n / 2), (lu + 1) * (n / 2), "clamp")
        return np.where(inside, w, 0.0).astype(np.float32)

    def _apply(self, band: Band, rows: slice, cols: slice) -> None:
        w = self.weights(band.zs[rows], band.xs[cols])
        h = band.h[rows, cols]
        new = h * (np.float32(1) - w)
        new += w * np.float32(self.bottom)
        bio = band.bio[rows, cols]
        if self.carve:
            np.minimum(h, new, out=h)
            bed = (w >= LAKE_BED_W) & (bio != Material.LAKE_BED)
            bio[bed] = Material.RIVER_BED
            band.bank[rows, cols] |= w > BANK_W
        else:
            if self.level is not None:
                basin(new, w, self.level)
            h[...] = new
            if self.shore:
                bio[(w >= SHORE_W) & (w < LAKE_BED_W) & (bio != Material.LAKE_BED)] = Material.SAND
            bio[w >= LAKE_BED_W] = Material.LAKE_BED


LAKE_BED_DEPTH = 1.2  # metres the lake bed lies at least below the water level
LAKE_RIM_HEIGHT = 1.2  # metres the rim of a lake's basin stands at least above it
LAKE_RIM_W = 0.2  # weight from which the shore is the basin's rim, at the rim's height


def basin(h: np.ndarray, w: np.ndarray, level: float) -> None:
    """Shape heights `h` (in place) under lake weights `w` into a basin holding water at
    `level`: the bed (w >= LAKE_BED_W) lies LAKE_BED_DEPTH below it or deeper, the shore
    ring stands LAKE_RIM_HEIGHT above it (a dam where the ground falls away), ramping
    back to the ground towards the lake's outer edge (w = 0)."""
    bed = w >= LAKE_BED_W
    np.minimum(h, np.float32(level - LAKE_BED_DEPTH), out=h, where=bed)
    rim = np.float32(level + LAKE_RIM_HEIGHT)
    # the ring next to the bed stands exactly at the rim, so that smoothing the bed with its
    # neighbours cannot lift it over the water, however steep the ground beyond
    h[(w >= LAKE_RIM_W) & ~bed] = rim
    ramp = np.clip(w / np.float32(SHORE_W), 0.0, 1.0).astype(np.float32)
    raised = h + ramp * (rim - h)
    np.maximum(h, raised, out=h, where=~bed & (w > 0) & (h < rim))


def bezier(controls: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of the Bezier curve of `controls` (k x 2) at parameters t, by de Casteljau."""
    pts = np.broadcast_to(np.asarray(controls, np.float64), (len(t),) + np.shape(controls)).copy()
    tt = np.asarray(t, np.float64)[:, None, None]
    while pts.shape[1] > 1:
        pts = pts[:, :-1] * (1 - tt) + pts[:, 1:] * tt
    return pts[:, 0]


def river_controls(
    start: tuple[float, float],
    end: tuple[float, float],
    wiggle: float,
    rng: np.random.Generator,
    segment: float = 48.0,
) -> np.ndarray:
    """Start, random midpoints along the straight line (displaced sideways by up to
    `wiggle` times the length), end; as a k x 2 array of (x, z).

    The number of midpoints grows with the length (one per `segment` cells, at most 6).
    """
    a, b = np.asarray(start, np.float64), np.asarray(end, np.float64)
    length = float(np.hypot(*(b - a)))
    k = int(np.clip(length // segment, 1, 6))  # a few bends; more would zigzag
    t = (np.arange(1, k + 1) - 0.5 + rng.random(k) * 0.5) / (k + 0.5)
    t = np.sort(np.clip(t, 0.02, 0.98))
    normal = np.array([-(b - a)[1], (b - a)[0]]) / max(length, 1e-9)
    off = (rng.random(k) * 2 - 1) * wiggle * length
    mids = a[None, :] + t[:, None] * (b - a)[None, :] + off[:, None] * normal[None, :]
    return np.vstack([a, mids, b])


def bezier_chain(controls: np.ndarray, step: float) -> np.ndarray:
    """Dense points (about `step` apart) of a smooth curve through the river's control points.

    Consecutive quadratic Bezier pieces join at the midpoints between control points, with
    the control points as their middle handles; the chain starts at the first control point
    and ends at the last one.
    """
    p = np.asarray(controls, np.float64)
    if len(p) < 3:
        p = np.vstack([p[0], (p[0] + p[-1]) / 2, p[-1]])
    joins = np.vstack([p[0], (p[1:-2] + p[2:-1]) / 2, p[-1]])
    pieces = []
    for i in range(len(joins) - 1):
        ctrl = np.vstack([joins[i], p[i + 1], joins[i + 1]])
        length = float(np.hypot(*(ctrl[1] - ctrl[0])) + np.hypot(*(ctrl[2] - ctrl[1])))
        n = max(2, int(np.ceil(length / step)) + 1)
        t = np.linspace(0.0, 1.0, n)
        pieces.append(bezier(ctrl, t if i == 0 else t[1:]))
    return np.vstack(pieces)


def apply_stamps(stamps: list[Stamp], band: Band, boxes: np.ndarray | None = None) -> None:
    """Apply stamps in order, skipping at once those whose box misses the band.

    `boxes` (stamps x 4: z0, z1, x0, x1) may be passed in to avoid rebuilding it per band.
    """
    if not stamps:
        return
    b = np.array([s.bbox() for s in stamps]) if boxes is None else boxes
    hit = (
        (b[:, 1] >= band.zs[0])
        & (b[:, 0] <= band.zs[-1])
        & (b[:, 3] >= band.xs[0])
        & (b[:, 2] <= band.xs[-1])
    )
    for i in np.flatnonzero(hit):
        stamps[i].apply(band)
