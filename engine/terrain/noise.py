"""Noise for the macro structure (report 1.1.3) and coherent gradient noise (fBm).

Both are evaluated on a grid of world coordinates given as a 1-D array of rows and a 1-D
array of columns. All per-axis work (lattice cells, fade curves, gradient tables) is done
on 1-D arrays; the 2-D work is a few float32 elementwise operations per octave. Each value
depends only on its own world coordinates, so any tile of the world gives the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .interp import bilinear_grid

__all__ = [
    "Octave",
    "OctaveColumns",
    "fbm_octaves",
    "prepare_columns",
    "add_rows",
    "gradient_grid",
    "fbm_grid",
    "noisemap_octaves",
    "noisemap_grid",
]

_M32 = np.uint64(0xFFFFFFFF)
_DIRS = np.arange(16) * (2 * np.pi / 16)
_GX = np.cos(_DIRS)
_GZ = np.sin(_DIRS)
# 2-D Perlin noise with unit gradients stays within about +-0.7; scale it to about +-1.
_NORM = float(np.sqrt(2.0))


@dataclass(frozen=True, slots=True)
class Octave:
    """One octave: lattice frequency (cells per metre), amplitude (metres), offset, hash salt."""

    freq: float
    amp: float
    off_x: float
    off_z: float
    salt: int


def fbm_octaves(
    rng: np.random.Generator, wavelength: float, amplitude: float, octaves: int, jitter: bool = True
) -> list[Octave]:
    """Octaves: frequency x~2, amplitude /~2; `jitter` adds the report's small random factor."""
    out: list[Octave] = []
    freq, amp = 1.0 / wavelength, amplitude
    for _ in range(octaves):
        off = rng.random(2) * 4096.0
        out.append(Octave(freq, amp, float(off[0]), float(off[1]), int(rng.integers(1, 2**32))))
        step_f = 2.0 + (rng.random() / 5.0 - 0.2) if jitter else 2.0
        step_a = 2.0 + (rng.random() / 5.0 - 0.2) if jitter else 2.0
        freq *= step_f
        amp /= step_a
    return out


def _hash(i: np.ndarray, j: np.ndarray, salt: int) -> np.ndarray:
    """A 32-bit integer hash of lattice points (i, j), broadcast."""
    h = (i.astype(np.uint64) * np.uint64(0x8DA6B343)) ^ (j.astype(np.uint64) * np.uint64(0xD8163841))
    h = (h ^ np.uint64(salt)) & _M32
    h ^= h >> np.uint64(16)
    h = (h * np.uint64(0x7FEB352D)) & _M32
    h ^= h >> np.uint64(15)
    h = (h * np.uint64(0x846CA68B)) & _M32
    h ^= h >> np.uint64(16)
    return h


def _fade(t: np.ndarray) -> np.ndarray:
    """Perlin's quintic fade 6t^5 - 15t^4 + 10t^3."""
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def _axis(coord_m: np.ndarray, freq: float, off: float) -> tuple[np.ndarray, np.ndarray]:
    """Lattice cell index and fraction (float64) of world coordinates in metres."""
    u = np.asarray(coord_m, dtype=np.float64) * freq + off
    i = np.floor(u)
    return i.astype(np.int64), u - i


@dataclass(frozen=True, slots=True)
class OctaveColumns:
    """Per-column part of one octave for a range of lattice rows: p, q (float32, rows x columns)."""

    octave: Octave
    jmin: int
    p: np.ndarray
    q: np.ndarray

    def columns(self, a: int, b: int) -> OctaveColumns:
        """The tables of prepared columns a:b only (views)."""
        return OctaveColumns(self.octave, self.jmin, self.p[:, a:b], self.q[:, a:b])


def prepare_columns(octave: Octave, xs_m: np.ndarray, z_lo_m: float, z_hi_m: float) -> OctaveColumns:
    """Column tables of `octave` for columns xs (metres) and rows between z_lo and z_hi (metres)."""
    ix, fx = _axis(xs_m, octave.freq, octave.off_x)
    jz, _ = _axis(np.array([z_lo_m, z_hi_m]), octave.freq, octave.off_z)
    imin, jmin = int(ix.min()), int(jz[0])
    lat_i = np.arange(imin, int(ix.max()) + 2, dtype=np.int64)
    lat_j = np.arange(jmin, int(jz[1]) + 2, dtype=np.int64)
    h = _hash(lat_i[None, :], lat_j[:, None], octave.salt) & np.uint64(15)
    gx, gz = _GX[h], _GZ[h]  # lattice rows x lattice columns
    a0 = ix - imin
    sx = _fade(fx)
    amp = octave.amp * _NORM
    # Per lattice row j and output column: the x part of the two corners on that row.
    p = (gx[:, a0] * ((1 - sx) * fx) + gx[:, a0 + 1] * (sx * (fx - 1))) * amp
    q = (gz[:, a0] * (1 - sx) + gz[:, a0 + 1] * sx) * amp
    return OctaveColumns(octave, jmin, p.astype(np.float32), q.astype(np.float32))


def add_rows(cols: OctaveColumns, zs_m: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Add the octave on rows zs (metres) x the prepared columns into `out` (float32)."""
    o = cols.octave
    iz, fz = _axis(zs_m, o.freq, o.off_z)
    b0 = iz - cols.jmin
    s = _fade(fz)
    w = (
        (1 - s).astype(np.float32)[:, None],
        s.astype(np.float32)[:, None],
        ((1 - s) * fz).astype(np.float32)[:, None],
        (s * (fz - 1)).astype(np.float32)[:, None],
    )
    tmp = np.empty(out.shape, np.float32)
    cuts = np.flatnonzero(np.diff(b0)) + 1
    if len(cuts) <= 16:  # few lattice rows: broadcast each one over its run of output rows
        for ra, rb in zip(np.r_[0, cuts], np.r_[cuts, len(b0)], strict=True):
            b = int(b0[ra])
            terms = (cols.p[b], cols.p[b + 1], cols.q[b], cols.q[b + 1])
            t, o_ = tmp[ra:rb], out[ra:rb]
            for wk, tk in zip(w, terms, strict=True):
                np.multiply(wk[ra:rb], tk, out=t)
                o_ += t
        return out
    terms = (cols.p[b0], cols.p[b0 + 1], cols.q[b0], cols.q[b0 + 1])
    for wk, tk in zip(w, terms, strict=True):
        np.multiply(wk, tk, out=tmp)
        out += tmp
    return out


def gradient_grid(octave: Octave, zs_m: np.ndarray, xs_m: np.ndarray) -> np.ndarray:
    """One octave of 2-D gradient (Perlin) noise on the grid zs x xs (metres), float32."""
    zs = np.asarray(zs_m, dtype=np.float64)
    cols = prepare_columns(octave, xs_m, float(zs.min()), float(zs.max()))
    return add_rows(cols, zs, np.zeros((len(zs), len(xs_m)), np.float32))


def fbm_grid(
    octaves: list[Octave], zs_m: np.ndarray, xs_m: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """Sum of gradient-noise octaves on the grid zs x xs (metres), added into `out` (float32)."""
    zs = np.asarray(zs_m, dtype=np.float64)
    if out is None:
        out = np.zeros((len(zs), len(xs_m)), np.float32)
    for o in octaves:
        add_rows(prepare_columns(o, xs_m, float(zs.min()), float(zs.max())), zs, out)
    return out


def noisemap_octaves(
    rng: np.random.Generator, octaves: int, amp: float, jitter: bool = True
) -> list[tuple[float, float]]:
    """(frequency, amplitude) pairs of the report's roughing loop in `terraform`."""
    out: list[tuple[float, float]] = []
    freq = 1.0
    for i in range(octaves):
        if i > 30:
            freq = 27.0 + rng.random() / 2.0
        out.append((freq, amp))
        freq *= 2.0 + (rng.random() / 5.0 - 0.2) if jitter else 2.0
        amp /= 2.0 + (rng.random() / 5.0 - 0.2) if jitter else 2.0
    return out


def noisemap_grid(
    model: np.ndarray,
    passes: list[tuple[float, float]],
    zs: np.ndarray,
    xs: np.ndarray,
    world_size: int,
    out: np.ndarray | None = None,
    mode: str = "wrap",
) -> np.ndarray:
    """Sum `amp * model` stretched `freq` times over the world per pass (report `bilinIpol`)."""
    if out is None:
        out = np.zeros((len(zs), len(xs)), np.float32)
    z = np.asarray(zs, dtype=np.float64)
    x = np.asarray(xs, dtype=np.float64)
    for freq, amp in passes:
        u = z * (freq * model.shape[0] / world_size)
        v = x * (freq * model.shape[1] / world_size)
        out += bilinear_grid(model, u, v, mode, amp)  # type: ignore[arg-type]
    return out
