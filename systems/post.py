"""Full-screen effects and tone mapping.

`fullscreen_effect(app, name, fragment, ...)` is the one-call way to add an effect: a
pass that reads a resource (default `hdr`) and writes its next version, its shader
sampling the input as `t_source`, so effects chain without naming their neighbours.
`tonemap(app)` is the TONEMAP feature turning the last `hdr` version into `ldr`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.resources import Read, Stage, Target
from engine.settings import SettingsGroup, setting

__all__ = ["fullscreen_effect", "tonemap", "TonemapSettings"]


def fullscreen_effect(app: App, name: str, fragment: str, *,
                      uniforms: Callable[[], dict[str, Any]] | None = None,
                      stage: Stage = Stage.HDR_POST, source: str = "hdr",
                      reads: Sequence[str | Read] = (), after: Sequence[str] = (),
                      before: Sequence[str] = (), feature: str | None = None,
                      defines: dict[str, object] | None = None) -> None:
    """Declare a full-screen effect pass `name`: `source` in (as `t_source`), its next
    version out. `uniforms()` is called every frame for the shader's uniforms; `reads`
    are further inputs (sampled as `t_<name>`). The pass belongs to the mod registering now.
    """
    programs: list[FullscreenProgram] = []

    def prepare(gl: Any) -> None:
        programs.append(FullscreenProgram(gl, fragment, defines))
        app.on_close(programs[0].release)

    def draw(ctx: Any) -> None:
        programs[0].draw(ctx, aliases={source: "t_source"}, **(uniforms() if uniforms else {}))

    app.graph.add_pass(name, draw, stage=stage, reads=(source, *reads), writes=(source,),
                       after=after, before=before, feature=feature, prepare=prepare)


@dataclass(slots=True)
class TonemapSettings(SettingsGroup):
    """Exposure of the global tone-mapping curve."""

    group = "tonemap"
    exposure: float = setting(1.0, "exposure multiplier before the ACES curve", range=(0.01, 64.0))


def tonemap(app: App) -> None:
    """Feature: the report's variable exposure with an ACES-style curve, `hdr` -> `ldr`."""
    settings = app.settings.add(TonemapSettings)
    programs: list[FullscreenProgram] = []

    def prepare(gl: Any) -> None:
        programs.append(FullscreenProgram(gl, "post/tonemap.frag"))
        app.on_close(programs[0].release)

    def draw(ctx: Any) -> None:
        programs[0].draw(ctx, aliases={"hdr": "t_source"}, u_exposure=settings.exposure)

    app.graph.add_pass("tonemap", draw, stage=Stage.TONEMAP, reads=("hdr",), prepare=prepare,
                       writes=(Target("ldr", "rgba8", clear=None),))
