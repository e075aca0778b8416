"""Per-frame view data shared by render passes: matrices, camera, sun."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import moderngl
from pyglm import glm

from engine.components import Camera, Sun
from engine.shadow_cascades import Cascade

if TYPE_CHECKING:
    from engine.gpu.program import ReloadableProgram

__all__ = ["FrameData", "frame_data", "jitter_frame", "halton", "JITTER_PHASES"]

JITTER_PHASES = 8  # sub-pixel offsets a jittered projection cycles through (Halton 2, 3)


@dataclass(slots=True)
class FrameData:
    """Matrices and lighting inputs of one frame, computed once and read by every pass."""

    view: glm.mat4
    proj: glm.mat4
    view_proj: glm.mat4
    inv_view_proj: glm.mat4
    camera_pos: glm.vec3
    sun_dir: glm.vec3
    sun_color: glm.vec3
    size: tuple[int, int]
    time: float
    forward: glm.vec3 | None = None  # unit view direction
    fov_deg: float = 60.0
    near: float = 0.5
    far: float = 4000.0
    cascades: list[Cascade] = field(default_factory=list)  # shadow cascades
    light_dir: glm.vec3 | None = None  # towards the light that casts shadows: the sun by day,
    # the moon at night
    light_color: glm.vec3 | None = None  # its colour and strength at the ground (the sky's
    # transmittance)
    sky: object = None  # the sky's per-frame state (systems.sky.SkyFrame)
    jitter: tuple[float, float] = (0.0, 0.0)  # sub-pixel offset of the projection, pixels
    steady_view_proj: glm.mat4 | None = None  # view_proj without the jitter (reprojection)

    def apply(self, program: moderngl.Program | ReloadableProgram) -> None:
        """Set the standard `u_*` uniforms that `program` declares."""
        values: dict[str, float | glm.vec2 | glm.vec3 | glm.mat4 | None] = {
            "u_view": self.view, "u_proj": self.proj, "u_view_proj": self.view_proj,
            "u_inv_view_proj": self.inv_view_proj, "u_camera_pos": self.camera_pos,
            "u_sun_dir": self.sun_dir, "u_sun_color": self.sun_color,
            "u_resolution": glm.vec2(*self.size), "u_time": self.time,
            "u_light_dir": self.light_dir if self.light_dir is not None else self.sun_dir,
            "u_light_color": self.light_color if self.light_color is not None else self.sun_color,
        }
        for name, value in values.items():
            uniform = program.get(name, None)
            if not isinstance(uniform, moderngl.Uniform):
                continue
            if value is None:
                continue
            if isinstance(value, float):
                uniform.value = value
            else:
                uniform.write(value)


def jitter_frame(frame: FrameData, offset: tuple[float, float]) -> None:
    """Shift `frame`'s projection by `offset` pixels (temporal anti-aliasing's sub-pixel
    jitter): proj, view_proj and inv_view_proj change, steady_view_proj keeps the unshifted."""
    w, h = frame.size
    frame.steady_view_proj = frame.view_proj
    shift = glm.translate(glm.mat4(1.0), glm.vec3(2.0 * offset[0] / max(1, w),
                                                  2.0 * offset[1] / max(1, h), 0.0))
    frame.proj = cast(glm.mat4, shift * frame.proj)
    frame.view_proj = cast(glm.mat4, frame.proj * frame.view)
    frame.inv_view_proj = cast(glm.mat4, glm.inverse(frame.view_proj))
    frame.jitter = (float(offset[0]), float(offset[1]))


def halton(index: int, base: int) -> float:
    """The `index`-th element (from 1) of the Halton sequence in `base`, in [0, 1)."""
    f, r = 1.0, 0.0
    while index > 0:
        f /= base
        r += f * (index % base)
        index //= base
    return r


def frame_data(camera: Camera, sun: Sun | None, size: tuple[int, int], time: float) -> FrameData:
    """Compute the frame's matrices from a camera and a sun (the sky fills in the light)."""
    pos = glm.vec3(*camera.position)
    fwd = glm.vec3(*camera.forward())
    view = glm.lookAt(pos, pos + fwd, glm.vec3(0, 1, 0))
    proj = glm.perspective(math.radians(camera.fov_deg), size[0] / max(1, size[1]),
                           camera.near, camera.far)
    vp = cast(glm.mat4, proj * view)  # pyglm's stubs type mat4 products as mat4x2
    if sun is not None:
        sun_dir = glm.normalize(glm.vec3(*sun.direction()))
        colour = glm.vec3(*sun.color) * sun.intensity
    else:
        sun_dir, colour = glm.vec3(0, 1, 0), glm.vec3(1)
    return FrameData(view, proj, vp, cast(glm.mat4, glm.inverse(vp)), pos, sun_dir, colour, size, time,
                     forward=fwd, fov_deg=camera.fov_deg, near=camera.near, far=camera.far)
