"""The bloom feature: bright parts of `hdr` bleed over their surroundings (report 3.3.3).

`bloom.method=report` is the report's: a bright pass with a threshold (half size), four
successive blurs with its 5x5 kernel (weights 1 4 7 4 1 / 4 16 26 16 4 / 7 26 41 26 7 ...,
sum 273) at that size, and `hdr + bloom.intensity x (bright + blur1 + ... + blur4)`.

`bloom.method=pyramid` is the downsample/upsample pyramid of Jimenez 2014 ("Next
Generation Post Processing in Call of Duty: Advanced Warfare"): a soft-knee threshold,
six 13-tap downsamples, 3x3 tent upsamples that blend each level with the one below
(`bloom.scatter`), and an energy-conserving apply: the thresholded light is taken out
of `hdr` and put back spread out, `hdr + intensity x (bloom - bright(hdr))`, so the
image's total light stays the same (up to the edges).

The levels are separate targets, each `Relative(0.5, of=<level above>)`: every level is
a plain render target the graph allocates and can alias, and the buffer view can show it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import moderngl

from engine.app import App
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.handles import HDR
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import HdrSlot, Relative, Stage, Target
from engine.settings import SettingsGroup, setting

__all__ = ["BloomSettings", "bloom", "PYRAMID_LEVELS", "REPORT_BLURS", "method_features"]

PYRAMID_LEVELS = 6
REPORT_BLURS = 4
METHODS = ("report", "pyramid")


@dataclass(slots=True)
class BloomSettings(SettingsGroup):
    """Bloom method, threshold and strength."""

    group = "bloom"
    enabled: bool = setting(False, "bright pixels bleed over their surroundings")
    method: str = setting("pyramid", "report: bright pass + four 5x5/273 blurs; pyramid: "
                                     "13-tap down / tent up, energy-conserving", choices=METHODS)
    threshold: float = setting(1.0, "luminance above which pixels bloom", range=(0.0, 64.0))
    knee: float = setting(0.5, "pyramid: soft-knee width around the threshold", range=(0.0, 1.0))
    intensity: float = setting(0.3, "report: bloom level added; pyramid: fraction of the "
                                     "bright light spread out", range=(0.0, 4.0))
    scatter: float = setting(0.7, "pyramid: how much each level takes from the coarser one",
                             range=(0.0, 0.95))


def method_features(app: App, group: str, key: str, methods: tuple[str, ...]) -> None:
    """Switch pseudo-features `group:<method>` so that only the chosen method's passes live:
    the setting `key` picks one, a change recompiles the graph."""
    def apply(value: Any) -> None:
        for m in methods:
            app.graph.set_feature_enabled(f"{group}:{m}", m == value)

    apply(app.settings.value(key))
    app.settings.listeners.append(lambda k, v: apply(v) if k == key else None)


def bloom(app: App) -> None:
    """Feature: the report's bloom passes and the pyramid's, the method picks which live."""
    s = app.settings.add(BloomSettings)
    method_features(app, "bloom", "bloom.method", METHODS)
    progs: dict[str, FullscreenProgram] = {}

    def program(key: str, fragment: str,
                defines: dict[str, object] | None = None) -> Callable[[Any], None]:
        def prepare(gl: moderngl.Context) -> None:
            if key not in progs:
                progs[key] = FullscreenProgram(gl, fragment, defines)
                app.on_close(progs[key].release)
        return prepare

    def draw(key: str, source: str, **extra: Any) -> Callable[[PassContext], None]:
        def run(ctx: PassContext) -> None:
            values = {k: (v() if callable(v) else v) for k, v in extra.items()}
            progs[key].draw(ctx, aliases={source: "t_source"}, **values)
        return run

    threshold = lambda: s.threshold  # noqa: E731
    # --- the report's ---------------------------------------------------------------
    feat = ("bloom", "bloom:report")
    # every pass in the BLOOM slot; inside it each pass follows the targets it samples
    add = partial(app.graph.add_pass, stage=Stage.HDR_POST, slot=HdrSlot.BLOOM)
    add("bloom.bright", draw("bright", HDR.name, u_threshold=threshold, u_knee=0.0),
        feature=feat, reads=(HDR,), prepare=program("bright", "bloom/bloom_prefilter.frag"),
        writes=(Target("bloom_bright", "rgba16f", Relative(0.5, of=HDR.name), clear=None),))
    previous = "bloom_bright"
    for i in range(1, REPORT_BLURS + 1):
        name = f"bloom_blur{i}"
        add(f"bloom.blur{i}", draw("blur273", previous), feature=feat, reads=(previous,),
            prepare=program("blur273", "bloom/blur273.frag"),
            writes=(Target(name, "rgba16f", Relative(1.0, of="bloom_bright"), clear=None),))
        previous = name
    blurs = tuple(f"bloom_blur{i}" for i in range(1, REPORT_BLURS + 1))
    add("bloom.apply_report", draw("apply_report", HDR.name, u_level=lambda: s.intensity),
        feature=feat, reads=(HDR, "bloom_bright", *blurs), writes=(HDR,),
        prepare=program("apply_report", "bloom/bloom_report.frag"))
    # --- the pyramid ------------------------------------------------------------------
    feat = ("bloom", "bloom:pyramid")
    previous = HDR.name
    for i in range(1, PYRAMID_LEVELS + 1):
        name = f"bloom_down{i}"
        first = i == 1
        add(f"bloom.down{i}", draw("down_first" if first else "down", previous,
                                   u_threshold=threshold, u_knee=lambda: s.knee),
            feature=feat, reads=(previous,),
            prepare=program("down_first" if first else "down", "bloom/bloom_down.frag",
                            {"PREFILTER": int(first)}),
            writes=(Target(name, "rgba16f", Relative(0.5, of=previous), clear=None),))
        previous = name
    coarser = f"bloom_down{PYRAMID_LEVELS}"
    for i in range(PYRAMID_LEVELS - 1, 0, -1):
        name = f"bloom_up{i}"
        add(f"bloom.up{i}", draw(f"up{i}", coarser, u_scatter=lambda: s.scatter),
            feature=feat, reads=(coarser, f"bloom_down{i}"),
            prepare=program(f"up{i}", "bloom/bloom_up.frag", {"LEVEL": f"t_bloom_down{i}"}),
            writes=(Target(name, "rgba16f", Relative(1.0, of=f"bloom_down{i}"), clear=None),))
        coarser = name
    add("bloom.apply", draw("apply", HDR.name, u_threshold=threshold, u_knee=lambda: s.knee,
                            u_intensity=lambda: s.intensity),
        feature=feat, reads=(HDR, "bloom_up1"), writes=(HDR,),
        prepare=program("apply", "bloom/bloom_apply.frag"))
