"""Temporal anti-aliasing (`aa.method=taa`): the projection's sub-pixel jitter, and the
shimmer of tree silhouettes on a slow flight through the `forest` camera, against FXAA and
no anti-aliasing."""

from __future__ import annotations

import esper
import numpy as np
import pytest
from pyglm import glm

from engine.components import Camera
from engine.frame_data import JITTER_PHASES, FrameData, halton
from engine.layouts import GBUFFER_MATERIAL_ID_SCALE, VEGETATION_MATERIAL_ID
from game.scene import build_app
from tests.post_helpers import read_tex


def test_the_halton_offsets_are_the_known_ones():
    assert [halton(k, 2) for k in (1, 2, 3, 4)] == [0.5, 0.25, 0.75, 0.125]
    assert halton(1, 3) == pytest.approx(1 / 3) and halton(2, 3) == pytest.approx(2 / 3)


def _flight(gl_ctx, method: str, frames: int, size=(200, 112)):
    """Luma of each frame and the tree silhouettes (plants against anything else) seen."""
    app = build_app(0, {"camera": "forest", "settings": {
        "graphics.preset": "high", "aa.method": method, "sky.day_length": 0}},
        gl=gl_ctx, size=size, script=None, use_entry_points=False)
    app.graph.aliasing = False  # the G-buffer is read back after each frame
    lum, edges, jitters = [], np.zeros(size[::-1], bool), []
    try:
        app.start()
        app.activate()
        cam = esper.get_component(Camera)[0][1]
        p0, yaw0 = np.array(cam.position, float), cam.yaw
        ahead = np.array(cam.forward())
        ahead[1] = 0.0
        ahead /= np.linalg.norm(ahead)
        for t in range(frames):  # 8 cm and 0.09 degrees a frame: slow enough to shimmer
            app.activate()
            cam.position = tuple(p0 + ahead * 0.08 * t)
            cam.yaw = yaw0 + 0.0015 * t
            app.frame(app.clock.dt)
            frame = app.resources[FrameData]
            jitters.append((frame.jitter, frame.steady_view_proj, frame.view_proj))
            pic = app.runtime.read_output()[..., :3].astype(np.float64)
            lum.append(pic @ np.array([0.299, 0.587, 0.114]))
            ids = read_tex(app.runtime.texture("material"))[..., 2][::-1] / 255.0
            plant = np.rint(ids * GBUFFER_MATERIAL_ID_SCALE).astype(int) == VEGETATION_MATERIAL_ID
            edges[1:] |= plant[1:] != plant[:-1]
            edges[:, 1:] |= plant[:, 1:] != plant[:, :-1]
    finally:
        app.close()
    return np.array(lum), edges, jitters


@pytest.mark.gl
def test_taa_jitters_the_projection_and_keeps_the_steady_one(gl_ctx):
    _, _, jitters = _flight(gl_ctx, "taa", JITTER_PHASES + 1, size=(64, 36))
    offsets = [j for j, _, _ in jitters]
    assert len(set(offsets[:JITTER_PHASES])) == JITTER_PHASES  # eight different offsets
    assert offsets[JITTER_PHASES] == offsets[0]  # then the cycle again
    assert all(abs(x) < 0.5 and abs(y) < 0.5 for x, y in offsets)
    steady, jittered = jitters[0][1], jitters[0][2]
    assert steady is not None and steady != jittered
    _, _, plain = _flight(gl_ctx, "fxaa", 1, size=(64, 36))
    assert plain[0][0] == (0.0, 0.0) and plain[0][1] is None
    assert isinstance(plain[0][2], glm.mat4)


@pytest.mark.gl
@pytest.mark.slow
def test_taa_steadies_the_shimmer_of_tree_silhouettes(gl_ctx):
    energy = {}
    for method in ("none", "fxaa", "taa"):
        lum, edges, _ = _flight(gl_ctx, method, 18)
        lum = lum[4:]  # after the history has filled
        # the second difference in time: what a steady motion leaves out, flicker keeps
        d2 = lum[2:] - 2.0 * lum[1:-1] + lum[:-2]
        energy[method] = float((d2[:, edges] ** 2).mean())
    ratio = {m: energy[m] / energy["none"] for m in energy}
    print("flicker energy over tree silhouettes:", {m: round(v, 1) for m, v in energy.items()},
          "against none:", {m: round(v, 3) for m, v in ratio.items()})
    assert ratio["taa"] <= 0.5 and ratio["fxaa"] < 1.0
