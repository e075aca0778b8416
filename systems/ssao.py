"""The SSAO feature: screen-space ambient occlusion at half resolution into `ao` (report 2.7.1).

`ssao.method=report` is the report's algorithm: random vectors in a normal-oriented
hemisphere of radius `ssao.radius`, rotated per pixel by a 4x4 noise texture, each
projected and compared with the depth buffer, with a range check and a falloff that
starts at `ssao.falloff` x radius and decays with 1/x^2; the result is ambient x (1 - v).
`ssao.method=gtao` is ground-truth AO (Jimenez et al. 2016): in `ssao.directions` screen
slices per pixel the two horizon angles are searched and the visible arc integrated with
the cosine weight analytically. Both run at half resolution (`ao_raw`); `ssao.blur` is a
depth-aware (bilateral) 4x4 blur that upsamples to full resolution (`ao`). The lighting
pass multiplies only its ambient term by `ao`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import moderngl
import numpy as np
from pyglm import glm

from engine.app import App
from engine.gpu.draw_stats import note_textures
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.handles import DEPTH, NORMAL
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import Relative, Stage, Target
from engine.layouts import SSAO_MAX_SAMPLES
from engine.settings import SettingsGroup, setting

__all__ = ["SsaoSettings", "ssao", "hemisphere_kernel", "MAX_SAMPLES"]

MAX_SAMPLES = SSAO_MAX_SAMPLES  # the GLSL side gets it as SSAO_MAX_SAMPLES
METHODS = ("report", "gtao")


@dataclass(slots=True)
class SsaoSettings(SettingsGroup):
    """Screen-space ambient occlusion: method, radius, strength, sample counts."""

    group = "ssao"
    enabled: bool = setting(False, "ambient occlusion from the depth buffer (ambient light only)")
    method: str = setting("gtao", "report: hemisphere kernel; gtao: horizon-based ground-truth AO",
                          choices=METHODS)
    radius: float = setting(6.0, "world-space radius searched for occluders, metres",
                            range=(0.1, 50.0))
    strength: float = setting(1.0, "how much of the occlusion is applied", range=(0.0, 2.0))
    samples: int = setting(16, "report: kernel samples per pixel", range=(4, MAX_SAMPLES))
    falloff: float = setting(0.5, "report: fraction of the radius after which the weight "
                                  "falls off with 1/x^2", range=(0.05, 1.0))
    directions: int = setting(3, "gtao: slice directions per pixel", range=(1, 8))
    steps: int = setting(6, "gtao: horizon search steps per side of a slice", range=(2, 16))


def hemisphere_kernel(n: int, rng: np.random.Generator) -> np.ndarray:
    """`n` random directions in the unit hemisphere around +z with random lengths in
    [0.5, 1]; the shader scales sample i of N by 0.1 + 0.9 (i / N)^2, denser near the centre."""
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 0.05
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return (v * (rng.random((n, 1)) * 0.5 + 0.5)).astype(np.float32)


def ssao(app: App) -> None:
    """Feature: `ssao` (half-resolution AO, either method) and `ssao.blur` (bilateral up) -> `ao`."""
    settings = app.settings.add(SsaoSettings)
    rng = app.rng("ssao")
    kernel = np.zeros((MAX_SAMPLES, 4), np.float32)
    kernel[:, :3] = hemisphere_kernel(MAX_SAMPLES, rng)
    noise = np.zeros((4, 4, 4), np.float32)
    angles = rng.random(16) * 2 * np.pi
    noise[..., 0], noise[..., 1] = np.cos(angles).reshape(4, 4), np.sin(angles).reshape(4, 4)
    noise[..., 3] = rng.random(16).reshape(4, 4)  # per-pixel jitter of the GTAO slices
    gl_objects: dict[str, Any] = {}

    def prepare_ao(gl: moderngl.Context) -> None:
        for i, method in enumerate(METHODS):
            gl_objects[method] = FullscreenProgram(gl, "ssao/ssao.frag", {"METHOD": i})
            app.on_close(gl_objects[method].release)
        tex = gl.texture((4, 4), 4, noise.tobytes(), dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        gl_objects["noise"] = tex
        app.on_close(tex.release)

    def draw_ao(ctx: PassContext) -> None:
        program = gl_objects[settings.method]
        unit = max(ctx.units.values(), default=-1) + 1
        gl_objects["noise"].use(location=unit)
        note_textures()
        prog = program.program
        prog["u_noise"].value = unit
        if ctx.frame is not None:
            prog["u_inv_proj"].write(glm.inverse(ctx.frame.proj))
        if prog.get("u_kernel", None) is not None:
            prog["u_kernel"].write(kernel.tobytes())
        program.draw(ctx, u_radius=settings.radius, u_strength=settings.strength,
                     u_samples=settings.samples, u_falloff=settings.falloff,
                     u_directions=settings.directions, u_steps=settings.steps,
                     u_size=tuple(float(v) for v in ctx.size))

    blur: list[FullscreenProgram] = []

    def prepare_blur(gl: moderngl.Context) -> None:
        blur.append(FullscreenProgram(gl, "ssao/blur.frag"))
        app.on_close(blur[0].release)

    def draw_blur(ctx: PassContext) -> None:
        if ctx.frame is not None:
            blur[0].program["u_inv_proj"].write(glm.inverse(ctx.frame.proj))
        blur[0].draw(ctx)

    app.graph.add_pass("ssao", draw_ao, stage=Stage.LIGHT_INPUTS, feature="ssao",
                       reads=(DEPTH, NORMAL), prepare=prepare_ao,
                       writes=(Target("ao_raw", "r16f", Relative(0.5, of=DEPTH.name), clear=None,
                                      filter="nearest"),))
    app.graph.add_pass("ssao.blur", draw_blur, stage=Stage.LIGHT_INPUTS, feature="ssao",
                       after=("ssao",), reads=("ao_raw", DEPTH), prepare=prepare_blur,
                       writes=(Target("ao", "r8", Relative(1.0, of=DEPTH.name), clear=None),))
