"""Emitters: staggered spawning in index order, death and respawn, validation."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import TerraError
from engine.sph.params import SphParams
from engine.sph.setup import Box, EmitterSpec
from engine.sph.solver import SphSolver

pytestmark = pytest.mark.opencl

DOMAIN = Box((-0.1, -0.1, -0.1), (0.1, 0.3, 0.1))


def _stream(dev, lifetime: float = 0.1) -> tuple[SphSolver, EmitterSpec]:
    em = EmitterSpec(position=(0.0, 0.2, 0.0), direction=(0.0, -1.0, 0.0), speed=1.0,
                     rate=360.0, lifetime=lifetime, side=2)
    p = SphParams.for_scene(0.01, 0.2, gravity=(0.0, 0.0, 0.0))
    return SphSolver(dev, p, np.zeros((0, 3)), DOMAIN, emitters=[em]), em


def test_particles_appear_in_index_order_never_together(cl_device):
    """Slot k appears at (k + 1) / rate; at its birth no other particle is closer than dx."""
    s, em = _stream(cl_device)
    dt = s.params.dt
    for step in range(1, 3 * s.params.substeps + 1):
        s.substep(0)
        pos, _ = s.read()
        act = np.flatnonzero(pos[:, 3] >= 0)
        due = int(np.floor(step * dt * em.rate + 1e-9))  # slots with (k + 1) / rate <= t
        assert len(act) in (due - 1, due)  # (float32 ages may lag by one slot)
        assert (act == np.arange(len(act))).all()  # in index order
        born = act[pos[act, 3] < dt]
        assert len(born) <= 1
        if len(born) and len(act) > 1:
            d = np.linalg.norm(pos[act, :3] - pos[born[0], :3], axis=1)
            d[born[0]] = np.inf
            assert d.min() >= 0.9 * s.params.dx
    assert len(act) > 15


def test_particles_die_at_end_of_life_and_respawn(cl_device):
    """With a 0.1 s life, the stream saturates at rate * lifetime particles; ages wrap."""
    s, em = _stream(cl_device, lifetime=0.1)
    assert s.n == 36
    for _ in range(12):  # 0.2 s: every slot has lived once and respawned
        s.step()
    pos, vel = s.read()
    age = pos[:, 3]
    assert (age < em.lifetime + 1e-6).all()
    assert np.count_nonzero(age >= 0) >= s.n - 1
    # a respawned particle is back near the nozzle: the youngest are the highest
    young = age >= 0
    order = np.argsort(age[young])
    assert pos[young][order[0], 1] > pos[young][order[-1], 1]
    assert np.allclose(vel[young, 1], -1.0, atol=0.05)  # no gravity; only weak SPH forces


def test_emitter_that_would_overlap_is_refused():
    """A rate that stacks particles closer than dx is the report's explosion: an error."""
    from engine.sph.setup import emitter_slots

    with pytest.raises(TerraError, match="closer than the particle spacing"):
        emitter_slots(EmitterSpec((0, 0, 0), speed=0.5, rate=5000.0, side=2), 0.01, 0)


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_particles_leaving_the_domain_are_killed_and_respawn(cl_device, solver):
    """A jet aimed out of the domain: its particles are killed at the edge and come back."""
    em = EmitterSpec(position=(0.05, 0.1, 0.0), direction=(1.0, 0.0, 0.0), speed=2.0,
                     rate=400.0, lifetime=1.0, side=2)
    p = SphParams.for_scene(0.01, 0.2, gravity=(0.0, 0.0, 0.0), solver=solver)
    s = SphSolver(cl_device, p, np.zeros((0, 3)), DOMAIN, emitters=[em])
    for _ in range(6):  # 0.1 s: the first particles cross the 5 cm to the edge in 25 ms
        s.step()
        pos, _ = s.read()
        act = s.active_mask()
        assert (pos[act, 0] < DOMAIN.hi[0]).all() and np.isfinite(pos).all()
    assert s.stats.killed > 0
    # killed slots wait for their turn (age < 0) and respawn at the nozzle, never elsewhere
    waiting = pos[:, 3] < 0
    assert waiting.any() and act.any()
    assert (pos[act, 0] >= em.position[0] - 1e-6).all()
