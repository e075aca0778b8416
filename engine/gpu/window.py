"""A GLFW window with a GL 3.3 core context; keyboard and mouse become input events."""

from __future__ import annotations

from typing import Any

import moderngl

from engine.errors import DeviceUnavailable
from engine.gpu.context import GL_REQUIRE, has_display
from engine.input import QueuedInput, key, move

__all__ = ["GlfwWindow"]

_KEYS = {"W", "A", "S", "D", "Q", "E", "F1", "F2"}


class GlfwWindow:
    """A window whose key and mouse callbacks push events into a QueuedInput."""

    def __init__(self, size: tuple[int, int], title: str, events: QueuedInput) -> None:
        if not has_display():
            raise DeviceUnavailable("no display to open a window on: set DISPLAY, run under "
                                    "xvfb-run, or render headless with `terra render`")
        try:  # only a window needs GLFW (0.15 s to import): headless runs never load it
            import glfw
        except ImportError:  # pragma: no cover - depends on the install
            raise DeviceUnavailable("GLFW is missing: pip install glfw") from None
        if not glfw.init():
            raise DeviceUnavailable("GLFW could not start (no usable display); check DISPLAY "
                                    "or render headless with `terra render`")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, GL_REQUIRE // 100)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, GL_REQUIRE // 10 % 10)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        self.handle = glfw.create_window(size[0], size[1], title, None, None)
        if not self.handle:
            glfw.terminate()
            raise DeviceUnavailable("the display refused a GL 3.3 core window; install Mesa "
                                    "(apt-get install libgl1-mesa-dri) or update the GPU driver")
        glfw.make_context_current(self.handle)
        glfw.swap_interval(1)

        self.glfw = glfw
        self.gl = moderngl.create_context(require=GL_REQUIRE)
        self.screen = self.gl.detect_framebuffer()
        w, h = glfw.get_framebuffer_size(self.handle)
        self.size: tuple[int, int] = (int(w), int(h))
        self.events = events
        self._cursor: tuple[float, float] | None = None
        self.ui_mode = False  # True: the cursor is free for a menu, mouse motion is not look
        self.wheel = 0.0
        glfw.set_key_callback(self.handle, self._on_key)
        glfw.set_cursor_pos_callback(self.handle, self._on_cursor)
        glfw.set_scroll_callback(self.handle, self._on_scroll)
        glfw.set_input_mode(self.handle, glfw.CURSOR, glfw.CURSOR_DISABLED)

    def _on_key(self, win: Any, code: int, scancode: int, action: int, mods: int) -> None:
        """Turn a GLFW key callback into a key event."""
        glfw = self.glfw
        if code == glfw.KEY_ESCAPE and action == glfw.PRESS:
            glfw.set_window_should_close(win, True)
            return
        fkeys = {glfw.KEY_F1: "F1", glfw.KEY_F2: "F2"}
        name = "SHIFT" if code in (glfw.KEY_LEFT_SHIFT, glfw.KEY_RIGHT_SHIFT) else \
            fkeys.get(code) or (chr(code) if 32 < code < 127 else None)
        if name is None or (name not in _KEYS and name != "SHIFT") or action == glfw.REPEAT:
            return
        self.events.push(key(name, "press" if action == glfw.PRESS else "release"))

    def _on_cursor(self, win: Any, x: float, y: float) -> None:
        """Turn cursor motion into a move event."""
        if self._cursor is not None and not self.ui_mode:
            self.events.push(move(x - self._cursor[0], y - self._cursor[1]))
        self._cursor = (x, y)

    def _on_scroll(self, win: Any, dx: float, dy: float) -> None:
        """Collect the mouse wheel for a menu."""
        self.wheel += dy

    def set_ui_mode(self, on: bool) -> None:
        """Free the cursor for a menu (True) or capture it for mouse look (False)."""
        if on != self.ui_mode:
            self.ui_mode = on
            mode = self.glfw.CURSOR_NORMAL if on else self.glfw.CURSOR_DISABLED
            self.glfw.set_input_mode(self.handle, self.glfw.CURSOR, mode)

    def mouse(self) -> tuple[tuple[float, float], tuple[bool, bool, bool]]:
        """Cursor position (framebuffer pixels, top-left origin) and the three buttons."""
        glfw = self.glfw
        x, y = glfw.get_cursor_pos(self.handle)
        ww, wh = glfw.get_window_size(self.handle)
        sx, sy = self.size[0] / max(ww, 1), self.size[1] / max(wh, 1)
        buttons = tuple(glfw.get_mouse_button(self.handle, b) == glfw.PRESS for b in range(3))
        return (x * sx, y * sy), (buttons[0], buttons[1], buttons[2])

    def set_title(self, title: str) -> None:
        """Change the window's title."""
        self.glfw.set_window_title(self.handle, title)

    def should_close(self) -> bool:
        """True once the user closed the window (or pressed Escape)."""
        return bool(self.glfw.window_should_close(self.handle))

    def poll(self) -> tuple[int, int]:
        """Process window events; return the current framebuffer size."""
        self.glfw.poll_events()
        w, h = self.glfw.get_framebuffer_size(self.handle)
        self.size = (int(w), int(h))
        return self.size

    def swap(self) -> None:
        """Show the frame just drawn."""
        self.glfw.swap_buffers(self.handle)

    def close(self) -> None:
        """Destroy the window and stop GLFW."""
        self.glfw.destroy_window(self.handle)
        self.glfw.terminate()
