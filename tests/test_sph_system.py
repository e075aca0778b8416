"""The ECS side: SphStep in an App, its replay state hash, and the GL hand-off."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.app import App
from engine.gpu.cl import ClDevice
from engine.sph.handoff import has_gl_sharing
from engine.sph.params import SphParams
from engine.sph.scenes import lattice
from engine.sph.setup import Box, HeightField
from systems.sph import FluidState, SphHandoff, SphStep, WaterEmitter

pytestmark = pytest.mark.opencl

BOX = Box((-0.1, 0.0, -0.1), (0.1, 0.2, 0.1))


def _app(cl_device, seed: int = 0, gl=None, solver: str = "wcsph") -> App:
    app = App(seed=seed, gl=gl)
    app.resources[ClDevice] = cl_device
    app.resources[HeightField] = HeightField(
        np.full((3, 3), 0.01, np.float32), (-0.1, -0.1), 0.1)
    jitter = app.rng("sph").normal(0.0, 1e-3, (216, 3)).astype(np.float32)
    esper.create_entity(FluidState(domain=BOX, params=SphParams(dx=0.01, solver=solver), walls=BOX,
                                   positions=lattice((-0.03, 0.02, -0.03), (6, 6, 6), 0.01)
                                   + jitter))
    esper.create_entity(WaterEmitter(position=(0.0, 0.15, 0.0), speed=1.0, rate=200.0,
                                     lifetime=1.0, side=2))
    app.add_system(SphStep())
    app.add_system(SphHandoff())
    return app


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_sph_step_advances_and_hashes_deterministically(cl_device, solver):
    """Two apps with one seed hash alike tick by tick; the hash changes as water moves."""
    a = _app(cl_device, solver=solver)
    a.run_ticks(2)
    ha = a.state_hashes()["sph"]
    fluid_a = esper.get_component(FluidState)[0][1]
    pos_a, _ = fluid_a.solver.read()
    a.close()
    b = _app(cl_device, solver=solver)
    b.run_ticks(1)
    h1 = b.state_hashes()["sph"]
    b.run_ticks(1)
    assert b.state_hashes()["sph"] == ha != h1
    fluid_b = esper.get_component(FluidState)[0][1]
    assert fluid_b.solver.n == 216 + 200  # fluid block + one emitter's slots
    assert np.count_nonzero(pos_a[:, 3] >= 0) > 216  # the emitter has started
    b.close()


@pytest.mark.gl
def test_positions_reach_the_gl_buffer(cl_device, gl_ctx):
    """After a frame the GL buffer holds exactly the solver's positions (host-copy path)."""
    app = _app(cl_device, gl=None)
    app.run_ticks(1)
    app.gl = gl_ctx  # render-phase systems only: no frame graph needed for this check
    handoff = app.system("sph_handoff")
    handoff.run(app, 1 / 60)
    fluid = esper.get_component(FluidState)[0][1]
    pos, _ = fluid.solver.read()
    got = np.frombuffer(fluid.gl_buffer.read(), np.float32).reshape(-1, 4)
    assert np.array_equal(got, pos)
    if not has_gl_sharing(cl_device.device):  # PoCL: the host copy is what ran
        assert fluid.handoff.mode == "host"
    app.gl = None
    app.close()


def test_replay_verifies_the_water_and_names_a_divergence(cl_device):
    """A recording of the water replays hash for hash; a different start is caught."""
    from engine.input import ScriptedInput
    from engine.replay import record, verify

    app = _app(cl_device)
    rec = record(app, ScriptedInput(lambda tick: []), ticks=2)
    app.close()
    assert all("sph" in h for h in rec.hashes.values())
    div, checks = verify(rec, lambda r: _app(cl_device))
    assert div is None and checks == 2

    def other_seed(r):  # another seed jitters the block differently: caught at the first tick
        return _app(cl_device, seed=1)

    div, _ = verify(rec, other_seed)
    assert div is not None and div.component == "sph" and div.tick == 0
