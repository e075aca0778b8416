"""Toroidal level textures: incremental uploads equal a full re-upload; only new rows move."""

from __future__ import annotations

import numpy as np
import pytest

from engine.terrain.clipmap import (
    ArrayHeightSource,
    ClipmapConfig,
    ToroidalCache,
    place_levels,
    plan_update,
    split_wrap,
)


def _source(size: int = 97) -> ArrayHeightSource:
    z, x = np.mgrid[0:size, 0:size].astype(np.float32)
    return ArrayHeightSource(40 * np.sin(x / 3.1) * np.cos(z / 4.3) + x * 0.01 + z * 0.37)


def _fetcher(src: ArrayHeightSource, level: int):
    step = 1 << level

    def fetch(x0: int, z0: int, w: int, h: int) -> np.ndarray:
        hgt, nrm, mat = src.sample(x0 * step, z0 * step, w, h, step)
        return np.concatenate([hgt[..., None], nrm, mat[..., None].astype(np.float32)], -1)

    return fetch


def test_random_camera_walks_match_a_full_reupload() -> None:
    cfg = ClipmapConfig(31, 4)
    src = _source()
    caches = [ToroidalCache(cfg.texture_size, _fetcher(src, lvl), channels=5)
              for lvl in range(cfg.levels)]
    rng = np.random.default_rng(5)
    cam = np.array([10.0, 20.0])
    for step in range(300):
        if step % 50 == 49:
            cam = cam + rng.uniform(-400, 400, 2)  # a teleport: full uploads
        else:
            cam = cam + rng.normal(0, 3.0, 2)
        place = place_levels(cfg, tuple(cam))
        for lvl, cache in enumerate(caches):
            window = tuple(int(v) >> lvl for v in place.origins[lvl])
            cache.move(window)
            if step % 10 == 0 or step > 290:
                assert np.array_equal(cache.data, cache.full(window)), (step, lvl)


def test_a_one_row_step_uploads_one_row_only() -> None:
    size = 32
    assert sum(u.texels for u in plan_update((5, 5), (5, 6), size)) == size
    assert sum(u.texels for u in plan_update((5, 5), (4, 5), size)) == size
    assert sum(u.texels for u in plan_update((5, 5), (6, 7), size)) == 2 * size + size - 2
    assert plan_update((5, 5), (5, 5), size) == []
    assert sum(u.texels for u in plan_update(None, (5, 5), size)) == size * size
    assert sum(u.texels for u in plan_update((0, 0), (40, 0), size)) == size * size


@pytest.mark.parametrize("rect", [(0, 0, 32, 32), (-5, 30, 32, 7), (31, -1, 3, 2), (64, 64, 1, 1)])
def test_wrapped_pieces_tile_the_texture_without_overlap(rect) -> None:
    size = 32
    hits = np.zeros((size, size), int)
    for u in split_wrap(*rect, size):
        assert 0 <= u.tx and u.tx + u.w <= size and 0 <= u.tz and u.tz + u.h <= size
        assert u.tx == u.x0 % size and u.tz == u.z0 % size
        hits[u.tz:u.tz + u.h, u.tx:u.tx + u.w] += 1
    assert hits.max() == 1 and hits.sum() == rect[2] * rect[3]
