"""Each effect of `high` shows where it should, in its showcase camera, and leaves the rest
alone: AO darkens the forest's creases and tree bases but not open sand, bloom catches the
setting sun and nothing in a frame without bright light, god rays fall as shafts (not a
veil) around the setting sun, and are still there with the sun 2 degrees up."""

from __future__ import annotations

import numpy as np
import pytest

from engine.frame_data import FrameData
from game.scene import build_app
from systems.god_rays import sun_screen

SIZE = (160, 90)
SUN_2_DEG = 0.75 - 2.0 / 360.0  # the time of day with the sun 2 degrees above the horizon


def _frame(gl_ctx, camera: str, settings: dict, **config):
    app = build_app(0, {"camera": camera, **config, "settings": {
        "graphics.preset": "high", "sky.day_length": 0, "aa.method": "none", **settings}},
        gl=gl_ctx, size=SIZE, script=None, use_entry_points=False)
    try:
        app.start()
        app.frame(app.clock.dt)
        sun = sun_screen(app.resources[FrameData])
        return app.runtime.read_output()[..., :3].astype(np.float64), sun
    finally:
        app.close()


def _effect(gl_ctx, camera: str, key: str, **config):
    on, sun = _frame(gl_ctx, camera, {}, **config)
    off, _ = _frame(gl_ctx, camera, {key: False}, **config)
    return on, off, sun


@pytest.mark.gl
def test_ao_darkens_the_forest_and_leaves_open_sand_alone(gl_ctx):
    on, off, _ = _effect(gl_ctx, "forest", "ssao.enabled")
    darker = ((off - on) >= 4.0).any(axis=-1).mean()
    on, off, _ = _effect(gl_ctx, "desert", "ssao.enabled")
    sand = np.abs(on - off).mean()
    print(f"AO: {darker:.1%} of the forest frame darker by >= 4/255; the desert changes "
          f"{sand:.2f}/255 on average")
    assert darker >= 0.05 and sand < 1.0


@pytest.mark.gl
def test_bloom_catches_the_setting_sun_and_nothing_without_bright_light(gl_ctx):
    on, off, _ = _effect(gl_ctx, "sunset", "bloom.enabled")
    changed = (np.abs(on - off) >= 4.0).any(axis=-1).mean()
    on, off, _ = _effect(gl_ctx, "forest", "bloom.enabled")
    quiet = np.abs(on - off).mean()
    print(f"bloom: {changed:.1%} of the sunset frame changes by >= 4/255; the forest "
          f"{quiet:.3f}/255 on average")
    assert changed >= 0.01 and quiet < 0.5


def _ring_profile(on: np.ndarray, off: np.ndarray, sun) -> tuple[float, float, float]:
    """(mean gain in an annulus around the sun, its angular std over the mean, total gain)."""
    gain = (on - off).mean(axis=-1)[::-1]  # GL row order: row 0 at the bottom, as sun_screen
    h, w = gain.shape
    u, v, _ = sun
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    r = np.hypot(xx - u * w, yy - v * h)
    ring = (r > 0.08 * h) & (r < 0.3 * h)
    angle = np.arctan2(yy - v * h, xx - u * w)[ring]
    bins = np.floor((angle + np.pi) / (2 * np.pi) * 24).astype(int)
    means = np.array([gain[ring][bins == b].mean() for b in range(24) if (bins == b).any()])
    return float(means.mean()), float(means.std() / max(means.mean(), 1e-9)), float(gain.sum())


@pytest.mark.gl
def test_god_rays_are_shafts_around_the_setting_sun_and_stay_until_it_sets(gl_ctx):
    on, off, sun = _effect(gl_ctx, "sunset", "god_rays.enabled")
    mean, spread, _ = _ring_profile(on, off, sun)
    low_on, low_off, low_sun = _effect(gl_ctx, "sunset", "god_rays.enabled",
                                       time_of_day=SUN_2_DEG)
    _, _, low_total = _ring_profile(low_on, low_off, low_sun)
    print(f"god rays: around the sun {mean:.1f}/255 added, angular std {spread:.0%} of it; "
          f"with the sun 2 degrees up {low_total:.0f}/255 added over the frame")
    assert sun[2] == 1.0 and mean > 2.0 and spread >= 0.2
    assert low_sun[2] > 0.0 and low_total > 0.1 * SIZE[0] * SIZE[1]
