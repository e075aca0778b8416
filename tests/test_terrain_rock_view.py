"""Rock where the terrain is steep, seen as the renderer draws it: in the `overview` camera,
the G-buffer's material ids of the pixels by the slope of the ground under them."""

from __future__ import annotations

import numpy as np
import pytest

from engine.frame_data import FrameData
from engine.layouts import GBUFFER_MATERIAL_ID_SCALE
from engine.terrain import Material, default_recipe, generate_world
from engine.terrain.interp import bilinear_points
from game.scene import build_app
from tests.post_helpers import read_tex
from tests.test_post_effects import world_positions


@pytest.mark.gl
def test_overview_shows_rock_on_steep_ground_and_not_on_flat(gl_ctx):
    app = build_app(0, {"camera": "overview", "settings": {"graphics.preset": "high"}},
                    gl=gl_ctx, size=(320, 180), script=None, use_entry_points=False)
    app.graph.aliasing = False  # the G-buffer is read back after the frame
    try:
        app.start()
        app.frame(app.clock.dt)
        ids = read_tex(app.runtime.texture("material"))[..., 2] / 255.0
        ids = np.rint(ids * GBUFFER_MATERIAL_ID_SCALE).astype(int)
        drawn = read_tex(app.runtime.texture("normal"))[..., 3] > 0.5
        depth = read_tex(app.runtime.texture("depth"))[..., 0]
        frame = app.resources[FrameData]
    finally:
        app.close()
    recipe = default_recipe(1025, 0)
    recipe.spacing = 2.0  # the demo's (game.scene.DEFAULT_CONFIG)
    world = generate_world(recipe)
    gz, gx = np.gradient(world.height.astype(np.float64), recipe.spacing)
    slope = np.degrees(np.arctan(np.hypot(gx, gz)))
    p = world_positions(depth, frame)
    # the slope under each pixel, interpolated between the four vertices around it
    u = np.clip(p[..., 2] / recipe.spacing, 0, recipe.size - 1.001)
    v = np.clip(p[..., 0] / recipe.spacing, 0, recipe.size - 1.001)
    terrain = drawn & (depth < 1.0) & np.isin(ids, [int(m) for m in Material if m != Material.SEA_BED])
    s = bilinear_points(slope, u, v, "clamp")
    rock = np.isin(ids, [Material.LIGHT_ROCK, Material.DARK_ROCK])
    flat, steep = terrain & (s < 15), terrain & (s > 40)
    print(f"overview: {flat.sum()} pixels under 15 deg, rock {rock[flat].mean():.1%}; "
          f"{steep.sum()} over 40 deg, rock {rock[steep].mean():.1%}")
    assert flat.sum() > 500 and steep.sum() > 200
    assert rock[flat].mean() < 0.05 and rock[steep].mean() > 0.6
