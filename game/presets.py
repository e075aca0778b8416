"""Quality presets: named sets of settings, chosen with `--preset` (`graphics.preset`).

- `low`: for software rasterizers and weak GPUs: the scene drawn at half the output's
  resolution and scaled up by the tone mapping (the HUD and menu stay sharp), two smaller
  shadow cascades that reach less far, plants as impostor cards from 80 m and without
  shadows beyond 150 m, the fluid buffers at half the scene's resolution, no SSAO, bloom
  or god rays;
- `medium`: every feature setting at its default (the engine's own defaults);
- `high`: the better methods switched on: ground-truth AO, the energy-conserving bloom
  pyramid, god rays, triplanar mapping of steep terrain (plants stay meshes to 220 m: on a
  CPU rasterizer meshes to 400 m cost as much again as all three effects);
- `report`: every technique of the report with the report's methods: its hemisphere
  SSAO, its bright pass and 5x5/273 blurs, its 24-neighbour local tone mapping, front-face
  culling into the shadow maps, and god rays.

A preset is applied first; `--set KEY=VALUE` changes apply on top of it. Changing
`graphics.preset` while the app runs (the menu) applies the whole new preset: every key
any preset sets takes the new preset's value, or its default where the preset has none.
`terra play` chooses `low` on a software rasterizer and `high` on a GPU; the headless
commands (`render`, `demo`, `profile`, `record`, `replay --out`) use `high`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from engine.gpu.context import SOFTWARE_RENDERERS as MESA_SOFTWARE_RENDERERS
from engine.settings import SettingsError, SettingsGroup, SettingValue, setting

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["PRESETS", "PRESET_SCENE", "GraphicsSettings", "scene_options", "preset_settings",
           "choose_preset", "graphics", "HEADLESS_PRESET", "SOFTWARE_RENDERERS"]

PRESETS: dict[str, dict[str, SettingValue]] = {
    "low": {
        "shadow.cascades": 2, "shadow.resolution": 512, "shadow.distance": 1000.0,
        "shadow.plant_distance": 150.0, "vegetation.impostor_distance": 80.0,
        "graphics.render_scale": 0.5, "water.resolution": "half", "ssao.enabled": False,
        "bloom.enabled": False, "god_rays.enabled": False, "aa.method": "none",
    },
    "medium": {},
    "high": {
        "ssao.enabled": True, "ssao.method": "gtao", "bloom.enabled": True,
        "bloom.method": "pyramid", "god_rays.enabled": True, "terrain.mapping": "triplanar",
    },
    "report": {
        "ssao.enabled": True, "ssao.method": "report", "bloom.enabled": True,
        "bloom.method": "report", "tonemap.operator": "report", "shadow.cull": "front",
        "god_rays.enabled": True, "aa.method": "none",
    },
}
PRESET_KEYS = sorted({k for p in PRESETS.values() for k in p})  # what a switch resets
# Scene options (game.scene.DEFAULT_CONFIG) a preset chooses when the app is built, under
# the config's own: `low` draws the terrain with half the clipmap's vertices a side and one
# level more (the same reach, 0.3x the triangles; on llvmpipe the clipmap pass is bound by
# its vertices, not its pixels). A switch while the app runs keeps the clipmap it built.
PRESET_SCENE: dict[str, dict[str, object]] = {"low": {"clipmap_n": 63, "clipmap_levels": 6}}
HEADLESS_PRESET = "high"  # offline frames: quality matters more than speed
# Mesa's CPU rasterizers, and two that run elsewhere (Chrome's, Windows')
SOFTWARE_RENDERERS = (*MESA_SOFTWARE_RENDERERS, "swiftshader", "microsoft basic render")


@dataclass
class GraphicsSettings(SettingsGroup):
    """The quality preset (see the module docstring)."""

    group = "graphics"
    preset: str = setting("medium", "quality preset: low (software renderers), medium (the "
                          "defaults), high (better methods on), report (the report's methods)",
                          choices=tuple(PRESETS))
    render_scale: float = setting(1.0, "the scene's resolution over the output's; the tone "
                                  "mapping scales it up (the HUD and menu stay sharp)",
                                  range=(0.25, 1.0))


def preset_settings(name: str) -> dict[str, SettingValue]:
    """The settings preset `name` sets (a copy); an unknown name names the presets."""
    if name not in PRESETS:
        raise SettingsError(f"unknown preset {name!r} (presets: {', '.join(PRESETS)})")
    return dict(PRESETS[name])


def scene_options(config: Mapping[str, object]) -> dict[str, object]:
    """The scene options the preset of `config` (its `settings`' graphics.preset) chooses,
    less those the config sets itself."""
    settings = config.get("settings")
    chosen = settings.get("graphics.preset") if isinstance(settings, Mapping) else None
    name = str(chosen if chosen is not None else GraphicsSettings.preset).strip()
    return {k: v for k, v in PRESET_SCENE.get(name, {}).items() if k not in config}


def choose_preset(renderer: str) -> tuple[str, str]:
    """The preset for a window on GL renderer `renderer`, and why: `low` on a software
    rasterizer, else `high`."""
    if any(s in renderer.lower() for s in SOFTWARE_RENDERERS):
        return "low", f"{renderer.split(' (')[0]} is a software renderer"
    return "high", "a GPU renderer"


def graphics(app: App, user: Mapping[str, object]) -> None:
    """Register `graphics.preset` and apply its preset under the `user` settings; later
    changes of the preset (the menu) apply the new one whole."""
    from systems.clipmap_draw import TerrainSettings

    chosen = user.get("graphics.preset", GraphicsSettings.preset)
    group = app.settings.add(GraphicsSettings)
    app.settings.add(TerrainSettings)  # in every scene, so that a preset can set it
    name = str(chosen).strip()
    values = preset_settings(name)
    app.settings.set("graphics.preset", name)
    app.settings.override({**values, **{k: v for k, v in user.items() if k != "graphics.preset"}})
    app.graph.render_scale = group.render_scale

    def switched(key: str, value: SettingValue) -> None:
        if key == "graphics.render_scale":
            app.graph.render_scale = float(value)  # the change recompiles the graph
        if key != "graphics.preset":
            return
        defaults = {i.key: i.default for i in app.settings.describe()}
        new = PRESETS[str(value)]
        app.settings.set_many({k: new.get(k, defaults[k]) for k in PRESET_KEYS if k in defaults})

    app.settings.listeners.append(switched)
