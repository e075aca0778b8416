"""FXAA on the tone-mapped image: a staircase edge comes closer to the true coverage,
flat and gently varying areas stay as they were, and `aa.method=none` removes the pass."""

from __future__ import annotations

import numpy as np
import pytest

from engine.app import App
from engine.gpu.handles import LDR
from engine.gpu.resources import Stage, Target
from systems.antialias import antialias
from tests.post_helpers import read_tex

W, H = 96, 64


def _ldr_source(image: dict):
    """A feature creating `ldr` from image["ldr"] (float (h, w, 3) in 0..1, GL row order)."""
    def feature(app):
        def draw(ctx):
            rgb = np.clip(np.asarray(image["ldr"], np.float64), 0.0, 1.0)
            rgba = np.concatenate([rgb, np.ones(rgb.shape[:2] + (1,))], axis=-1)
            ctx.target(LDR.name).write(np.rint(rgba * 255).astype(np.uint8).tobytes())

        app.graph.add_pass("test.ldr", draw, stage=Stage.TONEMAP,
                           writes=(Target(LDR.name, "rgba8", clear=None),))
    return feature


def _run(gl_ctx, ldr: np.ndarray, **settings) -> np.ndarray:
    app = App(gl=gl_ctx, output_size=(W, H))
    app.use(_ldr_source({"ldr": ldr}), antialias)
    for k, v in settings.items():
        app.settings.set(k, v)
    app.start()
    try:
        app.execute_graph()
        return read_tex(app.runtime.texture(app.compiled.output))[..., :3] / 255.0
    finally:
        app.close()


def _half_plane(slope: float, offset: float, samples: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(aliased, coverage) of y < slope * x + offset: one sample at each pixel's centre, and
    the fraction of `samples`^2 sub-samples inside."""
    y, x = np.mgrid[0:H, 0:W].astype(np.float64)
    aliased = (y + 0.5 < slope * (x + 0.5) + offset).astype(np.float64)
    k = (np.arange(samples) + 0.5) / samples
    cover = np.zeros((H, W))
    for sy in k:
        for sx in k:
            cover += y + sy < slope * (x + sx) + offset
    return aliased, cover / samples**2


@pytest.mark.gl
@pytest.mark.parametrize("slope", [0.25, 0.6, 3.0], ids=["shallow", "diagonal", "steep"])
def test_fxaa_brings_a_staircase_closer_to_its_coverage(gl_ctx, slope):
    aliased, cover = _half_plane(slope, 8.0 - 10.0 * slope if slope > 1 else 12.0)
    ldr = np.repeat(aliased[..., None], 3, axis=-1)
    out = _run(gl_ctx, ldr)[..., 0]
    edge = (cover > 0.02) & (cover < 0.98)  # the pixels the edge crosses
    before = np.abs(aliased - cover)[edge].mean()
    after = np.abs(out - cover)[edge].mean()
    print(f"slope {slope}: error on the edge {before:.3f} aliased, {after:.3f} with FXAA")
    assert after < 0.65 * before  # measured: 0.62, 0.49, 0.55 of the aliased error
    far = ~(np.abs(np.gradient(cover)[0]) + np.abs(np.gradient(cover)[1]) > 0)
    far &= ~np.pad(edge, 2)[2:-2, 2:-2]
    assert np.array_equal(out[far], aliased[far])  # away from the edge: untouched


@pytest.mark.gl
def test_fxaa_leaves_low_contrast_alone_and_none_removes_the_pass(gl_ctx):
    y, x = np.mgrid[0:H, 0:W] / 64.0
    soft = 0.4 + 0.05 * np.sin(6.0 * x) * np.cos(5.0 * y)  # texture under the threshold
    ldr = np.repeat(soft[..., None], 3, axis=-1)
    expected = np.rint(ldr * 255) / 255
    assert np.abs(_run(gl_ctx, ldr) - expected).max() < 0.5 / 255
    app = App(gl=None, output_size=(W, H))
    app.use(_ldr_source({"ldr": ldr}), antialias)
    assert "aa.fxaa" in [p.name for p in app.graph.compile((W, H)).passes]
    app.settings.set("aa.method", "none")
    assert "aa.fxaa" not in [p.name for p in app.graph.compile((W, H)).passes]


def test_the_hud_and_menu_are_drawn_after_the_anti_aliasing():
    from game.scene import build_app

    app = build_app(size=(64, 36), use_entry_points=False)
    order = [p.name for p in app.compile_graph().passes]
    live = app.graph.passes
    ui = [p.name for p in live if p.stage == Stage.UI]
    assert order.index("aa.fxaa") > order.index("tonemap")
    assert all(order.index("aa.fxaa") < order.index(n) for n in ui if n in order)
