"""Anti-aliasing of the tone-mapped image: FXAA (Lottes 2011) in LDR_POST's FILTER slot.

`aa.method`: `fxaa` (the default) or `none`. FXAA runs on the final picture before the HUD
and the menu are drawn over it (UI stage), so text stays sharp; it softens the staircases
of geometry edges, tree silhouettes above all, and single-pixel specks of foliage, at the
cost of a little softness on fine texture (`aa.subpixel` trades the two). The report has
no anti-aliasing; the `report` preset leaves it off, as does `low`.
"""

from __future__ import annotations

from dataclasses import dataclass

from engine.app import App
from engine.gpu.handles import LDR
from engine.gpu.resources import LdrSlot, Stage
from engine.settings import SettingsGroup, setting
from systems.bloom import method_features
from systems.post import fullscreen_effect

__all__ = ["AntialiasSettings", "antialias", "METHODS"]

METHODS = ("none", "fxaa")


@dataclass(slots=True)
class AntialiasSettings(SettingsGroup):
    """Which anti-aliasing runs on the tone-mapped image, and how strongly."""

    group = "aa"
    method: str = setting("fxaa", "anti-aliasing of the final picture: fxaa (fast "
                          "approximate, on the tone-mapped image) or none", choices=METHODS)
    edge_threshold: float = setting(0.125, "fxaa: local contrast, relative to the brightest "
                                    "neighbour, that counts as an edge", range=(0.03, 0.5))
    edge_threshold_min: float = setting(0.0312, "fxaa: the least contrast that counts as an "
                                        "edge (keeps dark areas untouched)", range=(0.0, 0.25))
    subpixel: float = setting(0.75, "fxaa: how far one-pixel specks blend into their "
                              "neighbourhood (0: edges only)", range=(0.0, 1.0))


def antialias(app: App) -> None:
    """Feature: the anti-aliasing settings and the FXAA pass (live when `aa.method=fxaa`)."""
    s = app.settings.add(AntialiasSettings)
    method_features(app, "aa", "aa.method", METHODS)
    fullscreen_effect(app, "aa.fxaa", "antialias/fxaa.frag", stage=Stage.LDR_POST,
                      slot=LdrSlot.FILTER, source=LDR, feature="aa:fxaa",
                      uniforms=lambda: {"u_edge_threshold": s.edge_threshold,
                                        "u_edge_threshold_min": s.edge_threshold_min,
                                        "u_subpixel": s.subpixel})
