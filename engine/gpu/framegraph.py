"""Frame graph: passes declare stages, the resources they read and write, and their state.

A pass is declared with `add_pass(name, execute, stage=..., reads=..., writes=...)`:
`writes` holds `Target`s and `Buffer`s the pass creates (cleared, then drawn) and
`Write`s (or bare names) of resources it draws onto; `reads` holds the names (or
`Read`s) of the textures and buffers it samples. Drawing onto a resource makes its next
version (`hdr` -> `hdr#2`); a pass that reads a resource and writes it reads the
previous version and writes the next one into a fresh texture (ping-pong), so effects
chain through one name without knowing their neighbours.

Passes run stage by stage (`Stage`); inside a stage, passes of different features that
touch one resource (one of them writing it) run in the order of their `slot`, `priority`
and feature name (`Slot`), so effects compose without naming each other. `after`/`before`
order passes of one feature (naming another feature's pass is an error); a resource's
creator runs before its other users; remaining ties are broken by pass name, so nothing
depends on the order in which features were declared. Two writers of one resource in one
feature and stage with no order between them are an error (unless both are
`commutative`), and so is a reader in a writer's stage with no order to it.

Declaring a pass returns its `PassDecl`, whose `outputs` are typed handles of what it
creates and draws onto; the callback gets a `PassContext` that reaches only declared
resources.

The data classes live in `engine.gpu.graph_types` (re-exported here) and compiling in
`engine.gpu.graph_compile`; compiling needs no GPU; `engine.gpu.graph_runtime` allocates
and executes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import moderngl

from engine.gpu.graph_compile import compile_graph
from engine.gpu.graph_types import (
    CompiledGraph,
    Imported,
    PassDecl,
    PassIO,
    Physical,
    ResourceInfo,
)
from engine.gpu.resources import (
    FORMATS,
    FULLSCREEN,
    Buffer,
    BufferHandle,
    FrameGraphError,
    Handle,
    PassState,
    Read,
    Slot,
    Stage,
    Target,
    TextureHandle,
    Write,
)

if TYPE_CHECKING:
    from engine.gpu.pass_context import PassContext

__all__ = ["FrameGraph", "PassDecl", "Imported", "CompiledGraph", "ResourceInfo", "Physical",
           "PassIO"]


class FrameGraph:
    """Declared passes and imported resources; `compile()` turns them into a CompiledGraph."""

    def __init__(self) -> None:
        self.passes: list[PassDecl] = []
        self.imports: dict[str, Imported] = {}
        self.output = "ldr"
        self.registering: str | None = None  # mod whose registration is running
        self.disabled_features: set[str] = set()
        # False: every texture version keeps its own allocation, so any of them can be read
        # back after the frame (tests, debugging); True lets disjoint lifetimes share one
        self.aliasing = True
        # the scene's size over the output's (graphics.render_scale): see Relative
        self.render_scale = 1.0

    def add_pass(
        self,
        name: str,
        execute: Callable[[PassContext], None],
        *,
        stage: Stage,
        slot: int = Slot.DEFAULT,
        priority: int = 0,
        reads: Sequence[str | Read | Handle] = (),
        writes: Sequence[str | Target | Buffer | Write | Handle] = (),
        after: Sequence[str] = (),
        before: Sequence[str] = (),
        state: PassState = FULLSCREEN,
        side_effect: bool = False,
        owner: str | None = None,
        feature: str | tuple[str, ...] | None = None,
        prepare: Callable[[moderngl.Context], None] | None = None,
    ) -> PassDecl:
        """Declare a pass in `stage` at `slot` (+ `priority`); `reads` holds handles (or
        `Read`s) of what it samples, `writes` created `Target`/`Buffer`s and handles (or
        `Write`s) of resources it draws onto. The returned declaration's `outputs` are the
        handles of what it writes.

        `after`/`before` name passes of the same feature only; `owner` names the mod the
        pass belongs to (default: the mod registering now); `feature` the settings group
        (or groups) whose `enabled` switch culls it; `prepare(gl)` builds its GL objects
        once before it first runs.
        """
        if any(p.name == name for p in self.passes):
            raise FrameGraphError(f"pass {name!r} is declared twice", passes=(name,))
        if not isinstance(stage, Stage):
            raise FrameGraphError(f"pass {name!r}: stage must be a Stage, got {stage!r}",
                                  passes=(name,))
        kinds: dict[str, type[Handle]] = {}
        read_decls: dict[str, Read] = {}
        for r in reads:
            if isinstance(r, TextureHandle | BufferHandle):
                kinds[r.name] = type(r)
                r = Read(r.name)
            elif isinstance(r, str):
                r = Read(r)
            read_decls[r.name] = r  # a later declaration of one input wins, in its first place
        write_decls: list[Write] = []
        for w in writes:
            if isinstance(w, TextureHandle | BufferHandle):
                kinds[w.name] = type(w)
                write_decls.append(Write(w.name))
            elif isinstance(w, str):
                write_decls.append(Write(w))
            elif isinstance(w, Write):
                write_decls.append(w)
        decl = PassDecl(
            name=name, execute=execute, stage=stage,
            reads=tuple(read_decls.values()),
            creates=tuple(w for w in writes if isinstance(w, Target | Buffer)),
            writes=tuple(write_decls),
            after=tuple(after), before=tuple(before), state=state, side_effect=side_effect,
            owner=owner or self.registering,
            features=(feature,) if isinstance(feature, str) else tuple(feature or ()),
            prepare=prepare, slot=int(slot), priority=int(priority), handle_kinds=kinds,
        )
        self.passes.append(decl)
        return decl

    def remove_pass(self, name: str) -> None:
        """Forget a declared pass (used when a mod that added it is dropped)."""
        self.passes = [p for p in self.passes if p.name != name]

    def set_enabled(self, name: str, enabled: bool) -> None:
        """Switch a pass on or off; disabled passes are culled at the next compile."""
        self.get_pass(name).enabled = enabled

    def set_feature_enabled(self, feature: str, enabled: bool) -> None:
        """Switch every pass of a feature on or off (culled at the next compile)."""
        if enabled:
            self.disabled_features.discard(feature)
        else:
            self.disabled_features.add(feature)

    def get_pass(self, name: str) -> PassDecl:
        """The declared pass called `name`."""
        for p in self.passes:
            if p.name == name:
                return p
        raise FrameGraphError(f"no pass named {name!r}")

    def live_passes(self) -> list[PassDecl]:
        """Passes that are enabled and whose feature is enabled."""
        return [p for p in self.passes
                if p.enabled and not any(f in self.disabled_features for f in p.features)]

    def import_texture(self, name: str, format: str, size: tuple[int, int], texture: object = None,
                       kind: str = "texture") -> None:
        """Make an external texture known to the graph so passes can sample it by name."""
        if format not in FORMATS:
            raise FrameGraphError(f"imported texture {name!r}: unknown format {format!r}")
        self.imports[name] = Imported(name, format, (int(size[0]), int(size[1])), texture, kind)

    def import_buffer(self, name: str, buffer: object = None) -> None:
        """Make an external GPU buffer (or a callable returning it) known to the graph."""
        self.imports[name] = Imported(name, "buffer", (0, 0), buffer, "buffer")

    def compile(self, output_size: tuple[int, int], max_units: int = 16) -> CompiledGraph:
        """Validate, order, version, cull, plan aliasing and assign texture units."""
        return compile_graph(self, output_size, max_units)
