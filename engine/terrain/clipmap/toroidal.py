"""Toroidal level textures: which texels to refresh when a level's window moves.

Each level keeps an N x N texture (N = n + 1, a power of two) holding the samples
of the window [w, w + N) of its own grid (level cells, w = origin / spacing), at
texel (i mod N, j mod N). When the window moves only the newly exposed rows and
columns are fetched and written; everything else stays valid where it is.
`plan_update` returns those pieces already split at the texture's wrap-around.
`ToroidalCache` is the same bookkeeping on a NumPy array, the reference the
tests compare against a full re-upload.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["Upload", "plan_update", "split_wrap", "ToroidalCache"]


@dataclass(frozen=True, slots=True)
class Upload:
    """One rectangle to fetch: grid window (x0, z0, w, h) in level cells and its texel corner."""

    x0: int
    z0: int
    w: int
    h: int
    tx: int
    tz: int

    @property
    def texels(self) -> int:
        """Number of texels written."""
        return self.w * self.h


def _runs(start: int, length: int, size: int) -> list[tuple[int, int, int]]:
    """Split grid interval [start, start + length) into (grid start, texel start, length) runs."""
    out = []
    pos, left = start, length
    while left > 0:
        t = pos % size
        run = min(left, size - t)
        out.append((pos, t, run))
        pos += run
        left -= run
    return out


def split_wrap(x0: int, z0: int, w: int, h: int, size: int) -> list[Upload]:
    """A grid rectangle as up to four uploads that do not cross the texture's edges."""
    return [Upload(gx, gz, rw, rh, tx, tz)
            for gz, tz, rh in _runs(z0, h, size) for gx, tx, rw in _runs(x0, w, size)]


def plan_update(old: tuple[int, int] | None, new: tuple[int, int], size: int) -> list[Upload]:
    """Uploads that turn a texture holding window `old` into one holding window `new`.

    Windows are corners in level cells; `old=None` (or a jump of a whole window)
    means a full upload. Rows newly exposed along z span the full new width; the
    columns newly exposed along x then skip those rows.
    """
    nx, nz = new
    if old is None or abs(nx - old[0]) >= size or abs(nz - old[1]) >= size:
        return split_wrap(nx, nz, size, size, size)
    ox, oz = old
    out: list[Upload] = []
    dz, dx = nz - oz, nx - ox
    # rows along z: the part of [nz, nz+size) outside [oz, oz+size)
    rows = (oz + size, dz) if dz > 0 else (nz, -dz)
    if rows[1] > 0:
        out += split_wrap(nx, rows[0], size, rows[1], size)
    keep_z0 = max(nz, oz)
    keep_h = size - abs(dz)
    cols = (ox + size, dx) if dx > 0 else (nx, -dx)
    if cols[1] > 0 and keep_h > 0:
        out += split_wrap(cols[0], keep_z0, cols[1], keep_h, size)
    return out


Fetch = Callable[[int, int, int, int], np.ndarray]


class ToroidalCache:
    """A CPU mirror of one level texture: `move()` applies `plan_update` with `fetch`."""

    def __init__(self, size: int, fetch: Fetch, channels: int = 1) -> None:
        self.size = size
        self.fetch = fetch  # fetch(x0, z0, w, h) -> (h, w[, c]) samples of that grid window
        self.data = np.zeros((size, size, channels), np.float32)
        self.window: tuple[int, int] | None = None
        self.texels_written = 0

    def move(self, window: tuple[int, int]) -> list[Upload]:
        """Bring the texture to `window`, writing only the planned rectangles."""
        plan = plan_update(self.window, window, self.size)
        for u in plan:
            block = np.asarray(self.fetch(u.x0, u.z0, u.w, u.h), np.float32)
            self.data[u.tz:u.tz + u.h, u.tx:u.tx + u.w] = block.reshape(u.h, u.w, -1)
            self.texels_written += u.texels
        self.window = tuple(window)  # type: ignore[assignment]
        return plan

    def full(self, window: tuple[int, int]) -> np.ndarray:
        """What a full re-upload of `window` would hold (the reference)."""
        ref = np.zeros_like(self.data)
        for u in split_wrap(window[0], window[1], self.size, self.size, self.size):
            block = np.asarray(self.fetch(u.x0, u.z0, u.w, u.h), np.float32)
            ref[u.tz:u.tz + u.h, u.tx:u.tx + u.w] = block.reshape(u.h, u.w, -1)
        return ref
