"""The view system: the frame's matrices, its light (sun or moon) and the shadow cascades
in `FrameData`."""

from __future__ import annotations

from typing import Any

import esper

from engine.app import App
from engine.components import Camera, Sun
from engine.frame_data import JITTER_PHASES, FrameData, frame_data, halton, jitter_frame
from engine.schedule import Phase, System
from engine.shadow_cascades import CascadeCache
from systems.antialias import AntialiasSettings
from systems.shadow import SHADOW_MAP, ShadowCasters, ShadowSettings
from systems.sky import SkySettings, sky_light

__all__ = ["ViewSystem"]


class ViewSystem(System):
    """Computes `FrameData` from the first camera and sun once per frame: matrices, the
    light through the atmosphere, and which shadow cascades to redraw."""

    name = "view"
    phase = Phase.RENDER
    reads = (Camera, Sun, ShadowSettings, ShadowCasters, SkySettings, AntialiasSettings)
    writes = (FrameData,)
    before = ("present",)

    def __init__(self) -> None:
        self.cascades = CascadeCache()
        self._atlas: Any = None
        self._shadow_key: Any = None
        self._frames = 0  # frames computed: the jitter's phase

    def run(self, app: App, dt: float) -> None:
        """Store this frame's FrameData in app.resources."""
        cams = esper.get_component(Camera)
        if not cams:
            return
        camera = cams[0][1]
        suns = esper.get_component(Sun)
        sun = suns[0][1] if suns else None
        frame = frame_data(camera, sun, app.scene_size, app.clock.time)
        self._frames += 1
        aa = app.resources.get(AntialiasSettings)
        if aa is not None and aa.method == "taa":  # temporal AA: a sub-pixel offset a frame
            k = (self._frames - 1) % JITTER_PHASES + 1
            jitter_frame(frame, (halton(k, 2) - 0.5, halton(k, 3) - 0.5))
        sky = app.resources.get(SkySettings)
        if sky is not None:  # without a sun entity: a default one standing still
            frame.light_dir, frame.light_color, frame.sky = sky_light(
                sun if sun is not None else Sun(day_length_s=0.0), sky, camera.position[1])
        shadow = app.resources.get(ShadowSettings)
        if shadow is not None and shadow.enabled:
            self._check_atlas(app, shadow)
            casters = app.resources.get(ShadowCasters)
            light = frame.light_dir if frame.light_dir is not None else frame.sun_dir
            frame.cascades = self.cascades.update(
                frame.camera_pos, frame.forward, camera.fov_deg,
                frame.size[0] / max(1, frame.size[1]), camera.near, light, shadow.cascades,
                shadow.resolution, min(shadow.distance, camera.far), shadow.split_lambda,
                shadow.sun_step_deg, casters.version() if casters else 0)
        app.resources[FrameData] = frame

    def _check_atlas(self, app: App, shadow: ShadowSettings) -> None:
        """Forget the kept tiles when the atlas was (re)allocated or its layout changed."""
        runtime = getattr(app, "runtime", None)
        atlas = None
        if runtime is not None and SHADOW_MAP in runtime.compiled.resources:
            atlas = runtime.texture(SHADOW_MAP)
        key = (shadow.cascades, shadow.resolution, shadow.distance, shadow.split_lambda)
        if atlas is not self._atlas or key != self._shadow_key:
            self.cascades.invalidate()
            self._atlas, self._shadow_key = atlas, key
