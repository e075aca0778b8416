"""The demo's river: SPH water from the emitter on the reach in view, after warm-up."""

import esper
import numpy as np
import pytest

from engine.sph.setup import HeightField
from game.scene import build_app
from systems.sph import FluidState, WaterEmitter
from tests.water_scenes import read_texture

pytestmark = [pytest.mark.gl, pytest.mark.slow]


def river_frame(gl, sph: bool):
    app = build_app(gl=gl, size=(96, 54), script="idle", use_entry_points=False,
                    config={"camera": "river", "river_water": True,
                            "settings": {"sph.enabled": str(sph).lower()}})
    try:
        app.start()
        app.frame(1 / 60)
        app.activate()
        ldr = app.runtime.read_output()[..., :3].astype(np.float32)
        fluid = esper.get_component(FluidState)
        out = {"ldr": ldr, "fluid": fluid[0][1] if fluid else None,
               "emitters": len(esper.get_component(WaterEmitter))}
        if fluid:
            out["pos"], out["vel"] = fluid[0][1].solver.read()
            out["fluid_px"] = read_texture(app.runtime.texture("fluid_normal"))[..., 3] > 0
            out["terrain"] = app.resources[HeightField]
    finally:
        app.close()
    return out


def test_river_camera_shows_flowing_sph_water_after_warm_up(gl_ctx):
    on = river_frame(gl_ctx, True)
    off = river_frame(gl_ctx, False)
    assert on["emitters"] == 1 and off["emitters"] == 0 and off["fluid"] is None
    pos, vel = on["pos"], on["vel"]
    alive = pos[:, 3] >= 0
    print("alive particles", alive.sum(), "of", len(pos), "mean speed",
          float(np.linalg.norm(vel[alive, :3], axis=1).mean()))
    assert alive.sum() > 0.3 * len(pos)  # warm-up filled the reach
    assert np.linalg.norm(vel[alive, :3], axis=1).mean() > 0.3  # and it flows
    ground = on["terrain"].sample(pos[alive, 0], pos[alive, 2])
    assert (pos[alive, 1] > ground - 0.5).mean() > 0.99  # on the terrain, not through it
    px = on["fluid_px"]
    diff = np.abs(on["ldr"] - off["ldr"]).sum(-1)
    print("fluid texels", int(px.sum()), "texels changed", int((diff > 10).sum()))
    assert px.sum() > 30
    assert (diff > 10).sum() > 30
