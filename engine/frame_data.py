"""Per-frame view data shared by render passes: matrices, camera, sun."""

from __future__ import annotations

import math
from dataclasses import dataclass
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
    light_view_proj: Any = None  # orthographic sun camera around the viewer (shadow map)

    def apply(self, program: Any) -> None:
        """Set the standard `u_*` uniforms that `program` declares."""
        values = {
            "u_view": self.view, "u_proj": self.proj, "u_view_proj": self.view_proj,
            "u_inv_view_proj": self.inv_view_proj, "u_camera_pos": self.camera_pos,
            "u_sun_dir": self.sun_dir, "u_sun_color": self.sun_color,
            "u_resolution": glm.vec2(*self.size), "u_time": self.time,
            "u_light_view_proj": self.light_view_proj,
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


def frame_data(camera: Camera, sun: Sun | None, size: tuple[int, int], time: float,
               shadow_radius: float = 0.0, shadow_texels: int = 2048) -> FrameData:
    """Compute the frame's matrices from a camera and a sun.

    With `shadow_radius` > 0 the frame also gets an orthographic sun camera
    covering a sphere of that radius centred ahead of the viewer, snapped to
    whole shadow-map texels so shadows do not shimmer as the camera moves.
    """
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
    light = light_matrix(pos + fwd * shadow_radius * 0.5, sun_dir, shadow_radius, shadow_texels) \
        if shadow_radius > 0 else None
    return FrameData(view, proj, vp, glm.inverse(vp), pos, sun_dir, colour, size, time, light)


def light_matrix(centre: Any, sun_dir: Any, radius: float, texels: int = 2048) -> Any:
    """Orthographic view-projection of the sun looking at `centre`, covering `radius` metres."""
    up = glm.vec3(0, 1, 0) if abs(sun_dir.y) < 0.99 else glm.vec3(1, 0, 0)
    view = glm.lookAt(glm.vec3(0), -sun_dir, up)
    texel = 2.0 * radius / texels
    c = view * glm.vec4(centre, 1.0)  # type: ignore[call-overload]
    snapped = glm.vec3(math.floor(c.x / texel) * texel, math.floor(c.y / texel) * texel, c.z)
    proj = glm.ortho(snapped.x - radius, snapped.x + radius, snapped.y - radius,
                     snapped.y + radius, -snapped.z - 4 * radius, -snapped.z + 4 * radius)
    return proj * view
