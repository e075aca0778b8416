"""The post chain: SSAO, god rays, bloom, local tone mapping, auto exposure — on synthetic
frames and small terrain scenes, each effect switchable and absent from the graph when off."""

from __future__ import annotations

import json
import math

import esper
import numpy as np
import pytest

from engine.app import App
from engine.components import Camera, Sun
from engine.frame_data import FrameData
from engine.gpu.resources import Stage
from game.cli import main
from game.scene import core
from systems.bloom import bloom
from systems.post import read_exposure, tonemap
from systems.terrain_mesh import TerrainMesh, terrain_mesh
from tests.post_helpers import hdr_source, probe, read_tex

EFFECTS = {
    "ssao": {"ssao", "ssao.blur"},
    "god_rays": {"god_rays.mask", "god_rays"},
    "bloom": {"bloom.down1", "bloom.down2", "bloom.down3", "bloom.down4", "bloom.down5",
              "bloom.down6", "bloom.up5", "bloom.up4", "bloom.up3", "bloom.up2", "bloom.up1",
              "bloom.apply"},
    "exposure": {"exposure", "luminance"},
    "menu": {"ui.menu"},
    "hud": {"ui.hud"},
}
ALL_ON = ["--set", "ssao.enabled=true", "--set", "god_rays.enabled=true", "--set",
          "bloom.enabled=true", "--set", "exposure.enabled=true", "--set", "menu.enabled=true",
          "--set", "hud.enabled=true"]


def graph_passes(capsys, *extra):
    assert main(["graph", "--scene", "mesh", "--size", "160x90", "--json", *extra]) == 0
    return {p["name"] for p in json.loads(capsys.readouterr().out)["passes"]}


def test_each_effect_off_removes_exactly_its_passes(capsys):
    every = graph_passes(capsys, *ALL_ON)
    for group, names in EFFECTS.items():
        off = graph_passes(capsys, *ALL_ON, "--set", f"{group}.enabled=false")
        assert every - off == names, group
    # at medium, the engine's defaults, every effect is off; `high` (graph's default) has the
    # preset's effects on and the rest off
    assert not any(n in graph_passes(capsys, "--preset", "medium")
                   for ns in EFFECTS.values() for n in ns)
    high = graph_passes(capsys)
    for group, names in EFFECTS.items():
        assert (names <= high) == (group in ("ssao", "god_rays", "bloom")), group


def test_methods_pick_their_passes(capsys):
    report = graph_passes(capsys, *ALL_ON, "--set", "bloom.method=report")
    assert {"bloom.bright", "bloom.blur1", "bloom.blur4", "bloom.apply_report"} <= report
    assert not any(n.startswith("bloom.down") for n in report)
    reinhard = graph_passes(capsys, "--set", "tonemap.operator=reinhard")
    assert {"tonemap.reinhard", "luminance"} <= reinhard and "tonemap" not in reinhard
    assert "luminance" not in graph_passes(capsys, "--set", "tonemap.operator=report")


@pytest.mark.parametrize("item, message", [
    ("ssao.radius=nan", "ssao.radius: expected a finite number"),
    ("ssao.method=hbao", "'hbao' is not one of: report, gtao"),
    ("bloom.intensity=-1", "out of range"),
    ("god_rays.samples=1.5", "expected an integer"),
    ("tonemap.operator=filmic", "is not one of: aces, report, reinhard"),
    ("exposure.speed=inf", "expected a finite number"),
])
def test_bad_post_settings_are_one_error_line(item, message, capsys):
    assert main(["graph", "--scene", "mesh", "--set", item]) == 2
    err = capsys.readouterr().err
    assert err.startswith("terra graph: error: ") and message in err and err.count("\n") == 1


# --- bloom ---------------------------------------------------------------------------

KERNEL_273 = np.array([[1, 4, 7, 4, 1], [4, 16, 26, 16, 4], [7, 26, 41, 26, 7],
                       [4, 16, 26, 16, 4], [1, 4, 7, 4, 1]], np.float32) / 273.0


def run_synthetic(gl_ctx, image, plugins, settings, size, frames=1, output="hdr"):
    app = App(gl=gl_ctx, output_size=size)
    app.graph.output = output
    app.use(hdr_source(image), *plugins)
    for k, v in settings.items():
        app.settings.set(k, v)
    app.start()
    return app


@pytest.mark.gl
def test_report_blur_reproduces_its_5x5_kernel_on_one_bright_texel(gl_ctx):
    w, h = 64, 48
    hdr = np.zeros((h, w, 3), np.float32)
    hdr[20:22, 30:32] = 4.0  # one half-size texel (15, 10) is 4 where the rest is 0
    out: dict = {}
    app = run_synthetic(gl_ctx, {"hdr": hdr}, (bloom, probe("bloom_blur1", Stage.HDR_POST, out)),
                        {"bloom.enabled": True, "bloom.method": "report",
                         "bloom.threshold": 1.0}, (w, h))
    try:
        app.execute_graph()
    finally:
        app.close()
    blur = out["bloom_blur1"][..., 0]
    expected = np.zeros_like(blur)
    expected[8:13, 13:18] = 4.0 * KERNEL_273
    # exact up to the half floats the targets store (11-bit mantissa)
    np.testing.assert_allclose(blur, expected, rtol=2e-3, atol=1e-6)
    assert abs(blur.sum() - 4.0) < 4e-3


@pytest.mark.gl
@pytest.mark.parametrize("knee", [0.0, 0.5])
def test_pyramid_bloom_conserves_energy(gl_ctx, knee):
    w, h = 128, 96
    rng = np.random.default_rng(1)
    hdr = (0.2 + 0.1 * rng.random((h, w, 3))).astype(np.float32)
    hdr[40:46, 60:70] = 40.0
    hdr[10:12, 10:12] = 15.0
    app = run_synthetic(gl_ctx, {"hdr": hdr}, (bloom,),
                        {"bloom.enabled": True, "bloom.method": "pyramid",
                         "bloom.threshold": 1.0, "bloom.knee": knee, "bloom.intensity": 1.0},
                        (w, h))
    try:
        app.execute_graph()
        result = read_tex(app.runtime.texture("hdr"))[..., :3]
    finally:
        app.close()
    before, after = hdr.astype(np.float16).astype(np.float32).sum(), result.sum()
    # tolerance: 4 % of the light over the threshold (measured: 0.6-3.1 % lost, by the
    # block's position, here; 0.7-2.6 % at 256x192..640x360; see docs/post.md)
    bright = (hdr16 := hdr.astype(np.float16).astype(np.float32))[hdr16.mean(-1) > 1.0].sum()
    assert abs(after - before) < 0.04 * bright, (before, after, bright)
    # and the light really moved: the bright block lost, its surroundings gained
    assert result[40:46, 60:70].mean() < 0.7 * 40.0
    assert result[30:38, 60:70].mean() > hdr[30:38, 60:70].mean() + 0.5


# --- tone mapping and auto exposure ----------------------------------------------------

def contrast_image(w=160, h=90):
    """Left half 0.01, right half 100 (10^4:1), both with the same +-30 % pattern."""
    y, x = np.mgrid[0:h, 0:w]
    pattern = 1.0 + 0.3 * np.sign(np.sin(x / 3.0) * np.sin(y / 3.0))
    base = np.where(x < w // 2, 0.01, 100.0)
    return np.repeat((base * pattern)[..., None], 3, axis=-1).astype(np.float32)


def display_std(ldr, w):
    """Local contrast: std of the 8-bit display luminance inside each half (margins cut)."""
    lum = ldr[..., :3].mean(axis=-1)
    return lum[10:-10, 10:w // 2 - 10].std(), lum[10:-10, w // 2 + 10:-10].std()


@pytest.mark.gl
def test_local_tone_mappers_keep_more_local_contrast_than_aces(gl_ctx):
    w, h = 160, 90
    image = {"hdr": contrast_image(w, h)}
    measured = {}
    for op in ("aces", "report", "reinhard", "fusion"):
        app = run_synthetic(gl_ctx, image, (tonemap,), {"tonemap.operator": op,
                                                        "exposure.enabled": True}, (w, h),
                            output="ldr")
        try:
            app.execute_graph()
            measured[op] = display_std(read_tex(app.runtime.texture("ldr")), w)
        finally:
            app.close()
    shadow_aces, high_aces = measured["aces"]
    print(measured)
    for op in ("report", "fusion"):
        shadow, high = measured[op]
        assert shadow > 2.0 * shadow_aces + 1.0, (op, measured)
        assert high > 2.0 * high_aces + 1.0, (op, measured)
    # Reinhard's dodging-and-burning rescues the highlight, not the deep shadow
    # (L / (1 + V) is nearly L where V is small): only the highlight is asserted for it
    assert measured["reinhard"][1] > 2.0 * high_aces + 1.0, measured


@pytest.mark.gl
def test_auto_exposure_converges_after_a_dark_to_bright_jump(gl_ctx):
    w, h = 64, 48
    image = {"hdr": np.full((h, w, 3), 0.01, np.float32)}
    app = run_synthetic(gl_ctx, image, (tonemap,), {"exposure.enabled": True,
                                                    "exposure.speed": 3.0}, (w, h), output="ldr")
    values = []
    try:
        for frame in range(130):
            if frame == 10:
                image["hdr"] = np.full((h, w, 3), 10.0, np.float32)
            app.run_ticks(1)  # 1/60 s per frame
            app.execute_graph()
            values.append(read_exposure(app))
    finally:
        app.close()
    dark, bright = math.log2(0.01), math.log2(10.0)
    assert abs(values[0] - dark) < 0.02  # the first frame takes the scene's value at once
    assert abs(values[9] - dark) < 0.02
    err = [abs(v - bright) for v in values[10:]]
    # ~10 stops decay as exp(-3 t): under 0.1 stop after 1.53 s, i.e. 92 frames at 60 fps
    first = next(i for i, e in enumerate(err) if e < 0.1)
    assert 85 <= first <= 95, first
    assert err[10] > 3.0  # not an instant jump
    assert max(err[95:]) < 0.1


# --- SSAO ----------------------------------------------------------------------------

def block_scene(app):
    """Flat ground with a 16 m cube-like block; the camera looks over it at the far ground."""
    terrain_mesh(app)
    z, x = np.mgrid[0:161, 0:161].astype(np.float32) - 80.0
    heights = np.where((np.abs(x) <= 8) & (np.abs(z) <= 8), 16.0, 0.0).astype(np.float32)
    esper.create_entity(TerrainMesh(heights, 1.0, (-80.0, -80.0), uniform_albedo=(0.5, 0.5, 0.5)))
    esper.create_entity(Camera(position=(-14.0, 24.0, 40.0), yaw=-0.25, pitch=-0.42))
    esper.create_entity(Sun(time_of_day=0.4, azimuth=0.5, day_length_s=0.0))


def world_positions(depth, frame):
    h, w = depth.shape
    v, u = (np.mgrid[0:h, 0:w] + 0.5) / np.array([h, w])[:, None, None]
    clip = np.stack([u * 2 - 1, v * 2 - 1, depth * 2 - 1, np.ones_like(u)], axis=-1)
    inv = np.array(frame.inv_view_proj.to_list(), np.float32)  # column-major rows
    world = clip @ inv
    return world[..., :3] / world[..., 3:4]


@pytest.mark.gl
@pytest.mark.parametrize("method", ["report", "gtao"])
def test_ssao_darkens_the_crease_not_the_plane_and_makes_no_halo(gl_ctx, method):
    out: dict = {}

    def plugin(app):
        core(app)
        app.settings.set("ssao.enabled", True)
        app.settings.set("ssao.method", method)
        app.settings.set("ssao.radius", 6.0)
        app.settings.set("shadow.enabled", False)
        probe("ao", Stage.LIGHTING, out)(app)
        probe("depth", Stage.LIGHTING, out)(app)

    app = App(gl=gl_ctx, output_size=(160, 120))
    app.use(plugin, block_scene)
    try:
        app.start()
        app.frame(1 / 60)
        frame = app.resources[FrameData]
    finally:
        app.close()
    ao, depth = out["ao"][..., 0] / 255.0 if out["ao"].max() > 1.5 else out["ao"][..., 0], \
        out["depth"][..., 0]
    p = world_positions(depth, frame)
    ground = (depth < 1.0) & (p[..., 1] < 0.3)
    block = (depth < 1.0) & (p[..., 1] > 0.5)
    # distance on the ground to the block's footprint
    dx = np.maximum(np.abs(p[..., 0]) - 8.0, 0.0)
    dz = np.maximum(np.abs(p[..., 2]) - 8.0, 0.0)
    dist = np.hypot(dx, dz)
    crease = ground & (dist < 3.0) & (dist > 0.5)
    plane = ground & (dist > 20.0) & (p[..., 2] > -40)
    # the far ground seen just beside or above the block's silhouette (a depth jump)
    near_block = np.zeros_like(block)
    for sy in range(-3, 4):
        for sx in range(-3, 4):
            near_block |= np.roll(np.roll(block, sy, 0), sx, 1)
    behind = ground & (dist > 8.0) & near_block & (p[..., 2] < -8.0)
    assert crease.sum() > 20 and plane.sum() > 200 and behind.sum() > 10
    assert ao[crease].mean() < 0.92 and ao[plane].mean() - ao[crease].mean() > 0.08
    assert ao[plane].mean() > 0.98, ao[plane].mean()
    assert ao[behind].mean() > 0.95, ao[behind].mean()


# --- god rays ------------------------------------------------------------------------

def ridge_scene(yaw):
    def scene(app):
        terrain_mesh(app)
        z, x = np.mgrid[0:161, 0:161].astype(np.float32) * 2.0 - 160.0
        ridge = (z > -44) & (z < -36) & (x < 4.0)
        heights = np.where(ridge, 30.0, 0.0).astype(np.float32)
        esper.create_entity(TerrainMesh(heights, 2.0, (-160.0, -160.0),
                                        uniform_albedo=(0.4, 0.4, 0.4)))
        esper.create_entity(Camera(position=(0.0, 10.0, 60.0), yaw=yaw, pitch=0.1))
        esper.create_entity(Sun(time_of_day=0.25 + 9 / 360, azimuth=-math.pi / 2,
                                day_length_s=0.0))
    return scene


def render_rays(gl_ctx, yaw, enabled):
    def plugin(app):
        core(app)
        app.settings.set("god_rays.enabled", enabled)
        app.settings.set("sky.clouds", False)  # a clear sky: the rays' shape is the ridge's
        app.settings.set("aa.method", "none")  # only the rays change the picture

    app = App(gl=gl_ctx, output_size=(160, 90))
    app.use(plugin, ridge_scene(yaw))
    try:
        app.start()
        app.frame(1 / 60)
        from systems.god_rays import sun_screen

        sun = sun_screen(app.resources[FrameData])
        return app.runtime.read_output()[..., :3].astype(np.float32), sun
    finally:
        app.close()


@pytest.mark.gl
def test_god_rays_add_light_from_a_partly_occluded_sun_and_none_off_screen(gl_ctx):
    off, sun = render_rays(gl_ctx, 0.0, False)
    on, _ = render_rays(gl_ctx, 0.0, True)
    u, v, fade = sun
    assert fade == 1.0 and 0.3 < u < 0.7 and 0.3 < v < 0.9
    gain = (on - off).mean(axis=-1)[::-1]  # GL row order: row 0 at the bottom
    assert gain.min() >= -1.0 and gain.sum() > 500.0  # 8-bit rounding
    h, w = gain.shape
    sx, sy = u * w, v * h
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    r = np.hypot(xx - sx, yy - sy)
    # rays fall off away from the sun, measured in the open sky (the ridge is occluded);
    # next to the disc the brighter image saturates, so the bands start outside it
    sky = off.mean(axis=-1)[::-1] > 60
    bands = [gain[(r >= a) & (r < b) & sky].mean() for a, b in ((0, 25), (25, 40), (40, 60),
                                                                 (60, 90))]
    assert bands[0] > 1.5 * bands[3] and bands[1] > bands[2] > bands[3], bands
    # below the sun: the ridge hides its left part, so rays to the right are stronger
    band = (yy < sy - 8) & (yy > sy - 30)
    right = gain[band & (xx > sx + 2) & (xx < sx + 25)].mean()
    left = gain[band & (xx < sx - 2) & (xx > sx - 25)].mean()
    assert right > 1.2 * left, (left, right)
    # turned away from the sun: nothing at all
    off_back, sun_back = render_rays(gl_ctx, math.pi, False)
    on_back, _ = render_rays(gl_ctx, math.pi, True)
    assert sun_back[2] == 0.0 and np.array_equal(on_back, off_back)


def test_god_rays_fade_as_the_sun_leaves_the_screen_or_sets():
    from engine.frame_data import frame_data
    from systems.god_rays import sun_screen

    def fade(time_of_day, yaw):
        cam = Camera(position=(0.0, 10.0, 0.0), yaw=yaw, pitch=0.05)
        sun = Sun(time_of_day=time_of_day, azimuth=-math.pi / 2, day_length_s=0.0)
        return sun_screen(frame_data(cam, sun, (160, 90), 0.0))

    u, v, f = fade(0.27, 0.0)
    assert f == 1.0 and abs(u - 0.5) < 0.01
    assert fade(0.27, math.pi)[2] == 0.0  # behind the camera
    partly = [fade(0.27, yaw)[2] for yaw in (0.0, -0.8, -0.9, -1.0)]  # turning away
    assert partly[0] == 1.0 and 0.0 < partly[2] < 1.0 and partly[3] == 0.0
    assert partly == sorted(partly, reverse=True)
    assert fade(0.245, 0.0)[2] == 0.0  # set: 1.8 degrees below the horizon
    assert 0.0 < fade(0.2505, 0.0)[2] < fade(0.26, 0.0)[2] < 1.0  # setting


# --- on the demo frame ------------------------------------------------------------------

def demo_frame(gl_ctx, settings):
    from game.scene import build_app

    settings = {"aa.method": "none", **settings}  # only the effect changes the picture
    app = build_app(0, {"scene": "mesh", "mesh_size": 65, "settings": settings}, gl=gl_ctx,
                    size=(128, 72), script=None, use_entry_points=False)
    try:
        app.start()
        app.run_ticks(1)
        app.frame(0.0)
        god = None
        if "god_rays" in {f for p in app.compiled.passes for f in p.features}:
            from systems.god_rays import sun_screen

            god = sun_screen(app.resources[FrameData])
        return app.runtime.read_output()[..., :3].astype(np.float32), god
    finally:
        app.close()


@pytest.mark.gl
def test_effects_on_the_demo_frame(gl_ctx):
    off, _ = demo_frame(gl_ctx, {})
    ssao, _ = demo_frame(gl_ctx, {"ssao.enabled": "true"})
    # AO only takes ambient light away: nothing brighter (8-bit rounding aside), some darker
    # (subtle in this frame: ambient is a small part of sunlit terrain; 3.4 % of the
    # channels are at least one level darker)
    assert (ssao <= off + 1.0).all() and (ssao < off - 0.5).mean() > 0.01
    # the demo camera looks away from the sun: god rays add nothing at all
    rays, sun = demo_frame(gl_ctx, {"god_rays.enabled": "true"})
    assert sun[2] == 0.0 and np.array_equal(rays, off)
    for method in ("report", "pyramid"):
        bloomed, _ = demo_frame(gl_ctx, {"bloom.enabled": "true", "bloom.method": method,
                                         "bloom.threshold": "0.1"})
        assert np.abs(bloomed - off).mean() > 0.5, method
    for op in ("report", "reinhard", "fusion"):
        mapped, _ = demo_frame(gl_ctx, {"tonemap.operator": op, "exposure.enabled": "true"})
        assert np.abs(mapped - off).mean() > 1.0 and mapped.std() > 10.0, op
