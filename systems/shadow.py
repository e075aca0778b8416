"""The shadow feature: cascaded, cached depth maps of the scene seen from the sun.

`shadows(app)` registers `ShadowSettings` and declares the `shadow` pass that owns
`shadow_map`: a persistent depth atlas of `cascades` tiles side by side (one tile per
cascade; see `engine.shadow_cascades` for the splits, the texel snapping and the caching).
The view system decides each frame which tiles to redraw (`FrameData.cascades`); the
`shadow` pass clears those tiles, and the casters draw only into them.

Geometry features add their caster passes with `add_caster`: SHADOW-stage passes that
draw depth onto the atlas (commutatively, so casters need not know each other). A caster
loops over `each_cascade(ctx)`, which points the pass's viewport at each tile to redraw
and yields the `Cascade` (its matrix, centre and radius for culling). A caster that can
change what it casts (new plants streamed in) gives `version`, a callable returning a
number that changes with its content; a change redraws the tiles (so does every hot reload,
engine.hot_reload, for an edited caster's shader).

The lighting pass picks one cascade per pixel, samples it with `shadow.filter` (the
report's 5x5 texel taps, or four bilinear compares) and blends into the next cascade only
across each split's band.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from engine.app import App
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import OPAQUE, PassState, Read, Stage, Target, Write
from engine.layouts import SHADOW_CASCADES_MAX
from engine.settings import SettingsGroup, setting
from engine.shadow_cascades import Cascade

__all__ = ["shadows", "ShadowSettings", "ShadowCasters", "add_caster", "each_cascade",
           "SHADOW_MAP", "MAX_CASCADES"]

SHADOW_MAP = "shadow_map"
MAX_CASCADES = SHADOW_CASCADES_MAX  # the GLSL side gets it as SHADOW_CASCADES_MAX


@dataclass(slots=True)
class ShadowSettings(SettingsGroup):
    """Cascaded shadow maps: tiles, their resolution, how far they reach, when they redraw."""

    group = "shadow"
    enabled: bool = setting(True, "draw the sun's shadow cascades and shade with them")
    resolution: int = setting(1024, "texels per side of each cascade's tile", range=(128, 4096))
    cascades: int = setting(3, "number of cascades", range=(1, MAX_CASCADES))
    distance: float = setting(2000.0, "view distance the cascades reach, metres",
                              range=(20.0, 20000.0))
    split_lambda: float = setting(0.9, "split scheme: 1 logarithmic, 0 linear", range=(0.0, 1.0))
    sun_step_deg: float = setting(0.5, "degrees the sun turns before cached tiles redraw",
                                  range=(0.0, 30.0))
    plant_distance: float = setting(600.0, "cascades starting beyond this view distance get no "
                                    "plants, metres", range=(0.0, 5000.0))
    filter: str = setting("report", "the lighting's filter of the cascades (report: the "
                          "report's 5x5 texel taps; bilinear: 2x2 bilinear compares, a tent "
                          "over 4x4 texels, smoother, but slower than the report's on "
                          "llvmpipe)", choices=("report", "bilinear"))
    cull: str = setting("none", "faces culled when terrain draws into the cascades (front: the "
                        "report's front-face culling; none: normal-offset bias only)",
                        choices=("none", "front"))


@dataclass
class ShadowCasters:
    """The casters' content versions; their sum changing redraws every tile."""

    versions: list[Callable[[], int]] = field(default_factory=list)

    def version(self) -> int:
        """The sum of every caster's version now."""
        return sum(v() for v in self.versions)


def shadows(app: App) -> None:
    """Feature: shadow settings and the pass that owns the atlas and clears redrawn tiles."""
    settings = app.settings.add(ShadowSettings)
    app.resources[ShadowSettings] = settings
    casters = app.resources.setdefault(ShadowCasters, ShadowCasters())
    # a reloaded shader (a caster's depth program) redraws the kept tiles
    casters.versions.append(lambda: app.hot_reload.generation if app.hot_reload else 0)

    def draw(ctx: PassContext) -> None:
        frame = ctx.frame
        if frame is None or ctx.fbo is None:
            return
        for cas in frame.cascades:
            if cas.redraw:
                ctx.fbo.clear(depth=1.0, viewport=cas.viewport)

    app.graph.add_pass("shadow", draw, stage=Stage.SHADOW, feature="shadow",
                       writes=(Target(SHADOW_MAP, "depth24",
                                      lambda: (settings.resolution * settings.cascades,
                                               settings.resolution),
                                      clear=None, filter="nearest", persistent=True),))


def each_cascade(ctx: PassContext) -> Iterator[Cascade]:
    """The cascades to redraw this frame, with the pass's viewport set to each one's tile."""
    frame = ctx.frame
    if frame is None or ctx.fbo is None:
        return
    for cas in frame.cascades:
        if cas.redraw:
            ctx.viewport(cas.viewport)
            yield cas


def add_caster(app: App, name: str, draw: Callable[[Any], None], reads: Sequence[str | Read] = (),
               feature: str | None = None, prepare: Callable[[Any], None] | None = None,
               version: Callable[[], int] | None = None, terrain: bool = False) -> None:
    """Declare pass `shadow.<name>`: `draw(ctx)` renders depth into `each_cascade(ctx)`.

    `reads` are the textures it samples (alpha tests, heights); the graph gives them units.
    `terrain` casters (closed heightfields) get the face culling of `shadow.cull`; others
    (two-sided plant cards) are never culled. The pass is culled when shadows or `feature`
    are switched off.
    """
    settings = app.settings.add(ShadowSettings)
    casters = app.resources.setdefault(ShadowCasters, ShadowCasters())
    if version is not None:
        casters.versions.append(version)
    state = PassState(depth_test=True, cull=settings.cull) if terrain else OPAQUE
    app.graph.add_pass(f"shadow.{name}", draw, stage=Stage.SHADOW, reads=reads,
                       writes=(Write(SHADOW_MAP, commutative=True),), state=state,
                       feature=("shadow", feature) if feature else "shadow", prepare=prepare)
