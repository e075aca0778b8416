"""SPH parameters in SI units, with the derived time step and caps.

Weakly compressible SPH after Müller, Charypar & Gross (2003), "Particle-Based
Fluid Simulation for Interactive Applications". Every value is in SI units;
`SphParams.for_scene(dx, height)` derives the stiffness from the deepest water
the scene holds so that the density error stays near one percent.

Derived quantities (all deterministic, no per-step reduction):

* speed of sound ``c = sqrt(k)`` because ``p = k (rho - rho0)`` gives
  ``dp/drho = k``; the relative density error of a column of depth H is about
  ``g H / c^2``.
* velocity cap ``v_max`` and acceleration cap ``a_max`` are enforced in the
  kernel, so the step chosen from them is always safe:
  CFL ``dt <= cfl * h / (c + v_max)``, force ``dt <= 0.25 sqrt(h / a_max)``,
  viscous ``dt <= 0.125 h^2 rho0 / mu``, and no tunnelling
  ``v_max dt <= 0.5 min(h, terrain spacing)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["SphParams", "poly6_lattice_sum"]


def poly6_lattice_sum(dx: float, h: float) -> float:
    """Sum of the poly6 kernel over a cubic lattice of spacing dx (self included), in 1/m^3."""
    n = int(math.ceil(h / dx))
    r = np.arange(-n, n + 1) * dx
    x, y, z = np.meshgrid(r, r, r, indexing="ij")
    r2 = x * x + y * y + z * z
    h2 = h * h
    w = np.where(r2 < h2, (h2 - r2) ** 3, 0.0)
    return float(315.0 / (64.0 * math.pi * h**9) * w.sum())


@dataclass(slots=True, frozen=True)
class SphParams:
    """Physical and numerical SPH parameters (SI units); see module doc for the criteria."""

    dx: float = 0.01  # initial particle spacing [m]
    h_factor: float = 2.0  # smoothing radius h = h_factor * dx (about 30 neighbours)
    rho0: float = 998.29  # rest density of water [kg/m^3] (Müller 2003)
    k: float = 400.0  # stiffness in p = k (rho - rho0) [m^2/s^2] = c^2
    # factor on negative pressure: 0 clamps p >= 0 (free surfaces read as low density)
    negative_pressure: float = 0.0
    mu: float = 3.5  # dynamic viscosity [Pa s], Müller's value: damps WCSPH pressure noise
    sigma: float = 0.0728  # surface tension coefficient of water [N/m]
    # colour-field gradient threshold [1/m]; Kelager's 7.065 at h = 0.0457 m scaled with 1/h
    surface_threshold_h: float = 7.065 * 0.0457
    gravity: tuple[float, float, float] = (0.0, -9.81, 0.0)  # [m/s^2], y is up
    restitution: float = 0.0  # normal velocity kept after a contact (0: no bounce)
    friction: float = 0.0  # Coulomb coefficient on contacts (tangential loss per normal impulse)
    v_max_factor: float = 0.5  # v_max = v_max_factor * c
    cfl: float = 0.4  # Courant number
    tick: float = 1.0 / 60.0  # engine tick the substeps add up to [s]
    terrain_spacing: float = math.inf  # spacing of the collision height field [m]
    mass_override: float | None = field(default=None)

    @classmethod
    def for_scene(cls, dx: float, height: float, **kw: object) -> SphParams:
        """Params for water up to `height` metres deep: c = 10 * sqrt(2 g height)."""
        c = 10.0 * math.sqrt(2.0 * 9.81 * max(height, dx))
        return cls(dx=dx, k=c * c, **kw)  # type: ignore[arg-type]

    def with_(self, **kw: object) -> SphParams:
        """A copy with some fields replaced."""
        return replace(self, **kw)  # type: ignore[arg-type]

    @property
    def h(self) -> float:
        """Smoothing radius [m]; also the grid cell size."""
        return self.h_factor * self.dx

    @property
    def mass(self) -> float:
        """Particle mass [kg], calibrated so a lattice of spacing dx has density rho0."""
        if self.mass_override is not None:
            return self.mass_override
        return self.rho0 / poly6_lattice_sum(self.dx, self.h)

    @property
    def c(self) -> float:
        """Numerical speed of sound [m/s]."""
        return math.sqrt(self.k)

    @property
    def v_max(self) -> float:
        """Speed cap enforced in the kernel [m/s]."""
        return self.v_max_factor * self.c

    @property
    def dt_cfl(self) -> float:
        """CFL limit [s]."""
        return self.cfl * self.h / (self.c + self.v_max)

    @property
    def a_max(self) -> float:
        """Acceleration cap [m/s^2]: the largest the CFL step resolves (force criterion)."""
        return self.h * (0.25 / self.dt_cfl) ** 2

    @property
    def dt_viscous(self) -> float:
        """Viscous diffusion limit [s]."""
        return 0.125 * self.h * self.h * self.rho0 / self.mu if self.mu > 0 else math.inf

    @property
    def dt_tunnel(self) -> float:
        """Step that keeps one substep's travel at v_max under half a cell or terrain spacing."""
        return 0.5 * min(self.h, self.terrain_spacing) / self.v_max

    @property
    def substeps(self) -> int:
        """Substeps per engine tick."""
        limit = min(self.dt_cfl, self.dt_viscous, self.dt_tunnel)
        return max(1, math.ceil(self.tick / limit - 1e-9))

    @property
    def dt(self) -> float:
        """Substep length [s]: the tick divided evenly, below every limit."""
        return self.tick / self.substeps

    @property
    def surface_threshold(self) -> float:
        """Colour-field gradient magnitude above which surface tension acts [1/m]."""
        return self.surface_threshold_h / self.h

    @property
    def radius(self) -> float:
        """Collision radius of a particle against walls and terrain [m]."""
        return 0.5 * self.dx
