"""The post chain: effects that each read the previous stage and write the next.

Effects are added with `PostSystem.add_effect(app, effect)`; the chain wires
them so no effect names its neighbour (each shader samples its input as
`t_source`), and tone mapping always comes last and writes the graph's
output `ldr`. An effect added by a mod belongs to it: if its shader fails or
the mod is dropped, the chain is rebuilt without it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from engine.gpu.fullscreen import FullscreenProgram
from engine.gpu.resources import Target
from engine.schedule import Phase, System
from engine.frame_data import FrameData

__all__ = ["PostSystem", "PostEffect"]


@dataclass
class PostEffect:
    """One full-screen effect in the chain; `uniforms` are set every frame."""

    name: str
    fragment: str
    format: str = "rgba16f"
    uniforms: dict[str, Any] = field(default_factory=dict)
    enabled: bool = True
    owner: str | None = None


class PostSystem(System):
    """Declares one pass per enabled effect, HDR in, tone-mapped `ldr` out."""

    name = "post"
    phase = Phase.RENDER
    after = ("lighting",)

    def __init__(self, exposure: float = 1.0) -> None:
        self.effects: list[PostEffect] = []
        self.tonemap = PostEffect("tonemap", "post/tonemap.frag", "rgba8",
                                  {"u_exposure": exposure})
        self.programs: dict[str, FullscreenProgram] = {}
        self.pass_names: list[str] = []

    def add_effect(self, app: Any, effect: PostEffect) -> PostEffect:
        """Append an effect before tone mapping; it belongs to the mod registering now."""
        effect.owner = app.registering
        self.effects.append(effect)
        return effect

    def setup(self, app: Any) -> None:
        """Build the effects' programs and wire the chain from `hdr` to `ldr`."""
        failed = []
        for effect in [*self.effects, self.tonemap]:
            if app.gl is None or effect.name in self.programs:
                continue
            try:
                self.programs[effect.name] = FullscreenProgram(app.gl, effect.fragment)
            except Exception as exc:
                if effect.owner is None:
                    raise
                failed.append((effect, exc))
        self.declare(app)
        for effect, exc in failed:
            app.drop_mod(effect.owner, f"post effect {effect.name!r}", f"{type(exc).__name__}: {exc}")

    def declare(self, app: Any) -> None:
        """(Re)declare one pass per live effect, each reading the previous stage."""
        for name in self.pass_names:
            app.graph.remove_pass(name)
        chain = [e for e in self.effects if e.enabled and e.owner not in app.dropped
                 and (app.gl is None or e.name in self.programs)] + [self.tonemap]
        self.pass_names = []
        source = "hdr"
        for i, effect in enumerate(chain):
            out = "ldr" if i == len(chain) - 1 else f"post.{effect.name}"
            decl = app.graph.add_pass(
                f"post.{effect.name}", lambda ctx, e=effect: self.draw(app, ctx, e),
                reads=(source,), writes=(Target(out, effect.format, clear=None),),
                owner=effect.owner,
            )
            self.pass_names.append(decl.name)
            source = out

    def mod_dropped(self, app: Any, mod: str) -> None:
        """Rewire the chain without the dropped mod's effects."""
        if any(e.owner == mod for e in self.effects):
            self.declare(app)

    def draw(self, app: Any, ctx: Any, effect: PostEffect) -> None:
        """Run one effect over the whole target; its shader samples its input as `t_source`."""
        program = self.programs.get(effect.name)
        if program is None:
            return
        ctx.frame = app.resources.get(FrameData)
        program.draw_source(ctx, **effect.uniforms)

    def teardown(self, app: Any) -> None:
        """Free the effects' programs."""
        for program in self.programs.values():
            program.release()
        self.programs.clear()
