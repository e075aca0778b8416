"""Diamond-square height maps (report 1.1.4), vectorised level by level.

Size 2**n + 1. The four corners (indices 0 and 2**n) get random values in [-rough, rough).
Each level with step s and half h = s/2: the square step sets every square centre to the
mean of its four corners plus a displacement in [-rough, rough); the diamond step sets every
edge midpoint to the mean of its four neighbours (three on the map border) plus a
displacement; then rough halves. The report's listing writes the corners at index size-1
(its exponent) instead of the last index; this implements the algorithm, not the listing.
"""

from __future__ import annotations

import numpy as np

__all__ = ["diamond_square", "flatland"]


def _disp(rng: np.random.Generator, shape: tuple[int, int], rough: float) -> np.ndarray:
    """Displacements rough * uniform[-1, 1) as float32."""
    d = rng.random(shape, dtype=np.float32)
    d *= np.float32(2 * rough)
    d -= np.float32(rough)
    return d


def diamond_square(
    n: int, rough: float, seed: int | np.random.Generator = 0, apply_flatland: bool = True
) -> np.ndarray:
    """A (2**n + 1)^2 float32 diamond-square map; the flatland rule applied unless told not to."""
    if n < 1:
        raise ValueError(f"diamond_square: n must be >= 1, got {n}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    size = 2**n + 1
    m = np.zeros((size, size), np.float32)
    m[:: size - 1, :: size - 1] = _disp(rng, (2, 2), rough)
    step = size - 1
    while step > 1:
        half = step // 2
        k = (size - 1) // step
        # Square step: centres from the four corners.
        c = m[0:-1:step, 0:-1:step] + m[0:-1:step, step::step]
        c += m[step::step, 0:-1:step]
        c += m[step::step, step::step]
        c *= np.float32(0.25)
        c += _disp(rng, (k, k), rough)
        m[half::step, half::step] = c
        # Diamond step, midpoints on rows of corners: left/right corners, up/down centres.
        a = m[0::step, 0:-1:step] + m[0::step, step::step]
        cnt = np.full((k + 1, 1), 2, np.float32)
        a[1:] += c
        a[:-1] += c
        cnt[1:] += 1
        cnt[:-1] += 1
        a /= cnt
        a += _disp(rng, (k + 1, k), rough)
        # Diamond step, midpoints on rows of centres: up/down corners, left/right centres.
        b = m[0:-1:step, 0::step] + m[step::step, 0::step]
        cnt_b = np.full((1, k + 1), 2, np.float32)
        b[:, 1:] += c
        b[:, :-1] += c
        cnt_b[:, 1:] += 1
        cnt_b[:, :-1] += 1
        b /= cnt_b
        b += _disp(rng, (k, k + 1), rough)
        m[0::step, half::step] = a
        m[half::step, 0::step] = b
        rough /= 2.0
        step = half
    if apply_flatland:
        flatland(m, out=m)
    return m


def flatland(h: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """The report's flatland rule: values <= 0 become -sqrt(|h|), positive values stay."""
    res = np.where(h <= 0, -np.sqrt(np.abs(h)), h).astype(h.dtype, copy=False)
    if out is not None:
        out[...] = res
        return out
    return res
