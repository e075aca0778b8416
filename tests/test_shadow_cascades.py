"""Cascade splits, stable texel-snapped tiles and the redraw cache (no GPU)."""

import math

import pytest
from pyglm import glm

from engine.shadow_cascades import CascadeCache, practical_splits, slice_sphere

SUN = glm.normalize(glm.vec3(0.5, 0.6, 0.3))


def update(cache, pos, sun=SUN, fwd=(0.0, -0.2, -1.0), version=0):
    return cache.update(glm.vec3(pos), glm.normalize(glm.vec3(fwd)), 60.0, 16 / 9, 0.5, sun, 3,
                        1024, 2000.0, 0.9, 0.5, version)


def test_practical_splits_between_log_and_linear():
    s = practical_splits(0.5, 2000.0, 3, 0.9)
    assert s[0] == pytest.approx(0.5) and s[-1] == pytest.approx(2000.0)
    assert all(a < b for a, b in zip(s, s[1:], strict=False))
    log, lin = practical_splits(0.5, 2000.0, 3, 1.0), practical_splits(0.5, 2000.0, 3, 0.0)
    assert log[1] < s[1] < lin[1]


def test_slice_sphere_holds_the_slice_corners():
    tx, ty = math.tan(0.5) * 1.7, math.tan(0.5)
    c, r = slice_sphere(10.0, 80.0, tx, ty)
    for z in (10.0, 80.0):
        corner = math.sqrt((z * tx) ** 2 + (z * ty) ** 2)
        assert math.hypot(z - c, corner) <= r + 1e-6


def test_first_frame_draws_all_then_nothing_while_still():
    cache = CascadeCache()
    first = update(cache, (0.0, 50.0, 0.0))
    assert [c.redraw for c in first] == [True, True, True]
    assert [c.redraw for c in update(cache, (0.0, 50.0, 0.0))] == [False] * 3


def test_tiles_are_texel_snapped_and_small_moves_keep_them():
    cache = CascadeCache()
    first = update(cache, (0.0, 50.0, 0.0))
    tile = first[0]
    # the tile's centre in light space is a whole number of texels
    view = glm.lookAt(glm.vec3(0), -SUN, glm.vec3(0, 1, 0))
    ls = view * glm.vec4(tile.centre, 1.0)
    for v in (ls.x, ls.y):
        assert abs(v / tile.texel - round(v / tile.texel)) < 1e-3
    moved = update(cache, (tile.texel * 0.3, 50.0, 0.0))  # a fraction of a texel
    assert not any(c.redraw for c in moved)
    assert moved[0].matrix == tile.matrix


def test_far_moves_redraw_and_sun_turns_redraw_one_tile_per_frame():
    cache = CascadeCache()
    update(cache, (0.0, 50.0, 0.0))
    far = update(cache, (300.0, 50.0, 0.0))  # beyond cascade 0's margin: it must redraw
    assert far[0].redraw
    turned = glm.normalize(glm.vec3(0.5, 0.62, 0.3))  # about 1 degree
    redrawn = [sum(c.redraw for c in update(cache, (300.0, 50.0, 0.0), turned)) for _ in range(4)]
    assert redrawn == [1, 1, 1, 0]


def test_caster_version_change_redraws():
    cache = CascadeCache()
    update(cache, (0.0, 50.0, 0.0))
    assert sum(c.redraw for c in update(cache, (0.0, 50.0, 0.0), version=1)) == 1
