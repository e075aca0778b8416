"""The sky feature: Hillaire 2020 atmosphere LUTs, diffuse sky light, sun, moon and clouds.

`sky(app)` registers `SkySettings` and declares seven LIGHT_INPUTS passes into persistent
targets (the lighting pass samples all but the cube, which the SH integration reads, and
the SH, which it reads as their octahedral map):

| pass | target | size | redrawn when |
| --- | --- | --- | --- |
| `sky.transmittance` | `sky.transmittance` | 256x64 | the atmosphere settings change |
| `sky.multiscatter` | `sky.multiscatter` | 32x32 | the same |
| `sky.view` | `sky.view` (radiance by azimuth from the sun, latitude) | 128x64 | see below |
| `sky.environment` | `sky.environment` (sky and clouds, a cubemap) | 32x32 | see below |
| `sky.irradiance` | `sky.irradiance` (9 SH coefficients of the sky's light) | 9x1 | with the cube |
| `sky.irradiance_map` | `sky.irradiance_map` (that light by normal, octahedral) | 32x32 | the same |
| `sky.aerial` | `sky.aerial`, `sky.aerial_transmittance` (see below) | 1024x64 | as `sky.view` |

`sky.view` is redrawn when the sun turns more than `sky.sun_step_deg`, the camera's height
changes by 100 m, or the atmosphere changes; the cube with it and every 2 s of game time
(the clouds drift). Each pass keeps the key of what it drew and skips the draw while the
key and its target are unchanged (a reallocated target draws again). The view system
computes the frame's light (`sky_light`): the sun's colour is its transmittance through
the same atmosphere, so a low sun reddens the terrain; at night the moon (its direction
from the time of day and `sky.moon_phase`) is the light. Clouds, stars, the sun and moon
discs are evaluated per pixel in the lighting pass (`shaders/sky/`).

Aerial perspective (`sky.aerial`): `lut` looks it up in the `sky.aerial` LUT, Hillaire's
camera volume kept in the sky view's directions instead of the view frustum's, so that it
depends only on the sun, the camera's height and the far plane and is redrawn with the sky
view rather than every frame the camera turns: AERIAL_SLICES tiles of AERIAL_AZIMUTH x
AERIAL_LATITUDE side by side, tile k the light scattered in (and, in the second target,
the transmittance) along AERIAL_STEPS steps to distance `2 far (k / (AERIAL_SLICES - 1))^2`;
the lighting pass interpolates between two tiles. `march` integrates the same steps per
pixel (the reference).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import moderngl
from pyglm import glm

from engine.app import App
from engine.components import Sun
from engine.frame_data import FrameData
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import FrameGraphError, Stage, Target
from engine.settings import SettingsGroup, setting
from engine.sky_model import EARTH, moon_direction, moon_illumination, transmittance

__all__ = ["sky", "SkySettings", "SkyFrame", "sky_light", "sky_state", "SKY_INPUTS",
           "aerial_defines"]

AERIAL = "sky.aerial"
AERIAL_TRANSMITTANCE = "sky.aerial_transmittance"
IRRADIANCE_MAP = "sky.irradiance_map"
IRRADIANCE_MAP_SIZE = 32
SKY_INPUTS = ("sky.transmittance", "sky.multiscatter", "sky.view", IRRADIANCE_MAP, AERIAL,
              AERIAL_TRANSMITTANCE)
AERIAL_AZIMUTH = 32  # texels of a tile from towards the sun (0) to away from it
AERIAL_LATITUDE = 64  # texels of a tile from the nadir to the zenith
AERIAL_SLICES = 32  # distances, tiles side by side
AERIAL_STEPS = 6  # integration steps of each distance (and of the per-pixel march)
ENVIRONMENT = "sky.environment"
ENVIRONMENT_SIZE = 32
SUN_RADIUS = 0.00465  # radians
MOON_RADIUS = 0.0045


@dataclass(slots=True)
class SkySettings(SettingsGroup):
    """Atmosphere densities, clouds, the moon and the length of a day."""

    group = "sky"
    day_length: float = setting(240.0, "seconds of one full day (0: the time of day stands)",
                                range=(0.0, 86400.0))
    clouds: bool = setting(True, "draw the cloud layer and its shadows")
    cloud_coverage: float = setting(0.5, "fraction of the sky the clouds cover", range=(0.0, 1.0))
    cloud_height: float = setting(2200.0, "height of the cloud layer, metres",
                                  range=(200.0, 12000.0))
    wind_speed: float = setting(15.0, "speed the clouds drift at, m/s", range=(0.0, 200.0))
    wind_direction: float = setting(40.0, "direction the wind blows towards, degrees from +x",
                                    range=(-360.0, 360.0))
    rayleigh: float = setting(1.0, "scale of the air's (Rayleigh) density", range=(0.0, 10.0))
    mie: float = setting(1.0, "scale of the haze's (Mie) density", range=(0.0, 50.0))
    ozone: float = setting(1.0, "scale of the ozone's density", range=(0.0, 10.0))
    moon_phase: float = setting(0.42, "the moon's age: 0 new, 0.5 full", range=(0.0, 1.0))
    moon_size: float = setting(2.5, "the moon's disc, times its real size", range=(0.5, 20.0))
    sun_size: float = setting(2.0, "the sun's disc, times its real size", range=(0.5, 20.0))
    night_ambient: float = setting(0.05, "light level of the night's ambient (the report's "
                                   "night ambient)", range=(0.0, 1.0))
    moon_light: float = setting(0.15, "strength of the moonlight relative to the sun",
                                range=(0.0, 1.0))
    sun_step_deg: float = setting(0.1, "degrees the sun turns before the sky-view LUT and "
                                  "the sky light are recomputed", range=(0.0, 10.0))
    aerial: str = setting("lut", "aerial perspective: lut: looked up in the sky.aerial LUT; "
                          "march: integrated along each pixel's ray", choices=("lut", "march"))


@dataclass(slots=True)
class SkyFrame:
    """The sky's per-frame state, handed to the sky and lighting passes in `FrameData.sky`."""

    sun_dir: Any
    moon_dir: Any
    moon_lit: float  # lit fraction of the moon's disc
    night: float  # 0 by day, 1 at night
    sun_illuminance: float
    camera_radius_km: float
    time_of_day: float
    settings: SkySettings


def sky_light(sun: Sun, settings: SkySettings, camera_y: float) -> tuple[Any, Any, SkyFrame]:
    """(light direction, light colour at the ground, SkyFrame) for this frame.

    By day the light is the sun, coloured by its transmittance relative to the zenith's;
    once the sun is 2 degrees under the horizon (its light then is 0) the moon takes over,
    fading in as the sun sinks and as the moon rises, so the switch has no pop.
    """
    atm = EARTH.scaled(settings.rayleigh, settings.mie, settings.ozone)
    alt = max(camera_y, 0.0) * 1e-3 + 0.01
    sun_dir = glm.normalize(glm.vec3(*sun.direction()))
    zenith = transmittance(atm, alt, 1.0)
    t_sun = transmittance(atm, alt, float(sun_dir.y))
    base = glm.vec3(*sun.color) * sun.intensity
    sun_col = glm.vec3(*(base[i] * t_sun[i] / max(zenith[i], 1e-6) for i in range(3)))
    moon = glm.vec3(*moon_direction(sun.time_of_day, sun.azimuth, settings.moon_phase))
    lit = moon_illumination(tuple(sun_dir), tuple(moon))  # type: ignore[arg-type]
    night = _smoothstep(0.02, -0.2, float(sun_dir.y))
    frame = SkyFrame(sun_dir, moon, lit, night, sun.intensity, atm.bottom + alt,
                     sun.time_of_day, settings)
    if sun_dir.y > -0.035:
        return sun_dir, sun_col, frame
    t_moon = transmittance(atm, alt, float(moon.y))
    fade = _smoothstep(-0.035, -0.15, float(sun_dir.y)) * _smoothstep(-0.02, 0.08, float(moon.y))
    strength = settings.moon_light * sun.intensity * lit * fade
    tint = (0.62, 0.68, 0.85)
    moon_col = glm.vec3(*(tint[i] * strength * t_moon[i] / max(zenith[i], 1e-6) for i in range(3)))
    return moon, moon_col, frame


def _smoothstep(e0: float, e1: float, x: float) -> float:
    t = min(1.0, max(0.0, (x - e0) / (e1 - e0)))
    return t * t * (3.0 - 2.0 * t)


def aerial_defines() -> dict[str, object]:
    """The aerial-perspective LUT's layout as GLSL #defines (the LUT pass and its readers)."""
    return {"AERIAL_AZIMUTH": AERIAL_AZIMUTH, "AERIAL_LATITUDE": AERIAL_LATITUDE,
            "AERIAL_SLICES": AERIAL_SLICES, "AERIAL_STEPS": AERIAL_STEPS,
            **{f"AERIAL_{name}_OUT": i for i, name in enumerate(("INSCATTER", "TRANSMITTANCE"))}}


def aerial_distance_km(frame: FrameData) -> float:
    """How far the aerial LUT's last tile reaches: twice the far plane (past the corners)."""
    return 2.0 * frame.far * 1e-3


def _atmosphere_uniforms(s: SkySettings) -> dict[str, float]:
    return {"u_rayleigh": s.rayleigh, "u_mie": s.mie, "u_ozone": s.ozone}


def sky_state(frame: FrameData) -> SkyFrame:
    """The sky's state in `frame` (the view system sets it); FrameGraphError without one."""
    if not isinstance(frame.sky, SkyFrame):
        raise FrameGraphError("the frame has no sky state (SkyFrame): the sky feature's view "
                              "system sets it")
    return frame.sky


def lighting_uniforms(frame: FrameData) -> dict[str, Any]:
    """The sky uniforms of the lighting pass for `frame` (a FrameData with `sky` set)."""
    st = sky_state(frame)
    s = st.settings
    wind = math.radians(s.wind_direction)
    return {
        **_atmosphere_uniforms(s),
        "u_sun_illuminance": st.sun_illuminance,
        "u_night": st.night,
        "u_night_ambient": (s.night_ambient * 0.6, s.night_ambient * 0.75, s.night_ambient),
        "u_sun_size": SUN_RADIUS * s.sun_size,
        "u_moon_size": MOON_RADIUS * s.moon_size,
        "u_moon_dir": tuple(st.moon_dir),
        "u_time_of_day": st.time_of_day,
        "u_cloud_coverage": s.cloud_coverage if s.clouds else -1.0,
        "u_cloud_wind": (s.wind_speed * math.cos(wind), s.wind_speed * math.sin(wind)),
        "u_cloud_height": s.cloud_height,
        "u_fov_y": math.radians(frame.fov_deg) * 0.5,
        "u_aerial": int(s.aerial == "lut"),
        "u_aerial_distance": aerial_distance_km(frame),
    }


def sky(app: App) -> None:
    """Feature: the sky settings and the four LUT passes (see the module's table)."""
    settings = app.settings.add(SkySettings)
    app.resources[SkySettings] = settings
    programs: dict[str, FullscreenProgram] = {}
    drawn: dict[str, tuple[Any, Any]] = {}

    def prepare(name: str, fragment: str,
                defines: dict[str, object] | None = None) -> Callable[[Any], None]:
        def make(gl: moderngl.Context) -> None:
            if name not in programs:
                programs[name] = FullscreenProgram(gl, fragment, defines)
                app.on_close(programs[name].release)
        return make

    def atmosphere_key() -> tuple[float, ...]:
        return (settings.rayleigh, settings.mie, settings.ozone)

    def view_key(ctx: PassContext, kept: Any) -> Any:
        st = sky_state(ctx.require_frame())
        step = math.cos(math.radians(settings.sun_step_deg))
        key = (atmosphere_key(), tuple(st.sun_dir), round(st.camera_radius_km * 10.0))
        if kept is not None and kept[0] == key[0] and kept[2] == key[2] \
                and glm.dot(glm.vec3(kept[1]), st.sun_dir) >= step:
            return kept
        return key

    def lut_pass(name: str, key: Callable[[Any, Any], Any],
                 uniforms: Callable[[Any], dict[str, Any]]) -> Callable[[Any], None]:
        def draw(ctx: PassContext) -> None:
            if ctx.frame is None or ctx.frame.sky is None:
                return
            tex = ctx.target(name)
            last = drawn.get(name)
            k = key(ctx, last[0] if last and last[1] is tex else None)
            if last is not None and last[1] is tex and last[0] == k:
                return
            drawn[name] = (k, tex)
            programs[name].draw(ctx, **uniforms(ctx))
        return draw

    def sun_uniforms(ctx: PassContext) -> dict[str, Any]:
        st = sky_state(ctx.require_frame())
        return {**_atmosphere_uniforms(settings), "u_sky_sun": tuple(st.sun_dir),
                "u_sky_radius": st.camera_radius_km}

    def aerial_key(ctx: PassContext, kept: Any) -> Any:
        if settings.aerial != "lut":  # not sampled: keep what was drawn
            return kept
        view = view_key(ctx, kept[0] if kept is not None else None)
        return (view, aerial_distance_km(ctx.require_frame()))

    def aerial_uniforms(ctx: PassContext) -> dict[str, Any]:
        return {**sun_uniforms(ctx), "u_aerial_distance": aerial_distance_km(ctx.require_frame())}

    def atm_key(ctx: PassContext, kept: Any) -> Any:
        return atmosphere_key()

    def environment_key(ctx: PassContext, kept: Any) -> Any:
        frame = ctx.require_frame()
        clouds = (settings.clouds, settings.cloud_coverage, settings.cloud_height,
                  settings.wind_speed, settings.wind_direction)
        # the sky view's key follows the sun in steps; the clouds drift: every 2 s of game time
        return (drawn.get("sky.view", (None, None))[0], clouds, int(frame.time // 2.0))

    def irradiance_key(ctx: PassContext, kept: Any) -> Any:
        return drawn.get(ENVIRONMENT, (None, None))[0]

    scratch: dict[str, Any] = {}

    def prepare_environment(gl: moderngl.Context) -> None:
        prepare(ENVIRONMENT, "sky/environment.frag")(gl)
        if "fbo" not in scratch:
            size = (ENVIRONMENT_SIZE, ENVIRONMENT_SIZE)
            scratch["tex"] = gl.texture(size, 4, dtype="f2")
            scratch["fbo"] = gl.framebuffer(color_attachments=[scratch["tex"]])
            app.on_close(scratch["fbo"].release)
            app.on_close(scratch["tex"].release)

    def draw_environment(ctx: PassContext) -> None:
        """The six faces, each drawn into a scratch texture and copied into its cube face
        (moderngl attaches whole textures only, not cube faces)."""
        if ctx.frame is None or ctx.frame.sky is None:
            return
        cube = ctx.target(ENVIRONMENT)
        last = drawn.get(ENVIRONMENT)
        k = environment_key(ctx, None)
        if last is not None and last[1] is cube and last[0] == k:
            return
        drawn[ENVIRONMENT] = (k, cube)
        fbo = scratch["fbo"]
        fbo.use()
        fbo.viewport = (0, 0, ENVIRONMENT_SIZE, ENVIRONMENT_SIZE)
        st = sky_state(ctx.require_frame())
        for face in range(6):
            uniforms = {**lighting_uniforms(ctx.frame), **sun_uniforms(ctx), "u_face": face,
                        "u_size": float(ENVIRONMENT_SIZE), "u_night": st.night}
            programs[ENVIRONMENT].draw(ctx, **uniforms)
            cube.write(face, scratch["tex"].read())

    app.graph.add_pass("sky.transmittance",
                       lut_pass("sky.transmittance", atm_key,
                                lambda ctx: _atmosphere_uniforms(settings)),
                       stage=Stage.LIGHT_INPUTS, prepare=prepare("sky.transmittance",
                                                                 "sky/transmittance.frag"),
                       writes=(Target("sky.transmittance", "rgba16f", (256, 64), clear=None,
                                      persistent=True),))
    app.graph.add_pass("sky.multiscatter",
                       lut_pass("sky.multiscatter", atm_key,
                                lambda ctx: _atmosphere_uniforms(settings)),
                       stage=Stage.LIGHT_INPUTS, reads=("sky.transmittance",),
                       prepare=prepare("sky.multiscatter", "sky/multiscatter.frag"),
                       writes=(Target("sky.multiscatter", "rgba16f", (32, 32), clear=None,
                                      persistent=True),))
    app.graph.add_pass("sky.view", lut_pass("sky.view", view_key, sun_uniforms),
                       stage=Stage.LIGHT_INPUTS,
                       reads=("sky.transmittance", "sky.multiscatter"),
                       prepare=prepare("sky.view", "sky/skyview.frag"),
                       writes=(Target("sky.view", "rgba16f", (128, 64), clear=None,
                                      persistent=True),))
    app.graph.add_pass(AERIAL, lut_pass(AERIAL, aerial_key, aerial_uniforms),
                       stage=Stage.LIGHT_INPUTS,
                       reads=("sky.transmittance", "sky.multiscatter"),
                       prepare=prepare(AERIAL, "sky/aerial.frag", aerial_defines()),
                       # in the order of the shader's outputs (aerial_defines)
                       writes=tuple(Target(name, "rgba16f",
                                           (AERIAL_AZIMUTH * AERIAL_SLICES, AERIAL_LATITUDE),
                                           clear=None, persistent=True)
                                    for name in (AERIAL, AERIAL_TRANSMITTANCE)))
    app.graph.add_pass(ENVIRONMENT, draw_environment, stage=Stage.LIGHT_INPUTS,
                       reads=("sky.view",), prepare=prepare_environment,
                       writes=(Target(ENVIRONMENT, "rgba16f", (ENVIRONMENT_SIZE, ENVIRONMENT_SIZE),
                                      clear=None, cube=True, persistent=True),))

    def irradiance_uniforms(ctx: PassContext) -> dict[str, Any]:
        return {**sun_uniforms(ctx), "u_sun_illuminance": sky_state(ctx.require_frame()).sun_illuminance}

    app.graph.add_pass("sky.irradiance",
                       lut_pass("sky.irradiance", irradiance_key, irradiance_uniforms),
                       stage=Stage.LIGHT_INPUTS, reads=("sky.transmittance", ENVIRONMENT),
                       prepare=prepare("sky.irradiance", "sky/irradiance.frag"),
                       writes=(Target("sky.irradiance", "rgba16f", (9, 1), clear=None,
                                      filter="nearest", persistent=True),))

    def irradiance_map_key(ctx: PassContext, kept: Any) -> Any:
        return drawn.get("sky.irradiance", (None, None))[0]

    app.graph.add_pass(IRRADIANCE_MAP,
                       lut_pass(IRRADIANCE_MAP, irradiance_map_key, lambda ctx: {}),
                       stage=Stage.LIGHT_INPUTS, reads=("sky.irradiance",),
                       prepare=prepare(IRRADIANCE_MAP, "sky/irradiance_map.frag",
                                       {"IRRADIANCE_MAP_SIZE": IRRADIANCE_MAP_SIZE}),
                       writes=(Target(IRRADIANCE_MAP, "rgba16f",
                                      (IRRADIANCE_MAP_SIZE, IRRADIANCE_MAP_SIZE), clear=None,
                                      persistent=True),))
