"""Headless renders of the clipmap: no cracks, no popping, GL textures equal a full upload."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from engine.app import App
from engine.components import Camera, Sun
from engine.errors import TerraError
from engine.terrain.clipmap import ArrayHeightSource, ClipmapConfig
from game.scene import core
from systems.clipmap import Clipmap, clipmap, set_debug_view

pytestmark = pytest.mark.gl
SIZE = (160, 120)


def _steep(size: int = 257) -> ArrayHeightSource:
    z, x = np.mgrid[0:size, 0:size].astype(np.float32)
    h = 40 * np.sin(x / 3.0) * np.cos(z / 4.0) + 15 * np.sin((x + z) / 2.1)
    return ArrayHeightSource(h.astype(np.float32), spacing=2.0, origin=(-256.0, -256.0))


def _detailed(size: int = 513) -> ArrayHeightSource:
    z, x = np.mgrid[0:size, 0:size].astype(np.float32)
    h = 30 * np.sin(x / 23.0) * np.cos(z / 19.0) + 6 * np.sin(x / 2.3) * np.sin(z / 2.9)
    return ArrayHeightSource(h.astype(np.float32), spacing=1.0, origin=(-256.0, -256.0))


def _app(gl, source, position, pitch=-0.9, yaw=0.3, cfg=None, **opts):
    app = App(gl=gl, output_size=SIZE)
    app.graph.aliasing = False  # the G-buffer's albedo is read back after the frame
    app.use(core)
    clip = clipmap(app, source, cfg or ClipmapConfig(31, 5), **opts)
    esper.create_entity(Camera(position=position, yaw=yaw, pitch=pitch))
    esper.create_entity(Sun())
    app.start()
    return app, clip


def _render(app: App) -> np.ndarray:
    """One tick (places the levels) and one rendered frame; the LDR image as floats."""
    app.run_ticks(1)
    app.frame(0.0)
    return app.runtime.read_output()[..., :3].astype(np.float64)


def _holes(app: App) -> int:
    """Pixels the G-buffer albedo still holds its clear value (alpha 0): nothing was drawn."""
    phys = app.compiled.physical[app.compiled.resources["albedo"].physical]
    # holds only albedo's versions (drawn in place), so it still has this frame's G-buffer
    assert {label.split("#")[0] for label in phys.resources} == {"albedo"}
    tex = app.runtime.texture("albedo")
    data = np.frombuffer(tex.read(), np.uint8).reshape(tex.height, tex.width, 4)
    return int((data[..., 3] == 0).sum())


def _walk_holes(gl, **opts) -> list[int]:
    app, _ = _app(gl, _steep(), (3.0, 110.0, 5.0), **opts)
    rng = np.random.default_rng(0)
    holes = []
    for _ in range(5):
        esper.get_component(Camera)[0][1].position = (rng.uniform(-300, 300), 110.0,
                                                      rng.uniform(-300, 300))
        _render(app)
        holes.append(_holes(app))
    app.close()
    return holes


def test_steep_terrain_has_no_cracks(gl_ctx) -> None:
    """The whole view is below the horizon, so every pixel must be terrain."""
    assert _walk_holes(gl_ctx) == [0] * 5


def test_crack_check_sees_cracks_without_blend_and_seams(gl_ctx) -> None:
    """Without the transition blend and the degenerate triangles the same views crack."""
    assert sum(_walk_holes(gl_ctx, morph=False, close_seams=False)) > 20


def _pop(gl, morph: bool) -> tuple[float, float]:
    """Mean and fraction of strongly changed pixels when the levels move by one fine cell."""
    base = 64.0  # a multiple of every level's snap step: crossing it moves every level
    app, clip = _app(gl, _detailed(), (base, 60.0, 40.0), morph=morph)
    images = []
    for vx in (base - 0.5, base + 0.5):
        clip.viewer = (vx, 60.0, 40.0)  # same camera, only the level placement moves
        images.append(_render(app))
    app.close()
    diff = np.abs(images[0] - images[1])
    return float(diff.mean()), float((diff.max(axis=-1) > 16).mean())


def test_a_fine_cell_step_does_not_pop(gl_ctx) -> None:
    mean, frac = _pop(gl_ctx, morph=True)
    mean_off, frac_off = _pop(gl_ctx, morph=False)
    assert mean < 0.8 and frac < 0.008, (mean, frac)
    assert frac_off > 2 * frac  # the measure does see popping when the blend is off


def test_camera_step_across_all_snaps_changes_the_image_like_any_step(gl_ctx) -> None:
    app, _ = _app(gl_ctx, _detailed(), (64.0, 60.0, 40.0))
    cam = esper.get_component(Camera)[0][1]
    images = []
    for x in (63.5, 64.5, 66.25, 67.25):  # the first step moves every level, the second none
        cam.position = (x, 60.0, 40.0)
        images.append(_render(app))
    app.close()
    crossing = np.abs(images[0] - images[1]).mean()
    plain = np.abs(images[2] - images[3]).mean()
    assert crossing < 1.1 * plain + 0.5, (crossing, plain)


def test_gl_level_textures_after_a_walk_equal_a_full_upload(gl_ctx) -> None:
    source = _detailed(129)
    cfg = ClipmapConfig(31, 4)
    app, clip = _app(gl_ctx, source, (0.0, 80.0, 0.0), cfg=cfg)
    cam = esper.get_component(Camera)[0][1]
    rng = np.random.default_rng(3)
    x, z = 0.0, 0.0
    for _ in range(12):
        x, z = x + rng.normal(0, 6.0), z + rng.normal(0, 6.0)
        cam.position = (x, 80.0, z)
        _render(app)
    assert 0 < clip.stats.bytes_uploaded < 2 * cfg.levels * cfg.texture_size ** 2 * 8 // 4
    walked = [app.system("clipmap_draw").textures[n].read() for n in ("clipmap.height",
                                                                      "clipmap.normal")]
    app.close()
    fresh, _ = _app(gl_ctx, source, (x, 80.0, z), cfg=cfg)
    _render(fresh)
    full = [fresh.system("clipmap_draw").textures[n].read() for n in ("clipmap.height",
                                                                       "clipmap.normal")]
    fresh.close()
    assert walked[0] == full[0] and walked[1] == full[1]


def test_culling_skips_patches_behind_the_camera(gl_ctx) -> None:
    app, clip = _app(gl_ctx, _detailed(129), (0.0, 40.0, 0.0), pitch=-0.2,
                     cfg=ClipmapConfig(31, 4))
    _render(app)
    drawn, culled = clip.stats.draws, clip.stats.culled
    clip.culling = False
    _render(app)
    assert culled > 0 and drawn < clip.stats.draws and clip.stats.culled == 0
    app.close()


def test_debug_views_change_the_image(gl_ctx) -> None:
    app, clip = _app(gl_ctx, _detailed(129), (0.0, 60.0, 0.0), pitch=-0.6,
                     cfg=ClipmapConfig(31, 4))
    shaded = _render(app)
    set_debug_view(app, "clipmap-levels")
    levels = _render(app)
    set_debug_view(app, "wireframe")
    wire = _render(app)
    set_debug_view(app, None)
    again = _render(app)
    assert np.abs(shaded - again).mean() < 0.5  # only the sun (and its shadows) moved a little
    assert np.abs(shaded - levels).mean() > 10 and np.abs(shaded - wire).mean() > 1
    with pytest.raises(TerraError, match="unknown clipmap debug view"):
        set_debug_view(app, "bogus")
    assert esper.get_component(Clipmap)[0][1].debug is None
    app.close()


def test_clipmap_casts_into_the_shadow_map(gl_ctx) -> None:
    app, clip = _app(gl_ctx, _detailed(129), (0.0, 60.0, 0.0), pitch=-0.6,
                     cfg=ClipmapConfig(31, 4))
    _render(app)
    assert set(app.compiled.units["shadow.clipmap"]) >= {"clipmap.height", "clipmap.normal"}
    depth = np.frombuffer(app.runtime.texture("shadow_map").read(), np.float32)
    # the clipmap's 240 m square inside the shadow map's 700 m one
    assert (depth < 1.0).mean() > 0.05
    app.close()


class _ChangingSource:
    """An array source that can change a region and say so, like a streamed view."""

    def __init__(self, inner: ArrayHeightSource) -> None:
        self.inner = inner
        self.revision = 0
        self.log: list[tuple[int, tuple[int, int, int, int]]] = []
        for name in ("world_size", "spacing", "origin", "height_range"):
            setattr(self, name, getattr(inner, name))

    def sample(self, *args):
        return self.inner.sample(*args)

    def change(self, x0: int, z0: int, x1: int, z1: int, dh: float) -> None:
        self.inner.height[z0:z1, x0:x1] += dh
        self.revision += 1
        self.log.append((self.revision, (x0, z0, x1, z1)))

    def changed_regions(self, since: int):
        return [r for rev, r in self.log if rev > since]


def test_changed_source_regions_are_reuploaded_without_a_full_upload(gl_ctx) -> None:
    cfg = ClipmapConfig(31, 4)
    source = _ChangingSource(_detailed(513))  # big: no mirrored copies in view
    app, clip = _app(gl_ctx, source, (3.0, 80.0, 5.0), cfg=cfg)
    _render(app)
    source.change(250, 252, 262, 260, 7.5)  # a streamed block arrived with other heights
    _render(app)
    full_bytes = cfg.levels * cfg.texture_size ** 2 * 8
    assert 0 < clip.stats.bytes_uploaded < full_bytes // 4  # only the changed part
    patched = [app.system("clipmap_draw").textures[n].read() for n in ("clipmap.height",
                                                                       "clipmap.normal")]
    app.close()
    fresh, _ = _app(gl_ctx, source, (3.0, 80.0, 5.0), cfg=cfg)
    _render(fresh)
    full = [fresh.system("clipmap_draw").textures[n].read() for n in ("clipmap.height",
                                                                       "clipmap.normal")]
    fresh.close()
    assert patched[0] == full[0] and patched[1] == full[1]


def _albedo(app: App) -> np.ndarray:
    """This frame's G-buffer albedo as (h, w, 3) floats in 0..255."""
    tex = app.runtime.texture("albedo")
    data = np.frombuffer(tex.read(), np.uint8).reshape(tex.height, tex.width, 4)
    return data[..., :3].astype(np.float64)


def test_the_splat_taps_of_largest_weight_match_sampling_every_layer(gl_ctx, monkeypatch) -> None:
    """Three taps give the picture of a tap for every layer except where a transition band
    blends more than three layers; a single tap would differ wherever layers blend."""
    import engine.layouts

    images = {}
    for taps in (engine.layouts.CLIPMAP_SPLAT_LAYERS, engine.layouts.CLIPMAP_SPLAT_TAPS, 1):
        monkeypatch.setattr(engine.layouts, "CLIPMAP_SPLAT_TAPS", taps)
        app, _ = _app(gl_ctx, _detailed(), (10.0, 70.0, 5.0), pitch=-0.6)
        _render(app)
        images[taps] = _albedo(app)
        app.close()
    every, three, one = images.values()
    off3 = (np.abs(three - every).max(-1) > 1).mean()
    off1 = (np.abs(one - every).max(-1) > 1).mean()
    assert off3 < 0.002
    assert off1 > off3 + 0.01
