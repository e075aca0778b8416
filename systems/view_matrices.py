"""The view system: the frame's matrices (camera, sun, shadow light) in `FrameData`."""

from __future__ import annotations

from typing import Any

import esper

from engine.components import Camera, Sun
from engine.frame_data import FrameData, frame_data
from engine.schedule import Phase, System
from systems.shadow import ShadowSettings

__all__ = ["ViewSystem"]


class ViewSystem(System):
    """Computes `FrameData` from the first camera and sun once per frame."""

    name = "view"
    phase = Phase.RENDER
    reads = (Camera, Sun, ShadowSettings)
    writes = (FrameData,)
    before = ("present",)

    def run(self, app: Any, dt: float) -> None:
        """Store this frame's FrameData in app.resources."""
        cams = esper.get_component(Camera)
        if not cams:
            return
        suns = esper.get_component(Sun)
        shadow = app.resources.get(ShadowSettings)
        if shadow is not None and not shadow.enabled:
            shadow = None
        app.resources[FrameData] = frame_data(cams[0][1], suns[0][1] if suns else None,
                                              app.output_size, app.clock.time,
                                              shadow.radius if shadow else 0.0,
                                              shadow.resolution if shadow else 2048)
