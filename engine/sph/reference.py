"""Plain NumPy SPH with brute-force neighbours: the check for the OpenCL kernels.

Same equations as kernels/sph_forces.cl, written from Müller et al. (2003) in
float64: poly6 density, p = k (rho - rho0), symmetric spiky pressure force,
viscosity-kernel laplacian, colour-field surface tension, gravity.
"""

from __future__ import annotations

import math

import numpy as np

from engine.sph.params import SphParams

__all__ = ["reference_fields"]


def reference_fields(
    p: SphParams, pos: np.ndarray, vel: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Density [kg/m^3], pressure [Pa] and acceleration [m/s^2] of every particle (all active)."""
    x = np.asarray(pos, np.float64)[:, :3]
    v = np.asarray(vel, np.float64)[:, :3]
    h = p.h
    h2 = h * h
    poly6 = 315.0 / (64.0 * math.pi * h**9)
    poly6_grad = 945.0 / (32.0 * math.pi * h**9)
    spiky = 45.0 / (math.pi * h**6)
    visc = 45.0 / (math.pi * h**6)
    d = x[:, None, :] - x[None, :, :]  # d[i, j] = x_i - x_j
    r2 = np.einsum("ijk,ijk->ij", d, d)
    near = r2 < h2
    q = np.where(near, h2 - r2, 0.0)
    rho = p.mass * poly6 * (q**3).sum(axis=1)
    pr = p.k * (rho - p.rho0)
    pr = np.where(pr < 0, p.negative_pressure * pr, pr)
    r = np.sqrt(r2)
    pair = near & ~np.eye(len(x), dtype=bool)
    inv_rho = 1.0 / rho
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = np.where(pair[..., None], d / r[..., None], 0.0)
    hr = np.where(pair, h - r, 0.0)
    w_press = 0.5 * (pr[:, None] + pr[None, :]) * inv_rho[None, :] * hr**2
    f_press = p.mass * spiky * np.einsum("ij,ijk->ik", w_press, unit)
    w_visc = inv_rho[None, :] * hr
    dv = v[None, :, :] - v[:, None, :]  # v_j - v_i
    f_visc = p.mu * p.mass * visc * np.einsum("ij,ijk->ik", w_visc, dv)
    grad_c = -p.mass * poly6_grad * np.einsum("ij,ijk->ik", inv_rho[None, :] * q**2, d)
    lap_c = -p.mass * poly6_grad * (
        inv_rho[None, :] * np.where(near, q * (3 * h2 - 7 * r2), 0.0)
    ).sum(axis=1)
    n = np.linalg.norm(grad_c, axis=1)
    on_surface = n > p.surface_threshold
    with np.errstate(divide="ignore", invalid="ignore"):
        f_surf = np.where(on_surface[:, None], (-p.sigma * lap_c / n)[:, None] * grad_c, 0.0)
    acc = (f_press + f_visc + f_surf) / rho[:, None] + np.asarray(p.gravity)
    return rho, pr, acc
