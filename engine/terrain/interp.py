"""Bilinear interpolation of small model maps onto world regions (report 1.1.2, `bilinIpol`).

A model map (e.g. 32x32) is sampled at map coordinates `u` (rows) and `v` (columns).
Sampling a grid (a 1-D array of row coordinates times a 1-D array of column coordinates)
is separable: the map is first interpolated along columns (map rows x output columns,
tiny), then whole rows are picked and blended. Every output value is computed with the
same float operations from its own coordinates only, so any sub-grid gives the same bits.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

__all__ = ["Mode", "lerp", "axis_weights", "bilinear_points", "bilinear_grid", "bilin_ipol"]

Mode = Literal["wrap", "clamp"]


def lerp(a: np.ndarray | float, b: np.ndarray | float, t: np.ndarray | float) -> np.ndarray:
    """`a*(1-t) + b*t`: exactly `a` at t=0 and exactly `b` at t=1 (the report's `iPol`)."""
    return np.asarray(a) * (1 - np.asarray(t)) + np.asarray(b) * np.asarray(t)


def axis_weights(coord: np.ndarray, n: int, mode: Mode) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices `i0`, `i1` and fraction `f` (float64) for 1-D map coordinates along an axis of n."""
    c = np.asarray(coord, dtype=np.float64)
    if mode == "clamp":
        c = np.clip(c, 0.0, n - 1.0)
        i = np.floor(c).astype(np.int64)
        f = c - i
        i0 = np.minimum(i, n - 1)
        i1 = np.minimum(i + 1, n - 1)
    elif mode == "wrap":
        i = np.floor(c).astype(np.int64)
        f = c - i
        i0 = np.mod(i, n)
        i1 = np.mod(i + 1, n)
    else:
        raise ValueError(f"unknown interpolation mode {mode!r} (wrap or clamp)")
    return i0, i1, f


def bilinear_points(model: np.ndarray, u: np.ndarray, v: np.ndarray, mode: Mode = "wrap") -> np.ndarray:
    """Sample `model` at arbitrary points (u = row coordinate, v = column coordinate)."""
    m = np.asarray(model, dtype=np.float64)
    r0, r1, fu = axis_weights(u, m.shape[0], mode)
    c0, c1, fv = axis_weights(v, m.shape[1], mode)
    top = m[r0, c0] * (1 - fv) + m[r0, c1] * fv
    bot = m[r1, c0] * (1 - fv) + m[r1, c1] * fv
    return top * (1 - fu) + bot * fu


def bilinear_grid(
    model: np.ndarray, u: np.ndarray, v: np.ndarray, mode: Mode = "wrap", amp: float = 1.0
) -> np.ndarray:
    """Sample `model` on the grid u (rows, 1-D) x v (columns, 1-D); float32, times `amp`."""
    m = np.asarray(model)
    r0, r1, fu = axis_weights(u, m.shape[0], mode)
    c0, c1, fv = axis_weights(v, m.shape[1], mode)
    lo, hi = int(min(r0.min(), r1.min())), int(max(r0.max(), r1.max()))
    if hi - lo + 1 <= 2 * (len(r0) + 1):  # only the map rows in use (maps may be large)
        m = m[lo : hi + 1]
        r0, r1 = r0 - lo, r1 - lo
    else:
        used, inv = np.unique(np.concatenate([r0, r1]), return_inverse=True)
        m = m[used]
        r0, r1 = inv[: len(r0)], inv[len(r0) :]
    m = m.astype(np.float64, copy=False)
    cols = (m[:, c0] * (1 - fv) + m[:, c1] * fv) * amp  # map rows x output columns
    table = cols.astype(np.float32)
    out = table[r0]
    diff = table[r1]
    diff -= out
    diff *= fu.astype(np.float32)[:, None]
    out += diff
    return out


def bilin_ipol(
    target: np.ndarray,
    model: np.ndarray,
    freq: float,
    amp: float,
    *,
    z0: int = 0,
    x0: int = 0,
    world_size: int | None = None,
    mode: Mode = "wrap",
) -> np.ndarray:
    """Add `amp * model` stretched over the world to `target` (the region at row z0, column x0).

    `freq` is how often the map spans the world: map coordinate = world index * freq *
    map length / world size (the report: frequency 0.3 with a 32 map over 1024 vertices
    gives about 10 noise values per axis).
    """
    n = world_size if world_size is not None else max(target.shape)
    zs = np.arange(z0, z0 + target.shape[0], dtype=np.float64)
    xs = np.arange(x0, x0 + target.shape[1], dtype=np.float64)
    u = zs * (freq * model.shape[0] / n)
    v = xs * (freq * model.shape[1] / n)
    target += bilinear_grid(model, u, v, mode, amp)
    return target
