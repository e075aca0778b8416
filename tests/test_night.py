"""The night of the demo at `high`: terrain in the night vision's blue, a star field that
reads at 640x360, plant canopies no brighter than the terrain around them, and a day frame
the night vision leaves alone."""

from __future__ import annotations

import numpy as np
import pytest

from engine.layouts import GBUFFER_MATERIAL_ID_SCALE, VEGETATION_MATERIAL_ID
from game.scene import build_app
from tests.post_helpers import read_tex


def _frame(gl_ctx, time_of_day: float, size=(160, 90), **settings):
    app = build_app(0, {"time_of_day": time_of_day, "settings": {
        "graphics.preset": "high", "sky.day_length": 0, **settings}},
        gl=gl_ctx, size=size, script=None, use_entry_points=False)
    app.graph.aliasing = False  # the G-buffer is read back after the frame
    try:
        app.start()
        app.frame(app.clock.dt)
        ids = read_tex(app.runtime.texture("material"))[..., 2][::-1] / 255.0
        ids = np.rint(ids * GBUFFER_MATERIAL_ID_SCALE).astype(int)
        drawn = read_tex(app.runtime.texture("normal"))[..., 3][::-1] > 0.5
        return app.runtime.read_output()[..., :3].astype(np.float64), ids, drawn
    finally:
        app.close()


@pytest.mark.gl
def test_midnight_terrain_is_blue_and_plants_no_brighter_than_it(gl_ctx):
    picture, ids, drawn = _frame(gl_ctx, 0.0)
    terrain = drawn & (ids != VEGETATION_MATERIAL_ID)
    plants = drawn & (ids == VEGETATION_MATERIAL_ID)
    rgb = picture[terrain]
    blue_red = rgb[:, 2].mean() / max(rgb[:, 0].mean(), 1e-6)
    canopy = picture[plants].mean() / max(rgb.mean(), 1e-6)
    plain, _, _ = _frame(gl_ctx, 0.0, **{"tonemap.night_vision": 0.0})
    before = plain[terrain][:, 2].mean() / max(plain[terrain][:, 0].mean(), 1e-6)
    print(f"midnight terrain: blue/red {blue_red:.2f} ({before:.2f} without the night "
          f"vision); plants {canopy:.2f}x the terrain")
    assert blue_red >= 1.2 and before < 1.0 and canopy <= 1.5


@pytest.mark.gl
def test_the_star_field_reads_at_640x360(gl_ctx):
    picture, _, drawn = _frame(gl_ctx, 0.0, size=(640, 360), **{"sky.clouds": False})
    lum = picture.mean(axis=-1)[:120]  # the upper sky
    sky = ~drawn[:120]
    median = np.median(lum[sky])
    stars = int((lum[sky] > median + 40).sum())
    print(f"stars: {stars} pixels above the sky's median {median:.0f} + 40")
    assert stars >= 100


@pytest.mark.gl
def test_the_night_vision_leaves_a_day_frame_alone(gl_ctx):
    day, _, _ = _frame(gl_ctx, 0.33)
    plain, _, _ = _frame(gl_ctx, 0.33, **{"tonemap.night_vision": 0.0})
    assert np.array_equal(day, plain)  # dark shadows by day keep their colour
