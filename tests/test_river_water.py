"""The demo's river: SPH water from the emitter on the reach in view, after warm-up."""

import esper
import numpy as np
import pytest

from engine.sph.setup import HeightField
from game.scene import build_app
from systems.sph import FluidState, WaterEmitter
from tests.water_scenes import read_texture

pytestmark = [pytest.mark.gl, pytest.mark.slow, pytest.mark.opencl]


def river_frame(gl, sph: bool, solver: str = "wcsph"):
    app = build_app(gl=gl, size=(96, 54), script="idle", use_entry_points=False,
                    config={"camera": "river", "river_water": True,
                            "settings": {"sph.enabled": str(sph).lower(), "sph.solver": solver}})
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


@pytest.mark.parametrize("solver", ("wcsph", "dfsph"))
def test_river_camera_shows_flowing_sph_water_after_warm_up(gl_ctx, solver):
    on = river_frame(gl_ctx, True, solver)
    assert on["fluid"].params.solver == solver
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


def test_the_water_follows_the_camera_to_another_reach():
    from engine.components import Camera
    from game.cameras import NamedCameras
    from game.river_water import FollowRiver

    app = build_app(gl=None, script="idle", use_entry_points=False,
                    config={"camera": "spring", "river_water": True})
    try:
        app.start()
        app.activate()
        follow = next(s for s in app.order if isinstance(s, FollowRiver))
        first = esper.get_component(WaterEmitter)[0][1].position
        start_span = follow.span
        app.run_ticks(60)
        assert follow.moves == 0  # the camera still looks at the spring
        app.resources[NamedCameras].get("lake").apply(esper.get_component(Camera)[0][1])
        app.run_ticks(240)  # at least DemoWater.min_stay after the start
        app.activate()
        assert follow.moves == 1 and follow.span[0] > start_span[1]
        moved = esper.get_component(WaterEmitter)[0][1].position
        assert np.hypot(moved[0] - first[0], moved[2] - first[2]) > 50.0
        pos, _ = esper.get_component(FluidState)[0][1].solver.read()
        alive = pos[:, 3] >= 0
        assert alive.sum() > 200  # re-warmed on the new reach
        dom = esper.get_component(FluidState)[0][1].domain
        assert (pos[alive, 0] >= dom.lo[0]).all() and (pos[alive, 0] <= dom.hi[0]).all()
    finally:
        app.close()
