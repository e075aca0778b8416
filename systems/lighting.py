"""The lighting feature: deferred lighting from the sun or moon, the sky and the atmosphere,
into `hdr`.

Inputs: the G-buffer, the sky's LUTs, its aerial-perspective LUT and irradiance map
(`systems.sky`; `sky.aerial=march` integrates aerial perspective per pixel), and the optional
`shadow_map` (the cascade atlas of the shadow feature) and `ao` (ambient occlusion, r
channel, at any size; it multiplies only the sky's diffuse light, never the sun or moon).
Without the optional ones the pass samples 1x1 defaults: fully lit, unoccluded. The atlas
is sampled through a comparing sampler (depth tests in the texture unit), nearest or linear
by `shadow.filter`.
"""

from __future__ import annotations

from typing import Any

import moderngl
import numpy as np

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.handles import HDR
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import Read, Stage, Target
from systems.gbuffer import GBUFFER_TARGETS
from systems.shadow import MAX_CASCADES, SHADOW_MAP, ShadowSettings
from systems.sky import SKY_INPUTS, aerial_defines, lighting_uniforms

__all__ = ["lighting", "cascade_uniforms"]

SHADOW_BIAS_TEXELS = 1.5  # normal offset of the shadow lookup, in cascade texels


def cascade_uniforms(cascades: list[Any]) -> dict[str, Any]:
    """The shadow uniforms for a list of `Cascade`s (arrays padded to MAX_CASCADES)."""
    n = len(cascades)
    mats = [np.array(c.matrix.to_list(), np.float32) for c in cascades]
    mats += [np.eye(4, dtype=np.float32)] * (MAX_CASCADES - n)
    far = [c.far for c in cascades] + [0.0] * (MAX_CASCADES - n)
    texel = [c.texel for c in cascades] + [0.0] * (MAX_CASCADES - n)
    depth = [c.depth for c in cascades] + [1.0] * (MAX_CASCADES - n)
    return {"u_cascade_count": n, "u_cascade_matrix": np.stack(mats).tobytes(),
            "u_cascade_far": np.array(far, np.float32).tobytes(),
            "u_cascade_texel": np.array(texel, np.float32).tobytes(),
            "u_cascade_depth": np.array(depth, np.float32).tobytes(),
            "u_shadow_bias": SHADOW_BIAS_TEXELS}


def lighting(app: App) -> None:
    """Feature: the `lighting` pass, G-buffer, sky and (optional) shadows in, HDR colour out."""
    shader: list[FullscreenProgram] = []
    samplers: dict[str, moderngl.Sampler] = {}
    shadow_settings = app.settings.add(ShadowSettings)

    def prepare(gl: moderngl.Context) -> None:
        shader.append(FullscreenProgram(gl, "lighting/deferred.frag", aerial_defines()))
        app.on_close(shader[0].release)
        for name, f in (("report", moderngl.NEAREST), ("bilinear", moderngl.LINEAR)):
            samplers[name] = gl.sampler(filter=(f, f), compare_func="<=", repeat_x=False,
                                        repeat_y=False)
            app.on_close(samplers[name].release)

    def draw(ctx: PassContext) -> None:
        frame = ctx.frame
        if frame is None or frame.sky is None:
            return
        prog = shader[0].program
        shadowed = ctx.has(SHADOW_MAP) and bool(frame.cascades)
        filt = shadow_settings.filter
        uniforms = {"u_shadows": int(shadowed), "u_shadow_filter": int(filt == "bilinear"),
                    **lighting_uniforms(frame)}
        if shadowed:
            uniforms.update(cascade_uniforms(frame.cascades))
        raw = {k: v for k, v in uniforms.items() if isinstance(v, bytes)}
        for k, v in raw.items():
            if prog.get(k, None) is not None:
                prog[k].write(v)
        unit = ctx.units[SHADOW_MAP]
        samplers[filt].use(unit)  # a sampler object overrides the texture's own filtering
        shader[0].draw(ctx, **{k: v for k, v in uniforms.items() if k not in raw})
        samplers[filt].clear(unit)

    app.graph.add_pass("lighting", draw, stage=Stage.LIGHTING, prepare=prepare,
                       reads=(*GBUFFER_TARGETS, *SKY_INPUTS,
                              Read(SHADOW_MAP, optional=True, default=1.0),
                              Read("ao", optional=True, default=(1.0, 1.0, 1.0, 1.0))),
                       writes=(Target(HDR.name, "rgba16f", clear=None),))
