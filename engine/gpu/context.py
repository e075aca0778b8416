"""OpenGL contexts: a GLFW window when there is a display, headless EGL otherwise.

Render code takes a `moderngl.Context` and never knows which kind it got.
Failures raise `DeviceUnavailable` with the fix in one sentence.
"""

from __future__ import annotations

import os
from typing import Any

import moderngl

from engine.errors import DeviceUnavailable

__all__ = ["create_headless_context", "has_display", "GL_REQUIRE", "SOFTWARE_RENDERERS"]

# GL_RENDERER names of Mesa's CPU rasterizers (lower case): no GPU behind the context
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "lavapipe")

GL_REQUIRE = 330


def has_display() -> bool:
    """True when a window could be opened (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def create_headless_context() -> Any:
    """Make a standalone GL 3.3+ core context through EGL (Mesa llvmpipe without a GPU)."""
    try:
        return moderngl.create_standalone_context(require=GL_REQUIRE, backend="egl")  # type: ignore[arg-type]
    except Exception as exc:  # moderngl raises plain Exception for missing EGL
        raise DeviceUnavailable(
            "no headless OpenGL 3.3 context could be made through EGL "
            f"({exc}); install Mesa's EGL driver: apt-get install libegl1 libgl1-mesa-dri"
        ) from exc
