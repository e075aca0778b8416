"""Plain NumPy SPH with brute-force neighbours: the check for the OpenCL kernels.

Same equations as kernels/sph_forces.cl, written from Müller et al. (2003) in
float64: poly6 density, p = k (rho - rho0), symmetric spiky pressure force,
viscosity-kernel laplacian, colour-field surface tension, gravity.
"""

from __future__ import annotations

import math

import numpy as np

from engine.sph.params import SphParams
from engine.sph.setup import Box

__all__ = ["reference_fields", "wall_integrals"]


def wall_integrals(p: SphParams, y: np.ndarray, samples: int = 2001) -> np.ndarray:
    """Mirror-wall terms at distances y, by numerical quadrature (checks the kernel's closed forms).

    Returns an array (4, len(y)): density added [kg/m^3], the spiky kernel's and the poly6
    kernel's integral over the wall plane, and the y-derivative of the latter. Tables on a
    fine grid of distances are integrated with the trapezoid rule and interpolated.
    """
    h = p.h
    c6 = 315.0 / (64.0 * math.pi * h**9)
    zt = np.linspace(0.0, h, samples)
    t = np.linspace(0.0, 1.0, samples)
    a = np.sqrt(np.maximum(h * h - zt * zt, 0.0))[:, None]
    s = a * t[None, :]  # radial samples in each plane
    f = c6 * (h * h - zt[:, None] ** 2 - s * s) ** 3 * 2.0 * math.pi * s
    plane = np.trapezoid(f, s, axis=1)  # poly6 over the plane at distance z
    seg = 0.5 * (plane[1:] + plane[:-1]) * np.diff(zt)
    beyond = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])  # integral from z to h
    r = zt
    g = 15.0 / (math.pi * h**6) * (h - r) ** 3 * 2.0 * math.pi * r
    seg = 0.5 * (g[1:] + g[:-1]) * np.diff(r)
    spiky = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    dplane = np.gradient(plane, zt)
    yy = np.clip(np.asarray(y, np.float64), 0.0, h)
    return np.stack([p.rho0 * np.interp(yy, zt, beyond), np.interp(yy, zt, spiky),
                     np.interp(yy, zt, plane), np.interp(yy, zt, dplane)])


def _walls(p: SphParams, x: np.ndarray, walls: Box | None) -> list[tuple[np.ndarray, np.ndarray]]:
    """For each box face: its normal and the wall terms (4, n) of every particle (0 beyond h)."""
    out: list[tuple[np.ndarray, np.ndarray]] = []
    if walls is None:
        return out
    for axis in range(3):
        for sign, plane in ((1.0, walls.lo[axis]), (-1.0, walls.hi[axis])):
            dist = sign * (x[:, axis] - plane)
            n = np.zeros(3)
            n[axis] = sign
            out.append((n, np.where(dist < p.h, wall_integrals(p, dist), 0.0)))
    return out


def reference_fields(
    p: SphParams, pos: np.ndarray, vel: np.ndarray, walls: Box | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Density [kg/m^3], pressure [Pa] and acceleration [m/s^2] of every particle (all active).

    `walls` adds the mirror-continuum terms of the box faces, integrated numerically here.
    """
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
    faces = _walls(p, x, walls)
    for _, terms in faces:
        rho += terms[0]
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
    for normal, terms in faces:
        f_press += (pr * terms[1])[:, None] * normal
        grad_c -= terms[2][:, None] * normal
        lap_c -= terms[3]
    n = np.linalg.norm(grad_c, axis=1)
    on_surface = n > p.surface_threshold
    with np.errstate(divide="ignore", invalid="ignore"):
        f_surf = np.where(on_surface[:, None], (-p.sigma * lap_c / n)[:, None] * grad_c, 0.0)
    acc = (f_press + f_visc + f_surf) / rho[:, None] + np.asarray(p.gravity)
    return rho, pr, acc
