"""The present system: execute the compiled frame graph, then show its output.

The `present` pass samples the graph's output and, with a window, draws it
to the default framebuffer; the system then swaps the buffers. Headless, the
pass draws nothing and the caller reads the output texture back.
"""

from __future__ import annotations

from typing import Any

from engine.gpu.fullscreen import FullscreenProgram
from engine.schedule import Phase, System
from engine.frame_data import FrameData

__all__ = ["PresentSystem", "Window"]


class Window:
    """Resource interface of a window: its screen framebuffer, size and a buffer swap."""

    screen: Any
    size: tuple[int, int]

    def swap(self) -> None:
        """Show the frame just drawn."""


class PresentSystem(System):
    """Runs every pass of the compiled graph once per frame and presents the output."""

    name = "present"
    phase = Phase.RENDER
    after = ("post",)

    def setup(self, app: Any) -> None:
        """Declare the present pass; build its blit program when a window exists."""
        self.window = app.resources.get(Window)
        self.blit = None
        if app.gl is not None and self.window is not None:
            self.blit = FullscreenProgram(app.gl, "common/blit.frag")
        app.graph.add_pass("present", self.draw, reads=(app.graph.output,), side_effect=True)

    def draw(self, ctx: Any) -> None:
        """Draw the output texture to the window's framebuffer."""
        if self.blit is None or self.window is None:
            return
        self.window.screen.use()
        self.window.screen.viewport = (0, 0, *self.window.size)
        self.blit.draw_source(ctx)

    def teardown(self, app: Any) -> None:
        """Free the blit program."""
        if self.blit is not None:
            self.blit.release()

    def run(self, app: Any, dt: float) -> None:
        """Execute the graph; with a window, swap buffers."""
        if app.runtime is None:
            return
        app.execute_graph(app.resources.get(FrameData))
        if self.window is not None:
            self.window.swap()
