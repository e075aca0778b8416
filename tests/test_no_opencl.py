"""Without an OpenCL device that compiles kernels: the demo runs with still water on the
river and says why once; the SPH commands stop with one error line."""

import esper
import numpy as np
import pytest

import engine.gpu.cl
import game.scene
from engine.errors import DeviceUnavailable
from game.cli import main
from game.scene import build_app
from systems.sph import FluidState

WHY = "no OpenCL device can compile kernels: pthread-AMD EPYC (error: unknown target CPU 'generic')"


def _no_device(prefer="gpu"):
    raise DeviceUnavailable(WHY)


@pytest.mark.gl
def test_the_demo_runs_without_sph_water_and_says_why_once(gl_ctx, monkeypatch, capsys):
    monkeypatch.setattr(game.scene, "create_cl_context", _no_device)
    app = build_app(gl=gl_ctx, size=(48, 27), script="idle", use_entry_points=False,
                    config={"camera": "river", "river_water": True,
                            "settings": {"sph.enabled": "true"}})
    try:
        app.start()
        app.frame(1 / 60)
        app.activate()
        assert not esper.get_component(FluidState)
        assert not any(s.name.startswith("sph") for s in app.systems)
        ldr = app.runtime.read_output()[..., :3]
        assert np.ptp(ldr.astype(np.int32)) > 30  # a picture, not a cleared target
    finally:
        app.close()
    err = capsys.readouterr().err
    assert err.count("terra: warning: no SPH water on the river: " + WHY) == 1


@pytest.mark.parametrize("argv", [["sph", "scene", "lobovsky", "--resolution", "8"],
                                  ["sph", "bench", "--particles", "512"]])
def test_sph_commands_without_a_device_are_one_error_line(monkeypatch, capsys, argv):
    monkeypatch.setattr(engine.gpu.cl, "create_cl_context", _no_device)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"terra sph {argv[1]}: error: {WHY}"]
