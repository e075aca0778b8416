"""The post chain: effects that each read the previous stage and write the next.

Effects are appended with `PostChain.add(name, fragment, fmt)`; the chain wires
them so no effect names its neighbour, and tone mapping always comes last and
writes the graph's output `ldr`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.resources import Target
from engine.schedule import Phase, System
from engine.view import FrameData

__all__ = ["PostSystem", "PostEffect"]


@dataclass
class PostEffect:
    """One full-screen effect in the chain; `uniforms` are set every frame."""

    name: str
    fragment: str
    format: str = "rgba16f"
    uniforms: dict[str, Any] = field(default_factory=dict)
    enabled: bool = True


class PostSystem(System):
    """Declares one pass per enabled effect, HDR in, tone-mapped `ldr` out."""

    name = "post"
    phase = Phase.RENDER
    after = ("lighting",)

    def __init__(self, exposure: float = 1.0) -> None:
        self.effects: list[PostEffect] = []
        self.tonemap = PostEffect("tonemap", "post/tonemap.frag", "rgba8",
                                  {"u_exposure": exposure})

    def setup(self, app: Any) -> None:
        """Wire the chain from `hdr` to `ldr`."""
        self.programs: dict[str, FullscreenProgram] = {}
        source = "hdr"
        chain = [e for e in self.effects if e.enabled] + [self.tonemap]
        for i, effect in enumerate(chain):
            last = i == len(chain) - 1
            out = "ldr" if last else f"post.{effect.name}"
            if app.gl is not None:
                self.programs[effect.name] = FullscreenProgram(app.gl, effect.fragment)
            app.graph.add_pass(
                f"post.{effect.name}", lambda ctx, e=effect: self.draw(app, ctx, e),
                reads=(source,), writes=(Target(out, effect.format, clear=None),),
            )
            source = out

    def draw(self, app: Any, ctx: Any, effect: PostEffect) -> None:
        """Run one effect over the whole target; its shader samples its input as `t_source`."""
        program = self.programs.get(effect.name)
        if program is None:
            return
        ctx.frame = app.resources.get(FrameData)
        source = next(iter(ctx.units))
        program.draw(ctx, aliases={source: "t_source"}, **effect.uniforms)
