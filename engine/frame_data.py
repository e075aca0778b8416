"""Per-frame view data shared by render passes: matrices, camera, sun."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pyglm import glm

from engine.components import Camera, Sun

__all__ = ["FrameData", "frame_data"]


@dataclass(slots=True)
class FrameData:
    """Matrices and lighting inputs of one frame, computed once and read by every pass."""

    view: Any
    proj: Any
    view_proj: Any
    inv_view_proj: Any
    camera_pos: Any
    sun_dir: Any
    sun_color: Any
    size: tuple[int, int]
    time: float
    forward: Any = None  # unit view direction
    fov_deg: float = 60.0
    near: float = 0.5
    far: float = 4000.0
    cascades: list[Any] = field(default_factory=list)  # shadow cascades (engine.shadow_cascades)
    light_dir: Any = None  # towards the light that casts shadows: the sun by day, the moon at night
    light_color: Any = None  # its colour and strength at the ground (the sky's transmittance)
    sky: Any = None  # the sky's per-frame state (systems.sky)

    def apply(self, program: Any) -> None:
        """Set the standard `u_*` uniforms that `program` declares."""
        values = {
            "u_view": self.view, "u_proj": self.proj, "u_view_proj": self.view_proj,
            "u_inv_view_proj": self.inv_view_proj, "u_camera_pos": self.camera_pos,
            "u_sun_dir": self.sun_dir, "u_sun_color": self.sun_color,
            "u_resolution": glm.vec2(*self.size), "u_time": self.time,
            "u_light_dir": self.light_dir if self.light_dir is not None else self.sun_dir,
            "u_light_color": self.light_color if self.light_color is not None else self.sun_color,
        }
        for name, value in values.items():
            uniform = program.get(name, None)
            if uniform is None:
                continue
            if value is None:
                continue
            if isinstance(value, float):
                uniform.value = value
            else:
                uniform.write(value)


def frame_data(camera: Camera, sun: Sun | None, size: tuple[int, int], time: float) -> FrameData:
    """Compute the frame's matrices from a camera and a sun (the sky fills in the light)."""
    pos = glm.vec3(*camera.position)
    fwd = glm.vec3(*camera.forward())
    view = glm.lookAt(pos, pos + fwd, glm.vec3(0, 1, 0))
    proj = glm.perspective(math.radians(camera.fov_deg), size[0] / max(1, size[1]),
                           camera.near, camera.far)
    vp = proj * view
    if sun is not None:
        sun_dir = glm.normalize(glm.vec3(*sun.direction()))
        colour = glm.vec3(*sun.color) * sun.intensity
    else:
        sun_dir, colour = glm.vec3(0, 1, 0), glm.vec3(1)
    return FrameData(view, proj, vp, glm.inverse(vp), pos, sun_dir, colour, size, time,
                     forward=fwd, fov_deg=camera.fov_deg, near=camera.near, far=camera.far)
