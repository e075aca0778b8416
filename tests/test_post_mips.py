"""`ctx.build_mips`: a pass draws level 0 of a mip-chained target, the levels below follow."""

from __future__ import annotations

import numpy as np
import pytest

from engine.app import App
from engine.gpu.resources import Stage, Target

pytestmark = pytest.mark.gl


def test_a_pass_draws_level_0_and_builds_the_chain(gl_ctx):
    levels: dict[int, np.ndarray] = {}
    level0 = np.zeros((16, 32, 4), np.float32)
    level0[:, :16, 0] = 1.0  # left half 1, right half 0: every level averages to 0.5
    level0[..., 3] = 1.0

    def draw(ctx):
        tex = ctx.target("chain")
        assert ctx.fbo is not None  # level 0 is attached like any target
        tex.write(level0.tobytes())
        ctx.build_mips("chain")

    def read(ctx):
        tex = ctx.texture("chain")
        for lvl in range(6):
            w, h = max(1, 32 >> lvl), max(1, 16 >> lvl)
            levels[lvl] = np.frombuffer(tex.read(level=lvl), np.float32).reshape(h, w, 4)

    app = App(gl=gl_ctx, output_size=(32, 16))
    app.graph.output = "chain"
    app.graph.add_pass("make", draw, stage=Stage.LIGHTING,
                       writes=(Target("chain", "rgba32f", clear=None, mips=6),))
    app.graph.add_pass("read", read, stage=Stage.HDR_POST, reads=("chain",), side_effect=True)
    try:
        app.start()
        app.execute_graph()
    finally:
        app.close()
    assert levels[1].shape == (8, 16, 4)
    np.testing.assert_allclose(levels[1][:, :8, 0], 1.0)
    np.testing.assert_allclose(levels[1][:, 8:, 0], 0.0)
    assert levels[5].shape == (1, 1, 4) and abs(levels[5][0, 0, 0] - 0.5) < 1e-6
