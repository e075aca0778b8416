"""Triplanar mapping of the clipmap terrain: a steep slope keeps the texel density of flat
ground (the report's top projection stretches it), measured in the texel-density debug view
(the G-buffer albedo's red: the density along the most stretched direction / 4, green: the
normal's y / 2 + 1/2)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.layouts import GBUFFER_MATERIAL_ID_SCALE, VEGETATION_MATERIAL_ID
from engine.terrain import default_recipe, generate_world
from game.scene import build_app
from systems.clipmap import set_debug_view
from tests.post_helpers import read_tex


def _cliff_view() -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """An eye 40 m in front of the demo world's steepest slope, and the point it looks at."""
    recipe = default_recipe(1025, 0)
    recipe.spacing = 2.0  # the demo's
    h = generate_world(recipe).height.astype(np.float64)
    gz, gx = np.gradient(h, recipe.spacing)
    steep = np.hypot(gx, gz)
    steep[:20], steep[-20:], steep[:, :20], steep[:, -20:] = 0, 0, 0, 0
    i, j = np.unravel_index(int(np.argmax(steep)), steep.shape)
    down = -np.array([gx[i, j], gz[i, j]]) / steep[i, j]  # the way the slope faces
    x, z = j * recipe.spacing, i * recipe.spacing
    eye = (x + 40.0 * down[0], float(h[i, j]) + 6.0, z + 40.0 * down[1])
    return eye, (x, float(h[i, j]), z)


def _read(app) -> tuple[np.ndarray, np.ndarray]:
    """The debug view's density and normal y of the terrain's pixels (plants left out)."""
    albedo = read_tex(app.runtime.texture("albedo")).astype(np.float64) / 255.0
    ids = read_tex(app.runtime.texture("material"))[..., 2] / 255.0
    drawn = read_tex(app.runtime.texture("normal"))[..., 3] > 0.5
    plants = np.rint(ids * GBUFFER_MATERIAL_ID_SCALE).astype(int) == VEGETATION_MATERIAL_ID
    terrain = drawn & ~plants
    return albedo[..., 0][terrain] * 4.0, albedo[..., 1][terrain] * 2.0 - 1.0


def _density(gl_ctx, mapping: str, switch_to: str | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    eye, target = _cliff_view()
    app = build_app(0, {"camera_pos": eye, "camera_look_at": target,
                        "settings": {"terrain.mapping": mapping}},
                    gl=gl_ctx, size=(240, 135), script=None, use_entry_points=False)
    app.graph.aliasing = False  # the G-buffer is read back after the frame
    try:
        app.start()
        set_debug_view(app, "texel-density")
        app.frame(app.clock.dt)
        if switch_to is not None:  # the mapping is compiled in: the program is rebuilt
            app.settings.set("terrain.mapping", switch_to)
            app.frame(app.clock.dt)
        return _read(app)
    finally:
        app.close()


@pytest.mark.gl
def test_a_steep_slope_keeps_the_texel_density_of_flat_ground(gl_ctx):
    figures = {}
    for mapping in ("planar", "triplanar"):
        density, ny = _density(gl_ctx, mapping)
        flat, steep = density[ny > 0.95], density[ny < 0.5]  # under 18, over 60 degrees
        figures[mapping] = (float(np.median(flat)), float(np.median(steep)), steep.size)
    print("texel density, median (flat ground, slopes over 60 degrees, their pixels):", figures)
    flat, steep, n = figures["triplanar"]
    assert n > 100 and 1 / 1.5 <= steep / flat <= 1.5
    p_flat, p_steep, _ = figures["planar"]
    assert p_steep / p_flat < 0.55  # the report's projection: a cliff's texture streaks


@pytest.mark.gl
def test_switching_the_mapping_while_running_rebuilds_the_program(gl_ctx):
    density, ny = _density(gl_ctx, "planar", switch_to="triplanar")
    switched = float(np.median(density[ny < 0.5]))
    density, ny = _density(gl_ctx, "triplanar", switch_to="planar")
    back = float(np.median(density[ny < 0.5]))
    assert switched > 0.7 and back < 0.4, (switched, back)
