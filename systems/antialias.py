"""Anti-aliasing of the tone-mapped image in LDR_POST's FILTER slot: FXAA (Lottes 2011) or
temporal AA (Karis 2014).

`aa.method`: `fxaa` (the default), `taa` or `none`. TAA jitters the projection by a
sub-pixel Halton (2, 3) offset every frame (the view system, systems.view_matrices) and
blends each frame into the history of the earlier ones, reprojected by depth and the
camera's motion and clamped to the frame's 3x3 colour range (`shaders/antialias/taa.frag`);
the history is the feature's own texture, imported into the graph as `aa.history`. Both run
on the final picture before the HUD and the menu are drawn over it (UI stage), so text
stays sharp. FXAA softens the staircases of geometry edges, tree silhouettes above all, and
single-pixel specks of foliage, at the cost of a little softness on fine texture
(`aa.subpixel` trades the two); TAA also steadies what shimmers from frame to frame. The report has
no anti-aliasing; the `report` preset leaves it off, as does `low`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import moderngl
from pyglm import glm

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.handles import LDR
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import LdrSlot, Stage, resource_name
from engine.settings import SettingsGroup, setting
from systems.bloom import method_features
from systems.post import fullscreen_effect

__all__ = ["AntialiasSettings", "antialias", "METHODS", "HISTORY"]

METHODS = ("none", "fxaa", "taa")
HISTORY = "aa.history"


@dataclass(slots=True)
class AntialiasSettings(SettingsGroup):
    """Which anti-aliasing runs on the tone-mapped image, and how strongly."""

    group = "aa"
    method: str = setting("fxaa", "anti-aliasing of the final picture: fxaa (fast "
                          "approximate, on the tone-mapped image), taa (temporal: jittered "
                          "frames blended into their reprojected history) or none",
                          choices=METHODS)
    taa_blend: float = setting(0.1, "taa: weight of each new frame in the history (lower: "
                               "smoother, slower to follow)", range=(0.02, 1.0))
    edge_threshold: float = setting(0.125, "fxaa: local contrast, relative to the brightest "
                                    "neighbour, that counts as an edge", range=(0.03, 0.5))
    edge_threshold_min: float = setting(0.0312, "fxaa: the least contrast that counts as an "
                                        "edge (keeps dark areas untouched)", range=(0.0, 0.25))
    subpixel: float = setting(0.75, "fxaa: how far one-pixel specks blend into their "
                              "neighbourhood (0: edges only)", range=(0.0, 1.0))


def antialias(app: App) -> None:
    """Feature: the anti-aliasing settings, the FXAA pass and the TAA pass (each live when
    `aa.method` names it)."""
    s = app.settings.add(AntialiasSettings)
    app.resources[AntialiasSettings] = s  # the view system jitters the projection for taa
    method_features(app, "aa", "aa.method", METHODS)
    fullscreen_effect(app, "aa.fxaa", "antialias/fxaa.frag", stage=Stage.LDR_POST,
                      slot=LdrSlot.FILTER, source=LDR, feature="aa:fxaa",
                      uniforms=lambda: {"u_edge_threshold": s.edge_threshold,
                                        "u_edge_threshold_min": s.edge_threshold_min,
                                        "u_subpixel": s.subpixel})
    temporal_antialias(app, s)


def temporal_antialias(app: App, s: AntialiasSettings) -> None:
    """The `aa.taa` pass (live when `aa.method=taa`) and its history texture."""
    state: dict[str, Any] = {"prev": None, "program": None, "history": None, "fbo": None}

    def prepare(gl: moderngl.Context) -> None:
        if state["program"] is None:
            state["program"] = FullscreenProgram(gl, "antialias/taa.frag")
            app.on_close(release)

    def release() -> None:
        for key in ("program", "fbo", "history"):
            if state[key] is not None:
                state[key].release()
                state[key] = None

    def history(size: tuple[int, int], gl: moderngl.Context) -> Any:
        tex = state["history"]
        if tex is None or tex.size != size:  # a new size: no history until the next frame
            if tex is not None:
                state["fbo"].release()
                tex.release()
            tex = state["history"] = gl.texture(size, 4)
            tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = False
            state["fbo"] = gl.framebuffer(color_attachments=[tex])
            state["prev"] = None
        return tex

    app.graph.import_texture(HISTORY, "rgba8", (1, 1), lambda: state["history"])
    # a switch of method: what the history holds is from before it, not the last frame
    app.settings.listeners.append(lambda k, v: state.update(prev=None) if k == "aa.method" else None)

    def draw(ctx: PassContext) -> None:
        frame = ctx.require_frame()
        history(ctx.size, ctx.gl)
        steady = frame.steady_view_proj if frame.steady_view_proj is not None else frame.view_proj
        prev = state["prev"]
        prog = state["program"]
        for name, matrix in (("u_prev_view_proj", prev if prev is not None else steady),
                             ("u_inv_steady", glm.inverse(steady))):
            if prog.get(name, None) is not None:
                prog[name].write(matrix)
        prog.draw(ctx, aliases={resource_name(LDR): "t_source"}, u_blend=s.taa_blend,
                  u_history=int(prev is not None))
        if ctx.fbo is not None:  # the output is the next frame's history
            ctx.gl.copy_framebuffer(state["fbo"], ctx.fbo)
        state["prev"] = steady

    app.graph.add_pass("aa.taa", draw, stage=Stage.LDR_POST, slot=LdrSlot.FILTER,
                       reads=(LDR, "depth", HISTORY), writes=(LDR,), feature="aa:taa",
                       prepare=prepare)
