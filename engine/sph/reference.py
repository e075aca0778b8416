"""Plain NumPy SPH with brute-force neighbours: the check for the OpenCL kernels.

`reference_fields` is the WCSPH pass; `reference_dfsph` one substep of the dfsph solver.

Same equations as kernels/sph_forces.cl, written from Müller et al. (2003) in
float64: poly6 density, p = k (rho - rho0), symmetric spiky pressure force,
viscosity-kernel laplacian, colour-field surface tension, gravity.
"""

from __future__ import annotations

import math

import numpy as np

from engine.sph.boundary import edge_terms, wall_terms
from engine.sph.params import SphParams, friction_velocity
from engine.sph.setup import Box

__all__ = ["reference_fields", "reference_dfsph", "wall_integrals"]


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
    plane = np.asarray(np.trapezoid(f, s, axis=1))  # poly6 over the plane at distance z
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


def _solid(p: SphParams, x: np.ndarray, walls: Box | None) -> tuple[np.ndarray, np.ndarray]:
    """Solid density ratio (n,) and gradient term (n, 3) of box faces, as the dfsph kernels."""
    n = len(x)
    rho, grad = np.zeros(n), np.zeros((n, 3))
    if walls is None:
        return rho, grad
    h = p.h
    lo, hi = np.asarray(walls.lo, np.float64), np.asarray(walls.hi, np.float64)
    for axis in range(3):
        for sign, dist in ((1.0, x[:, axis] - lo[axis]), (-1.0, hi[axis] - x[:, axis])):
            near = dist < h
            b, pp = wall_terms(p.dx, h, p.volume, np.maximum(dist, 0.0))
            rho += np.where(near, b, 0.0)
            grad[:, axis] -= np.where(near, pp * sign, 0.0)
    dl, dh = x - lo, hi - x
    d = np.minimum(dl, dh)
    sg = np.where(dl < dh, 1.0, -1.0)
    for i, j in ((0, 1), (0, 2), (1, 2)):
        both = (d[:, i] < h) & (d[:, j] < h)
        q, qa, qb = edge_terms(p.dx, h, p.volume, np.maximum(d[:, i], 0), np.maximum(d[:, j], 0))
        rho -= np.where(both, q, 0.0)
        grad[:, i] -= np.where(both, qa * sg[:, i], 0.0)
        grad[:, j] -= np.where(both, qb * sg[:, j], 0.0)
    return rho, grad


def reference_dfsph(
    p: SphParams, pos: np.ndarray, vel: np.ndarray, walls: Box | None = None, *,
    dt_div: float, remaining: float, warm: np.ndarray | None = None, warm_div: bool = False,
    v_cfl: float | None = None,
) -> dict[str, object]:
    """One dfsph substep in float64 with brute-force neighbours (all particles active).

    The same algorithm as engine/sph/dfsph.py and kernels/sph_dfsph.cl: cubic spline
    density ratio and factor, the divergence solve with step `dt_div`, the CFL step
    (`SphParams.dfsph_dt`), viscosity and XSPH, the wall-law shear of the rough faces, the
    constant-density solve. `warm` is the
    solver's stored (pressure, divergence) kappa per particle (`kappa_p`), or None for no
    warm start; the divergence part is used only with `warm_div` (the solver reuses it only
    after a divergence solve that iterated). `v_cfl` is the speed the step is chosen from:
    the solver's later substeps take the fastest speed at the end of the last one; None
    (its first substep) the fastest after the divergence solve or the gravity-wave speed of
    the fluid's height (`SphParams.wave_speed`), whichever is larger. Returns density
    [kg/m^3], pressure [Pa], acceleration (the velocity change over dt) [m/s^2], dt [s], the
    iteration counts and the final average errors.
    """
    x = np.asarray(pos, np.float64)[:, :3]
    v0 = np.asarray(vel, np.float64)[:, :3]
    n, h = len(x), p.h
    kc = 8.0 / (math.pi * h**3)
    d = x[:, None, :] - x[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)
    r = np.sqrt(r2)
    near = r2 < h * h
    q = r / h
    w = np.where(near, np.where(q <= 0.5, 6 * q**3 - 6 * q**2 + 1, 2 * (1 - q) ** 3), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(q <= 0.5, 18 * q - 12, -6 * (1 - q) ** 2 / q)
    g = np.where(near & (r2 > 0), g, 0.0)
    gw = (p.volume * kc / h**2) * g[..., None] * d  # V_j grad W_ij
    srho, sgrad = _solid(p, x, walls)
    rat = p.volume * kc * w.sum(axis=1) + srho
    grad = gw.sum(axis=1) + sgrad
    den = (grad**2).sum(axis=1) + (gw**2).sum(axis=(1, 2))
    alpha = np.where(den > 1e-4 / (h * h), 1.0 / np.where(den > 0, den, 1.0), 0.0)
    nn = (near & (r2 > 0)).sum(axis=1)

    def div_of(v: np.ndarray) -> np.ndarray:
        dv = v[:, None, :] - v[None, :, :]
        return np.einsum("ijk,ijk->i", dv, gw) + (v * sgrad).sum(axis=1)

    def apply(v: np.ndarray, kap: np.ndarray, dt: float) -> np.ndarray:
        a = np.einsum("ij,ijk->ik", kap[:, None] + kap[None, :], gw) + kap[:, None] * sgrad
        return v - dt * a

    def predict(v: np.ndarray, dt: float, density: bool) -> tuple[float, np.ndarray]:
        s = div_of(v)
        if density:
            e = np.maximum(rat + dt * s - 1.0, 0.0)
            return float(e.mean()), p.relaxation * e * alpha / (dt * dt)
        e = np.where(nn >= 20, np.maximum(s, 0.0), 0.0)
        return float(e.mean()), p.relaxation * e * alpha / dt

    warm_k = np.zeros((n, 2)) if warm is None else np.asarray(warm, np.float64)
    v = v0.copy()
    ksv, ksp = np.zeros(n), np.zeros(n)
    if warm is not None and warm_div:
        k = p.warm_start * warm_k[:, 1] / (dt_div if p.warm_impulse else 1.0)
        k = np.where(predict(v, dt_div, False)[1] > 0, k, 0.0)  # only where it compresses
        v, ksv = apply(v, k, dt_div), ksv + k
    err, kap = predict(v, dt_div, False)
    it_v = 0
    while err * dt_div > p.divergence_tol and it_v < p.max_iterations:
        v, ksv = apply(v, kap, dt_div), ksv + kap
        err, kap = predict(v, dt_div, False)
        it_v += 1
    div_err = err * dt_div
    if v_cfl is None:  # the solver's first substep: the speed after the divergence solve
        v_cfl = float(np.sqrt((v**2).sum(axis=1)).max())
        v_cfl = max(v_cfl, p.wave_speed(float(np.ptp(x[:, 1]))))  # or the gravity wave's
    dt = p.dfsph_dt(v_cfl, remaining)
    dv = v[None, :, :] - v[:, None, :]  # v_j - v_i
    m = -np.einsum("ijk,ijk->ij", d, dv) / (r2 + 0.01 * h * h)
    visc = 10.0 * p.nu * np.einsum("ij,ijk->ik", m, gw)
    xsph = p.xsph * p.volume * kc * np.einsum("ij,ijk->ik", w, dv)
    vi = v
    v = v + dt * (visc + np.asarray(p.gravity)) + xsph
    if p.wall_shear and walls is not None:  # wall-law shear stress of the rough faces

        b0 = float(wall_terms(p.dx, h, p.volume, np.zeros(1))[0][0])
        for axis in range(3):
            for side, (sign, plane) in enumerate(((1.0, walls.lo[axis]), (-1.0, walls.hi[axis]))):
                if 2 * axis + side in p.slip_faces:
                    continue
                dist = np.maximum(sign * (x[:, axis] - plane), 0.0)
                nrm = np.zeros(3)
                nrm[axis] = sign
                vt = vi - (vi @ nrm)[:, None] * nrm
                ut = np.sqrt((vt**2).sum(axis=1))
                act = (dist < h) & (ut > 0)
                us = friction_velocity(np.where(act, ut, 1.0),
                                       np.maximum(dist, 0.1 * p.dx), p.nu)
                dv = np.minimum(dt * us**2 * wall_terms(p.dx, h, p.volume, dist)[1] / b0, ut)
                v = v - np.where(act, dv / np.where(act, ut, 1.0), 0.0)[:, None] * vt
    if p.contact_project and walls is not None:  # no velocity into a face at contact distance
        for axis in range(3):
            for sign, plane in ((1.0, walls.lo[axis]), (-1.0, walls.hi[axis])):
                touch = sign * (x[:, axis] - plane) <= 1.0001 * p.radius
                into = sign * v[:, axis] < 0
                v[touch & into, axis] = 0.0
    if warm is not None:
        k = p.warm_start * warm_k[:, 0] / (dt * dt if p.warm_impulse else 1.0)
        k = np.where(predict(v, dt, True)[1] > 0, k, 0.0)
        v, ksp = apply(v, k, dt), ksp + k
    err, kap = predict(v, dt, True)
    it_p = 0
    while (err > p.density_tol or it_p < p.min_iterations) and it_p < p.max_iterations:
        v, ksp = apply(v, kap, dt), ksp + kap
        err, kap = predict(v, dt, True)
        it_p += 1
    rho = p.rho0 * rat
    return {"rho": rho, "pressure": ksp * rho * rho / p.rho0, "acc": (v - v0) / dt, "dt": dt,
            "pressure_iterations": it_p, "divergence_iterations": it_v,
            "density_error": err, "divergence_error": div_err, "ratio": rat}
