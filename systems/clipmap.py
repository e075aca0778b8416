"""The clipmap terrain feature: `clipmap(app, source)` adds its systems and entity.

`ClipmapSystem` (SIM, after "camera", in `systems.clipmap_levels`) places every level
under the camera and plans, per level, the toroidal uploads that bring the level's
texture from what was last uploaded to the new window. `systems.clipmap_draw.ClipmapDrawSystem`
(RENDER) does the uploads and draws the pass "gbuffer.clipmap". `clipmap(app, source)`
adds both and the `Clipmap` entity; `set_debug_view` switches the debug views.
"""

from __future__ import annotations

from typing import Any

import esper

from engine.app import App
from engine.errors import TerraError
from engine.terrain.clipmap.geometry import ClipmapConfig
from engine.terrain.clipmap.source import HeightSource
from systems.clipmap_draw import ClipmapDrawSystem
from systems.clipmap_levels import (
    DEBUG_VIEWS,
    Clipmap,
    ClipmapStats,
    ClipmapSystem,
    camera_cells,
    invalidate,
    mark_changed,
    update_clipmap,
)

__all__ = ["Clipmap", "ClipmapStats", "ClipmapSystem", "DEBUG_VIEWS", "set_debug_view",
           "clipmap", "camera_cells", "update_clipmap", "mark_changed", "invalidate"]


def set_debug_view(app: App, mode: str | None) -> None:
    """Show the clipmap as 'clipmap-levels' (colour by level), 'wireframe', or normally (None)."""
    if mode is not None and mode not in DEBUG_VIEWS:
        raise TerraError(f"unknown clipmap debug view {mode!r} (known: {', '.join(DEBUG_VIEWS)})")
    app.activate()
    clips = esper.get_component(Clipmap)
    if not clips:
        raise TerraError(f"debug view {mode!r}: this scene has no clipmap terrain")
    for _, clip in clips:
        clip.debug = mode
    for system in app.systems:
        if isinstance(system, ClipmapDrawSystem):
            system.set_debug(app, mode)


def clipmap(app: App, source: HeightSource, config: ClipmapConfig | None = None,
            **options: Any) -> Clipmap:
    """Plugin step: add the clipmap systems and a `Clipmap` entity over `source`."""
    clip = Clipmap(source, config or ClipmapConfig(), **options)
    esper.create_entity(clip)
    placement = ClipmapSystem()
    if any(s.name == "streaming" for s in app.systems):  # place levels over this tick's blocks
        placement.after = ("camera", "streaming")
    app.add_system(placement)
    # the splat textures' noise, like every random draw, comes from the world seed
    draw = ClipmapDrawSystem(clip, seed=int(app.rng("splat").integers(0, 2**31)))
    app.add_system(draw)
    draw.declare(app)
    return clip
