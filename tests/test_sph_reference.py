"""OpenCL SPH against the NumPy reference, and the parameter criteria."""

from __future__ import annotations

import numpy as np
import pytest

from engine.sph.params import SphParams, poly6_lattice_sum
from engine.sph.reference import reference_fields
from engine.sph.setup import Box
from engine.sph.solver import GRIDS, SphSolver

pytestmark = pytest.mark.opencl

# float32 kernels vs float64 reference; these bounds are the stated tolerance.
RHO_TOL = 1e-5  # relative to the largest density
ACC_TOL = 1e-4  # relative to the largest acceleration


def _random_scene(seed: int, n: int = 400):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.002, 0.078, (n, 3)).astype(np.float32)
    v = rng.normal(0.0, 0.2, (n, 3)).astype(np.float32)
    return x, v


@pytest.mark.parametrize("grid", GRIDS)
def test_opencl_matches_numpy_reference(cl_device, grid):
    """Density, pressure and acceleration of a random scene with walls agree with NumPy."""
    p = SphParams.for_scene(0.01, 0.1)
    x, v = _random_scene(3)
    walls = Box((0.0, 0.0, 0.0), (0.08, 0.08, 0.08))
    solver = SphSolver(cl_device, p, x, Box((0, 0, 0), (0.1, 0.1, 0.1)), velocities=v,
                       walls=walls, grid=grid)
    solver.step(1)
    rho, pr, acc = solver.fields()
    r_rho, r_pr, r_acc = reference_fields(p, np.c_[x, np.zeros(len(x))], v, walls)
    assert np.abs(rho - r_rho).max() <= RHO_TOL * r_rho.max()
    assert np.abs(pr - r_pr).max() <= 1e-3 * np.abs(r_pr).max()
    assert np.abs(acc - r_acc).max() <= ACC_TOL * np.abs(r_acc).max()
    # The scene is dense enough that every term matters: pressure dominates gravity.
    assert np.abs(r_acc).max() > 10 * 9.81


def test_mass_gives_rest_density_on_the_lattice():
    """The calibrated mass makes a lattice of spacing dx exactly as dense as rho0."""
    p = SphParams(dx=0.01)
    assert p.mass * poly6_lattice_sum(p.dx, p.h) == pytest.approx(p.rho0, rel=1e-12)
    assert p.mass == pytest.approx(p.rho0 * p.dx**3, rel=0.05)


def test_time_step_obeys_every_criterion():
    """dt is below the CFL, force, viscous and tunnelling limits and divides the tick."""
    p = SphParams.for_scene(0.01, 0.2, terrain_spacing=0.005)
    assert p.dt <= p.dt_cfl + 1e-15
    assert p.dt <= 0.25 * (p.h / p.a_max) ** 0.5 + 1e-15
    assert p.dt <= p.dt_viscous and p.dt <= p.dt_tunnel + 1e-15
    assert p.v_max * p.dt <= 0.5 * 0.005 + 1e-12
    assert p.dt * p.substeps == pytest.approx(p.tick)
    # density error of a column at rest ~ g H / c^2 stays near one percent
    assert 9.81 * 0.2 / p.c**2 <= 0.006
