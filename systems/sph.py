"""SPH water as an ECS system: `WaterEmitter` entities feed one `FluidState` component.

`SphStep` (SIM, name "sph") builds the OpenCL solver in `setup` from the fluid entity,
the emitter entities and the terrain height field in `app.resources[HeightField]`, then
advances one engine tick per `run`. Its `state_hash` is the particle buffers, so a
replay notices the first tick at which the water differs. `SphHandoff` (RENDER) copies
the positions into the fluid's GL buffer once per frame for the water renderer.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import esper
import numpy as np

from engine.app import App
from engine.errors import TerraError
from engine.gpu.cl import ClDevice, create_cl_context
from engine.mod_writes import guard_component
from engine.schedule import Phase, System
from engine.sph.params import SphParams
from engine.sph.setup import Box, EmitterSpec, HeightField

__all__ = ["WaterEmitter", "FluidState", "SphStep", "SphHandoff"]


@dataclass(slots=True)
class WaterEmitter:
    """A water source (SI units); particles appear one by one at `rate` per second."""

    position: tuple[float, float, float]
    direction: tuple[float, float, float] = (0.0, -1.0, 0.0)
    speed: float = 1.0  # [m/s]
    rate: float = 1000.0  # particles per second
    lifetime: float = 5.0  # [s] until a particle dies and respawns at the nozzle
    side: int = 4  # nozzle of side x side points, particle spacing apart
    count: int | None = None  # emit this many once, never dying (a fill) instead of a stream

    def spec(self) -> EmitterSpec:
        """The solver's view of this emitter."""
        return EmitterSpec(self.position, self.direction, self.speed, self.rate,
                           self.lifetime, self.side, self.count)


guard_component(WaterEmitter)  # a mod's system may remove one, not break its numbers


@dataclass(slots=True)
class FluidState:
    """The one fluid: parameters, simulation box, initial particles; the solver once set up."""

    domain: Box
    params: SphParams = field(default_factory=SphParams)
    walls: Box | None = None
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    grid: str = "sorted"
    solver: Any = None  # engine.sph.solver.SphSolver, owns the CL buffers
    gl_buffer: Any = None  # moderngl.Buffer of n float4 positions, filled by SphHandoff
    handoff: Any = None
    warmup: float = 0.0  # simulated seconds run when the solver is built (water already flowing)


def _fluid() -> FluidState:
    fluids = esper.get_component(FluidState)
    if len(fluids) != 1:
        raise TerraError(f"the sph system needs exactly one FluidState entity, found {len(fluids)}")
    return fluids[0][1]


class SphStep(System):
    """Advances the SPH water by one fixed tick (several CFL-limited substeps)."""

    name = "sph"
    phase = Phase.SIM
    reads = (WaterEmitter, HeightField)
    writes = (FluidState, ClDevice)

    def setup(self, app: App) -> None:
        """Build the solver on the app's OpenCL device (created on first use)."""
        from engine.sph.solver import SphSolver  # pyopencl (optional, 0.3 s) loads with the water

        fluid = _fluid()
        dev = app.resources.get(ClDevice)
        if dev is None:
            dev = app.resources[ClDevice] = create_cl_context()
        params = fluid.params.with_(tick=app.clock.dt)
        emitters = [e.spec() for _, e in sorted(esper.get_component(WaterEmitter),
                                                key=lambda item: item[0])]
        fluid.solver = SphSolver(dev, params, fluid.positions, fluid.domain, walls=fluid.walls,
                                 terrain=app.resources.get(HeightField), emitters=emitters,
                                 grid=fluid.grid)
        fluid.solver.run(int(round(fluid.warmup / app.clock.dt)))

    def run(self, app: App, dt: float) -> None:
        """One engine tick of water."""
        _fluid().solver.step()

    def state_hash(self, app: App) -> bytes | None:
        """The particle buffers (positions then velocities), exact bytes."""
        fluid = _fluid()
        return None if fluid.solver is None else fluid.solver.state_bytes()

    def snapshot(self, app: App) -> dict[str, np.ndarray] | None:
        """The solver's state (particle buffers; dfsph's warm start), as `FluidState.*`."""
        fluid = _fluid()
        if fluid.solver is None:
            return None
        return {f"FluidState.{k}": v for k, v in fluid.solver.snapshot().items()}

    def restore(self, app: App, state: dict[str, np.ndarray]) -> None:
        """Write the snapshot's particles into the solver (built for the same reach)."""
        prefix = "FluidState."
        _fluid().solver.restore({k[len(prefix):]: v for k, v in state.items()
                                 if k.startswith(prefix)})


class SphHandoff(System):
    """Copies particle positions into the fluid's GL buffer once per frame."""

    name = "sph_handoff"
    phase = Phase.RENDER
    writes = (FluidState,)  # fills its GL buffer and hand-off

    def setup(self, app: App) -> None:
        """Make the particle buffer a graph resource (`sph.particles`) for water passes."""
        app.graph.import_buffer("sph.particles", lambda: self.buffer)
        self.buffer: Any = None

    def run(self, app: App, dt: float) -> None:
        """Create the GL buffer on first use, then upload this frame's positions."""
        from engine.sph.handoff import ParticleHandoff  # imports pyopencl, as setup() does

        if app.gl is None:
            return
        fluid = _fluid()
        if fluid.solver is None:
            return
        if fluid.handoff is None:
            if fluid.gl_buffer is None:
                fluid.gl_buffer = app.gl.buffer(reserve=fluid.solver.n * 16)
            fluid.handoff = ParticleHandoff(fluid.solver, fluid.gl_buffer)
        fluid.handoff.upload()
        self.buffer = fluid.gl_buffer
