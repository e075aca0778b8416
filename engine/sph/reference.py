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


def _quad(f: np.ndarray, x: np.ndarray) -> float:
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def wall_integrals(p: SphParams, y: float, samples: int = 4001) -> tuple[float, float, float, float]:
    """Mirror-wall terms at distance y, by numerical quadrature (checks the kernel's closed forms).

    Returns (density added, spiky plane integral, poly6 plane integral, its y-derivative).
    """
    h = p.h
    c6 = 315.0 / (64.0 * math.pi * h**9)
    y = min(max(y, 0.0), h)

    def plane_poly6(yy: float) -> float:
        a = math.sqrt(max(h * h - yy * yy, 0.0))
        s = np.linspace(0.0, a, samples)
        return _quad(c6 * (h * h - yy * yy - s * s) ** 3 * 2.0 * math.pi * s, s)

    z = np.linspace(y, h, samples)
    slab = np.array([plane_poly6(float(zz)) for zz in z[:: max(1, samples // 200)]])
    density = p.rho0 * _quad(slab, z[:: max(1, samples // 200)])
    r = np.linspace(y, h, samples)
    spiky = _quad(15.0 / (math.pi * h**6) * (h - r) ** 3 * 2.0 * math.pi * r, r)
    eps = 1e-4 * h
    dpoly = (plane_poly6(min(y + eps, h)) - plane_poly6(max(y - eps, 0.0))) / (
        min(y + eps, h) - max(y - eps, 0.0))
    return density, spiky, plane_poly6(y), dpoly


def _walls(p: SphParams, x: np.ndarray, walls: Box | None) -> list[tuple[np.ndarray, list]]:
    """Per particle: the (normal, wall terms) of each box face within h."""
    out: list[tuple[np.ndarray, list]] = []
    if walls is None:
        return out
    for axis in range(3):
        for sign, plane in ((1.0, walls.lo[axis]), (-1.0, walls.hi[axis])):
            dist = sign * (x[:, axis] - plane)
            n = np.zeros(3)
            n[axis] = sign
            terms = [wall_integrals(p, float(d)) if d < p.h else None for d in dist]
            out.append((n, terms))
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
        rho += np.array([t[0] if t else 0.0 for t in terms])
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
        spk = np.array([t[1] if t else 0.0 for t in terms])
        pl = np.array([t[2] if t else 0.0 for t in terms])
        dpl = np.array([t[3] if t else 0.0 for t in terms])
        f_press += (pr * spk)[:, None] * normal
        grad_c -= pl[:, None] * normal
        lap_c -= dpl
    n = np.linalg.norm(grad_c, axis=1)
    on_surface = n > p.surface_threshold
    with np.errstate(divide="ignore", invalid="ignore"):
        f_surf = np.where(on_surface[:, None], (-p.sigma * lap_c / n)[:, None] * grad_c, 0.0)
    acc = (f_press + f_visc + f_surf) / rho[:, None] + np.asarray(p.gravity)
    return rho, pr, acc
