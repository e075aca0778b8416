"""Named viewpoints of the demo world: `spring`, `river`, `lake`, `overview`.

They follow from the world's recipe (the first river's spring and course, the lake it runs
into) and its heights, so they fit any seed. `terra render --camera NAME` starts there,
`terra cameras` lists them, and the `tour` input script flies through them in order.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import esper
import numpy as np

from engine.app import App
from engine.components import Camera, Sun
from engine.errors import TerraError
from engine.schedule import Phase, System
from systems.camera import GroundClamp

__all__ = ["CameraPose", "NamedCameras", "CAMERA_NAMES", "named_cameras", "look_at", "tour_pose",
           "place_camera",
           "CameraTour", "TOUR_ORDER"]

CAMERA_NAMES = ("spring", "river", "lake", "overview")


@dataclass(frozen=True, slots=True)
class CameraPose:
    """A viewpoint: position (metres), yaw and pitch (radians, as `Camera`), one line of help."""

    name: str
    position: tuple[float, float, float]
    yaw: float
    pitch: float
    help: str
    time_of_day: float | None = None  # the time the view is made for (the sunset), if any

    def apply(self, camera: Camera) -> None:
        """Put `camera` here."""
        camera.position, camera.yaw, camera.pitch = self.position, self.yaw, self.pitch

    def to_dict(self) -> dict[str, object]:
        """Plain data for JSON."""
        return {"name": self.name, "position": list(self.position), "yaw": self.yaw,
                "pitch": self.pitch, "help": self.help, "time_of_day": self.time_of_day}


@dataclass(slots=True)
class NamedCameras:
    """The scene's viewpoints by name (a resource)."""

    poses: dict[str, CameraPose]

    def get(self, name: str) -> CameraPose:
        """The pose called `name`; TerraError naming the known ones."""
        if name not in self.poses:
            raise TerraError(f"unknown camera {name!r} (known: {', '.join(self.poses) or 'none'})")
        return self.poses[name]


def look_at(name: str, eye: tuple[float, float, float], target: tuple[float, float, float],
            help: str) -> CameraPose:
    """The pose at `eye` looking at `target`."""
    d = np.asarray(target, float) - np.asarray(eye, float)
    d /= max(float(np.linalg.norm(d)), 1e-9)
    yaw = math.atan2(-d[0], -d[2])
    pitch = math.asin(max(-1.0, min(1.0, float(d[1]))))
    return CameraPose(name, tuple(float(v) for v in eye), yaw, pitch, help)  # type: ignore[arg-type]


def place_camera(camera: Camera, sun: Sun | None, position: Sequence[float] | None,
                 target: Sequence[float] | str | None) -> None:
    """Move `camera` to `position` (if given) and turn it towards `target`: a point, or
    `"sun"` (the sun's direction now); a target at the camera's own position is an error."""
    if position is not None:
        camera.position = tuple(float(v) for v in position)  # type: ignore[assignment]
    if target is None:
        return
    eye = np.asarray(camera.position, float)
    if isinstance(target, str):
        if target != "sun" or sun is None:
            raise TerraError(f"--look-at {target}: expected X,Y,Z or sun (with a sun in the scene)")
        point = eye + 1000.0 * np.asarray(sun.direction(), float)
    else:
        point = np.asarray(target, float)
    if float(np.linalg.norm(point - eye)) < 1e-3:
        raise TerraError(f"--look-at {','.join(f'{v:g}' for v in point)}: the camera is there; "
                         "look at another point")
    pose = look_at("", tuple(eye), tuple(point), "")
    camera.yaw, camera.pitch = pose.yaw, pose.pitch


def named_cameras(course: np.ndarray, lake: tuple[float, float, float],
                  height_at: Callable[[float, float], float], sea_level: float) -> NamedCameras:
    """Viewpoints from the river's course (k x 2 world x, z from spring to mouth), the lake it
    runs into (world x, z, radius in metres) and the ground's height."""
    if len(course) < 2:
        raise TerraError("the world has no river: no named cameras")

    def ground(x: float, z: float) -> float:
        return max(float(height_at(x, z)), sea_level)

    def at(p: np.ndarray, up: float) -> tuple[float, float, float]:
        return (float(p[0]), ground(float(p[0]), float(p[1])) + up, float(p[1]))

    spring, mouth = course[0], course[-1]
    ahead = course[min(len(course) - 1, max(1, len(course) // 8))]
    back = spring - (ahead - spring) / max(np.linalg.norm(ahead - spring), 1e-6) * 30.0
    mid = course[len(course) // 2]
    along = course[min(len(course) - 1, len(course) // 2 + 3)] - course[len(course) // 2 - 3]
    side = np.array([-along[1], along[0]]) / max(float(np.linalg.norm(along)), 1e-6)
    lx, lz, radius = lake
    centre = np.array([lx, lz])
    inflow = course[max(0, len(course) - len(course) // 6)]
    away = (inflow - centre) / max(float(np.linalg.norm(inflow - centre)), 1e-6)
    shore = centre + away * radius * 1.3
    top = (spring + mouth) / 2.0
    poses = [
        look_at("spring", at(back, 18.0), at(ahead, 0.0), "the river's spring, looking downstream"),
        look_at("river", at(mid + side * 30.0, 14.0), at(mid, 0.0), "the middle of the river"),
        look_at("lake", at(shore, 40.0), at(centre, 0.0),
                "the shore of the lake the river runs into"),
        look_at("overview", at(top - (mouth - spring) * 0.6, 260.0), at(top, 0.0),
                "high above, the river from its spring to the lake"),
    ]
    return NamedCameras({p.name: p for p in poses})


TOUR_ORDER = ("overview", "spring", "river", "lake", "overview")
TOUR_LEG_S = 6.0  # seconds from one viewpoint to the next


def tour_pose(cameras: NamedCameras, t: float, order: tuple[str, ...] = TOUR_ORDER,
              leg: float = TOUR_LEG_S) -> tuple[tuple[float, float, float], float, float]:
    """Position, yaw and pitch `t` seconds into the tour through `order` (eased legs; the
    last pose is held at the end)."""
    poses = [cameras.get(n) for n in order]
    k = min(int(t // leg), len(poses) - 2)
    u = min(max(t / leg - k, 0.0), 1.0)
    u = u * u * (3.0 - 2.0 * u)
    a, b = poses[k], poses[k + 1]
    pos = tuple(pa + (pb - pa) * u for pa, pb in zip(a.position, b.position, strict=True))
    dyaw = (b.yaw - a.yaw + math.pi) % (2.0 * math.pi) - math.pi
    return pos, a.yaw + dyaw * u, a.pitch + (b.pitch - a.pitch) * u  # type: ignore[return-value]


class CameraTour(System):
    """Flies the camera through the named viewpoints (the `tour` script), by the sim clock."""

    name = "tour"
    phase = Phase.SIM
    reads = (NamedCameras, GroundClamp)
    writes = (Camera,)
    after = ("camera",)
    before = ("streaming", "clipmap", "follow_river")  # what follows the camera sees the tour

    def run(self, app: App, dt: float) -> None:
        """Put the camera where the tour is now."""
        cameras = app.resources.get(NamedCameras)
        cams = esper.get_component(Camera)
        if cameras is None or not cams:
            return
        pos, yaw, pitch = tour_pose(cameras, app.clock.time)
        clamp = app.resources.get(GroundClamp)
        if clamp is not None:  # between viewpoints the straight line may cut through a hill
            floor = float(clamp.height_at(pos[0], pos[2])) + 3.0 * clamp.clearance
            pos = (pos[0], max(pos[1], floor), pos[2])
        cam = cams[0][1]
        cam.position, cam.yaw, cam.pitch = pos, yaw, pitch
