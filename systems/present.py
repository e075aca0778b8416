"""The present feature: execute the compiled frame graph, then show its output.

The `present` pass samples the graph's output and, with a window, draws it to the
default framebuffer; the system then swaps the buffers. Headless, the pass draws
nothing and the caller reads the output texture back.
"""

from __future__ import annotations

from typing import Any

import moderngl

from engine.app import App
from engine.frame_data import FrameData
from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import Stage
from engine.schedule import Phase, System

__all__ = ["PresentSystem", "Window", "present"]


class Window:
    """Resource interface of a window: its screen framebuffer, size and a buffer swap."""

    screen: Any
    size: tuple[int, int]

    def swap(self) -> None:
        """Show the frame just drawn."""


class PresentSystem(System):
    """Runs every pass of the compiled graph once per frame, then swaps the window."""

    name = "present"
    phase = Phase.RENDER
    reads = (FrameData, Window)
    after = ("view",)

    def __init__(self) -> None:
        self.window: Window | None = None
        self.blit: FullscreenProgram | None = None

    def setup(self, app: App) -> None:
        """Find the window (none when headless)."""
        self.window = app.resources.get(Window)

    def prepare(self, gl: moderngl.Context) -> None:
        """The blit program, when there is a window to draw to."""
        if self.window is not None:
            self.blit = FullscreenProgram(gl, "common/blit.frag")

    def draw(self, ctx: PassContext) -> None:
        """Draw the output texture to the window's framebuffer."""
        if self.blit is None or self.window is None:
            return
        self.window.screen.use()
        self.window.screen.viewport = (0, 0, *self.window.size)
        (source,) = ctx.units
        self.blit.draw(ctx, aliases={source: "t_source"})

    def teardown(self, app: App) -> None:
        """Free the blit program."""
        if self.blit is not None:
            self.blit.release()
            self.blit = None

    def run(self, app: App, dt: float) -> None:
        """Execute the graph; with a window, swap buffers."""
        if app.runtime is None:
            return
        app.execute_graph(app.resources.get(FrameData))
        if self.window is not None:
            self.window.swap()


def present(app: App) -> None:
    """Feature: the present system and its side-effect pass reading the graph's output."""
    system = app.add_system(PresentSystem())
    assert isinstance(system, PresentSystem)
    app.graph.add_pass("present", system.draw, stage=Stage.PRESENT, reads=(app.graph.output,),
                       side_effect=True, prepare=system.prepare)
