"""The clipmap's state and its update system: level placement and the uploads it needs.

`ClipmapSystem` (SIM, after "camera") places every level under the camera and plans,
per level, the toroidal uploads that bring the level's texture from what was last
uploaded to the new window. `systems.clipmap_draw.ClipmapDrawSystem` (RENDER) does
the uploads; both import this module, and `systems.clipmap` adds them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import esper

from engine.app import App
from engine.components import Camera
from engine.schedule import Phase, System
from engine.terrain.clipmap.geometry import ClipmapConfig
from engine.terrain.clipmap.placement import Placement, place_levels
from engine.terrain.clipmap.source import HeightSource
from engine.terrain.clipmap.toroidal import Upload, plan_update, split_wrap

__all__ = ["Clipmap", "ClipmapStats", "ClipmapSystem", "DEBUG_VIEWS", "camera_cells",
           "update_clipmap", "mark_changed", "invalidate"]

DEBUG_VIEWS = ("clipmap-levels", "wireframe", "texel-density")


@dataclass(slots=True)
class ClipmapStats:
    """What the last frame did: draws, triangles, culled patches, bytes uploaded."""

    draws: int = 0
    culled: int = 0
    triangles: int = 0
    bytes_uploaded: int = 0
    bytes_total: int = 0
    frames: int = 0


@dataclass(slots=True)
class Clipmap:
    """A geometry-clipmap terrain: its height source, shape, placement and pending uploads."""

    source: HeightSource
    config: ClipmapConfig = field(default_factory=ClipmapConfig)
    placement: Placement | None = None
    uploaded: list[tuple[int, int] | None] = field(default_factory=list)  # window per level
    pending: list[list[Upload]] = field(default_factory=list)  # uploads per level
    culling: bool = True
    morph: bool = True  # the transition blend (off only to show what it prevents)
    close_seams: bool = True  # draw the outer degenerate triangles (likewise)
    viewer: tuple[float, float, float] | None = None  # lock the level of detail here (debug)
    viewer_used: tuple[float, float, float] = (0.0, 0.0, 0.0)  # where the levels were placed
    debug: str | None = None
    tile_m: float = 8.0  # metres per splat texture repeat
    stats: ClipmapStats = field(default_factory=ClipmapStats)
    source_revision: int | None = None  # the source's revision the textures were filled from
    dirty: list[tuple[int, int, int, int]] = field(default_factory=list)  # (x0, z0, x1, z1) cells


def camera_cells(clip: Clipmap, position: tuple[float, float, float]) -> tuple[float, float]:
    """The camera's (x, z) in world grid cells of the clipmap's source."""
    src = clip.source
    return ((position[0] - src.origin[0]) / src.spacing,
            (position[2] - src.origin[1]) / src.spacing)


def update_clipmap(clip: Clipmap, position: tuple[float, float, float]) -> None:
    """Place the levels for a camera at `position` (or the locked viewer); plan the uploads."""
    cfg = clip.config
    position = clip.viewer if clip.viewer is not None else position
    clip.viewer_used = tuple(float(v) for v in position)  # type: ignore[assignment]
    clip.placement = place_levels(cfg, camera_cells(clip, position))
    if len(clip.uploaded) != cfg.levels:
        clip.uploaded = [None] * cfg.levels
    size = cfg.texture_size
    clip.pending = []
    for lvl in range(cfg.levels):
        ox, oz = clip.placement.origins[lvl]
        window = (int(ox) >> lvl, int(oz) >> lvl)
        plan = plan_update(clip.uploaded[lvl], window, size)
        if clip.uploaded[lvl] is not None:
            plan += _dirty_uploads(clip.dirty, window, lvl, size)
        clip.pending.append(plan)


def _dirty_uploads(dirty: list[tuple[int, int, int, int]], window: tuple[int, int], lvl: int,
                   size: int) -> list[Upload]:
    """Uploads re-fetching the part of level `lvl`'s window that changed source regions cover."""
    out: list[Upload] = []
    step = 1 << lvl
    for x0, z0, x1, z1 in dirty:
        ax, az = max(window[0], x0 // step), max(window[1], z0 // step)
        bx = min(window[0] + size, -(-x1 // step))
        bz = min(window[1] + size, -(-z1 // step))
        if ax < bx and az < bz:
            out += split_wrap(ax, az, bx - ax, bz - az, size)
    return out


def mark_changed(clip: Clipmap, regions: list[tuple[int, int, int, int]]) -> None:
    """Re-fetch these source regions (x0, z0, x1, z1 in grid cells) at the next upload.

    Regions are in the source's own cells; a source that mirrors itself outside the world
    must list the mirrored copies too (the world store's view does not mirror).
    """
    if all(u is None for u in clip.uploaded):
        return  # nothing uploaded yet (or no GL): the first upload fetches everything anyway
    clip.dirty.extend(regions)
    if clip.placement is not None:  # re-plan now so this tick's uploads include them
        for lvl, origin in enumerate(clip.placement.origins):
            if clip.uploaded[lvl] is not None:
                window = (int(origin[0]) >> lvl, int(origin[1]) >> lvl)
                clip.pending[lvl] += _dirty_uploads(regions, window, lvl,
                                                    clip.config.texture_size)


def invalidate(clip: Clipmap) -> None:
    """Forget what the level textures hold, so the next frame uploads every level in full
    (after the source's data changed, e.g. streamed blocks arrived)."""
    clip.uploaded = [None] * clip.config.levels
    if clip.placement is not None:
        size = clip.config.texture_size
        clip.pending = [plan_update(None, (int(o[0]) >> lvl, int(o[1]) >> lvl), size)
                        for lvl, o in enumerate(clip.placement.origins)]


class ClipmapSystem(System):
    """Places the clipmap levels under the first camera every tick."""

    name = "clipmap"
    phase = Phase.SIM
    reads = (Camera,)
    writes = (Clipmap,)
    after: tuple[str, ...] = ("camera",)

    def run(self, app: App, dt: float) -> None:
        """Update placement and planned uploads of every clipmap."""
        cams = esper.get_component(Camera)
        if not cams:
            return
        for _, clip in esper.get_component(Clipmap):
            update_clipmap(clip, cams[0][1].position)
            revision = getattr(clip.source, "revision", None)
            if revision != clip.source_revision:  # streamed data changed under the levels
                if clip.source_revision is not None:
                    changed = getattr(clip.source, "changed_regions", None)
                    regions = changed(clip.source_revision) if changed else None
                    if regions is None:  # the source cannot say where: re-fetch everything
                        invalidate(clip)
                    else:
                        mark_changed(clip, regions)
                clip.source_revision = revision

    def state_hash(self, app: App) -> bytes | None:
        """The level origins of every clipmap."""
        clips = esper.get_component(Clipmap)
        if not clips:
            return None
        return b"".join(c.placement.key() for _, c in clips if c.placement is not None)


