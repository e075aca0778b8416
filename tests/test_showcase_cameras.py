"""The sea, desert, forest and sunset cameras of the demo world see what they are named for:
read from the G-buffer's material ids and the picture at a small size."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.components import Sun
from engine.layouts import GBUFFER_MATERIAL_ID_SCALE, VEGETATION_MATERIAL_ID
from engine.terrain.materials import Material
from game.scene import build_app
from game.showcase_cameras import SUNSET_TIME
from tests.post_helpers import read_tex

SIZE = (96, 54)


def _view(gl_ctx, camera: str, **config):
    app = build_app(gl=gl_ctx, size=SIZE, use_entry_points=False, script=None,
                    config={"camera": camera, **config, "settings": {"sky.day_length": 0}})
    app.graph.aliasing = False  # the G-buffer is read back after the frame
    try:
        app.start()
        app.frame(app.clock.dt)
        material = read_tex(app.runtime.texture("material"))[..., 2]  # b: id / 255
        ids = np.rint(material / 255.0 * GBUFFER_MATERIAL_ID_SCALE).astype(int)[::-1]
        drawn = read_tex(app.runtime.texture("normal"))[..., 3][::-1] > 0.5
        picture = app.runtime.read_output()[..., :3].astype(float)
        app.activate()
        ((_, sun),) = esper.get_component(Sun)
        return ids, drawn, picture, sun.time_of_day
    finally:
        app.close()


@pytest.mark.gl
def test_the_forest_camera_looks_at_trees(gl_ctx):
    ids, drawn, _, _ = _view(gl_ctx, "forest")
    plants = (ids == VEGETATION_MATERIAL_ID) & drawn
    print(f"forest: plants {plants.mean():.2f} of the frame")
    assert plants.mean() > 0.3


@pytest.mark.gl
def test_the_desert_camera_looks_at_sand(gl_ctx):
    ids, drawn, _, _ = _view(gl_ctx, "desert")
    sand = (ids == Material.SAND) & drawn
    print(f"desert: sand {sand.mean():.2f} of the frame")
    assert sand.mean() > 0.3


@pytest.mark.gl
def test_the_sea_camera_looks_out_to_sea(gl_ctx):
    """Below the horizon the sea (drawn over the G-buffer's sky or sea bed) fills the view."""
    ids, drawn, picture, _ = _view(gl_ctx, "sea")
    h = SIZE[1]
    lower = picture[h // 2 + 4:]
    blue = (lower[..., 2] > lower[..., 0] + 20).mean()
    land = ((ids != Material.SEA_BED) & drawn)[h // 2 + 4:].mean()
    print(f"sea: blue {blue:.2f}, land {land:.2f} of the lower half")
    assert blue > 0.6 and land < 0.3


@pytest.mark.gl
def test_the_sunset_camera_sets_its_hour_and_sees_the_sun_low(gl_ctx):
    _, drawn, picture, hour = _view(gl_ctx, "sunset")
    assert hour == SUNSET_TIME
    lum = picture.mean(axis=-1)
    y, x = np.unravel_index(int(np.argmax(lum)), lum.shape)
    print(f"sunset: brightest pixel {lum.max():.0f} at row {y} of {SIZE[1]}")
    sky = np.median(lum[: SIZE[1] // 3])
    assert lum.max() > 1.8 * sky and SIZE[1] * 0.2 < y < SIZE[1] * 0.75  # the sun, low
    assert drawn[SIZE[1] // 2:].mean() > 0.5  # terrain below it
    _, _, _, own = _view(gl_ctx, "sunset", time_of_day=0.4)
    assert own == 0.4  # --time-of-day wins over the camera's hour
