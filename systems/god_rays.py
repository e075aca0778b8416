"""The god-rays feature: volumetric light scattering in screen space (report 2.7.2).

`god_rays.mask` draws an occlusion mask at half resolution: the sky and the sun's disc
bright, everything drawn into the G-buffer (terrain, plants, the sea) black. `god_rays`
marches from every pixel towards the sun's position on screen (Mitchell, GPU Gems 3
ch. 13), summing mask samples with `weight` x `decay`^i, and adds `exposure` x that sum
x the sun's colour to `hdr`. The effect fades out as the sun leaves the screen, goes
behind the camera or sets (`sun_screen`, computed on the CPU from the frame's matrices).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import moderngl
from pyglm import glm

from engine.app import App
from engine.frame_data import FrameData
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.handles import DEPTH, HDR, NORMAL
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import HdrSlot, Relative, Stage, Target
from engine.settings import SettingsGroup, setting
from systems.post import fullscreen_effect

__all__ = ["GodRaySettings", "god_rays", "sun_screen"]


@dataclass(slots=True)
class GodRaySettings(SettingsGroup):
    """Mitchell's four controls and the sample count."""

    group = "god_rays"
    enabled: bool = setting(False, "light shafts from the sun past terrain and plants")
    samples: int = setting(64, "samples along each pixel's ray to the sun", range=(8, 256))
    density: float = setting(0.9, "fraction of the way to the sun the ray covers", range=(0.05, 1.0))
    weight: float = setting(0.5, "intensity of each sample", range=(0.0, 4.0))
    decay: float = setting(0.96, "per-sample falloff away from the sun", range=(0.5, 1.0))
    exposure: float = setting(1.0, "intensity of the whole effect", range=(0.0, 4.0))


def sun_screen(frame: FrameData, margin: float = 0.25) -> tuple[float, float, float]:
    """The sun's position in UV coordinates and a fade 0..1: 1 on screen, 0 once it is
    `margin` UV beyond the edge, behind the camera or below the horizon."""
    sun = glm.normalize(glm.vec3(frame.sun_dir))
    far = glm.vec3(frame.camera_pos) + sun * 1.0e4
    # pyglm's stubs type mat4 * vec4 as a mat4x2
    clip = cast(glm.vec4, frame.view_proj * glm.vec4(far.x, far.y, far.z, 1.0))
    if clip.w <= 1e-6:
        return 0.0, 0.0, 0.0
    u, v = clip.x / clip.w * 0.5 + 0.5, clip.y / clip.w * 0.5 + 0.5
    outside = max(0.0, -u, u - 1.0, -v, v - 1.0)
    fade = max(0.0, 1.0 - outside / margin)
    elevation = sun.y
    fade *= min(1.0, max(0.0, (elevation + 0.02) / 0.1))  # sets: gone below the horizon
    return float(u), float(v), float(fade if math.isfinite(fade) else 0.0)


def god_rays(app: App) -> None:
    """Feature: `god_rays.mask` (occlusion mask) and `god_rays` (radial march into `hdr`)."""
    settings = app.settings.add(GodRaySettings)
    mask: list[FullscreenProgram] = []

    def prepare_mask(gl: moderngl.Context) -> None:
        mask.append(FullscreenProgram(gl, "god_rays/mask.frag"))
        app.on_close(mask[0].release)

    def draw_mask(ctx: PassContext) -> None:
        mask[0].draw(ctx)

    rays_mask = app.graph.add_pass(
        "god_rays.mask", draw_mask, stage=Stage.HDR_POST, slot=HdrSlot.LIGHT,
        feature="god_rays", reads=(DEPTH, NORMAL), prepare=prepare_mask,
        writes=(Target("rays_mask", "r8", Relative(0.5, of=HDR.name), clear=None),)).output

    def uniforms() -> dict[str, Any]:
        return {"u_samples": settings.samples, "u_density": settings.density,
                "u_weight": settings.weight, "u_decay": settings.decay,
                "u_exposure": settings.exposure}

    def frame_uniforms(ctx: PassContext) -> dict[str, Any]:
        u, v, fade = sun_screen(ctx.frame) if ctx.frame is not None else (0.0, 0.0, 0.0)
        return {"u_sun_uv": (u, v), "u_fade": fade}

    fullscreen_effect(app, "god_rays", "god_rays/god_rays.frag", slot=HdrSlot.LIGHT,
                      feature="god_rays", reads=(rays_mask,), uniforms=uniforms,
                      frame_uniforms=frame_uniforms)
