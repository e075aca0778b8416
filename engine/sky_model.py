"""The atmosphere model shared by the sky shaders and the CPU: Earth defaults, transmittance
towards the sun (the light colour at the ground), the moon's direction and phase.

Units: kilometres for the atmosphere (planet radius 6360 km, top at 6460 km), per-km
coefficients; Rayleigh, Mie and ozone as in Hillaire 2020 (and Bevy/Unreal's defaults).
The GLSL side (`shaders/sky/atmosphere.glsl`) evaluates the same formulas with these
numbers, which every shader gets as #defines (`atmosphere_defines`); the CPU copy gives the
sun's light colour without reading anything back from the GPU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

__all__ = ["Atmosphere", "transmittance", "moon_direction", "moon_illumination",
           "EARTH", "atmosphere_defines"]


@dataclass(frozen=True, slots=True)
class Atmosphere:
    """Planet and atmosphere parameters (km, 1/km)."""

    bottom: float = 6360.0
    top: float = 6460.0
    rayleigh_scattering: tuple[float, float, float] = (5.802e-3, 13.558e-3, 33.1e-3)
    rayleigh_height: float = 8.0
    mie_scattering: float = 3.996e-3
    mie_extinction: float = 4.440e-3
    mie_height: float = 1.2
    mie_g: float = 0.8
    ozone_absorption: tuple[float, float, float] = (0.650e-3, 1.881e-3, 0.085e-3)
    ozone_center: float = 25.0  # the ozone layer: a tent of density 1 at 25 km, 0 15 km off
    ozone_width: float = 15.0
    ground_albedo: float = 0.3

    def scaled(self, rayleigh: float = 1.0, mie: float = 1.0, ozone: float = 1.0) -> Atmosphere:
        """A copy with the three densities scaled (the sky settings)."""
        return replace(self, rayleigh_scattering=_times(self.rayleigh_scattering, rayleigh),
                       mie_scattering=self.mie_scattering * mie,
                       mie_extinction=self.mie_extinction * mie,
                       ozone_absorption=_times(self.ozone_absorption, ozone))


def _times(v: tuple[float, float, float], k: float) -> tuple[float, float, float]:
    return (v[0] * k, v[1] * k, v[2] * k)


EARTH = Atmosphere()


def atmosphere_defines(atm: Atmosphere = EARTH) -> dict[str, object]:
    """The atmosphere as GLSL #defines (km, 1/km) for `shaders/sky/atmosphere.glsl`.

    The densities are those of `atm`; the sky settings scale them with uniforms.
    """
    def vec3(v: tuple[float, float, float]) -> str:
        return "vec3(" + ", ".join(repr(float(c)) for c in v) + ")"

    return {
        "ATMOSPHERE_BOTTOM": atm.bottom, "ATMOSPHERE_TOP": atm.top,
        # the horizon distance from the top of the atmosphere, sqrt(top^2 - bottom^2)
        "ATMOSPHERE_H_TOP": math.sqrt(atm.top**2 - atm.bottom**2),
        "RAYLEIGH_SCATTERING": vec3(atm.rayleigh_scattering), "RAYLEIGH_HEIGHT": atm.rayleigh_height,
        "MIE_SCATTERING": atm.mie_scattering, "MIE_EXTINCTION": atm.mie_extinction,
        "MIE_HEIGHT": atm.mie_height, "MIE_G": atm.mie_g,
        "OZONE_ABSORPTION": vec3(atm.ozone_absorption), "OZONE_CENTER": atm.ozone_center,
        "OZONE_WIDTH": atm.ozone_width, "GROUND_ALBEDO": atm.ground_albedo,
    }


def _extinction(atm: Atmosphere, h: float) -> tuple[float, float, float]:
    r = math.exp(-h / atm.rayleigh_height)
    m = math.exp(-h / atm.mie_height)
    o = max(0.0, 1.0 - abs(h - atm.ozone_center) / atm.ozone_width)
    return tuple(atm.rayleigh_scattering[i] * r + atm.mie_extinction * m
                 + atm.ozone_absorption[i] * o for i in range(3))  # type: ignore[return-value]


def _ray_sphere(r: float, mu: float, radius: float) -> float:
    """Distance along a ray from height r (cos zenith mu) to the sphere of `radius`, -1: none."""
    disc = r * r * (mu * mu - 1.0) + radius * radius
    if disc < 0.0:
        return -1.0
    return -r * mu + math.sqrt(disc)


def transmittance(atm: Atmosphere, altitude_km: float, mu: float,
                  steps: int = 40) -> tuple[float, float, float]:
    """Fraction of light per RGB channel reaching `altitude_km` from direction cos-zenith `mu`.

    Zero below the horizon where the planet blocks the ray (softened over a small band so
    the day cycle has no pop).
    """
    r = atm.bottom + altitude_km
    t_ground = _ray_sphere(r, mu, atm.bottom)
    if t_ground > 0.0 and mu < 0.0:
        mu_h = -math.sqrt(max(0.0, 1.0 - (atm.bottom / r) ** 2))
        fade = max(0.0, 1.0 - (mu_h - mu) / 0.02)
        if fade <= 0.0:
            return (0.0, 0.0, 0.0)
        base = transmittance(atm, altitude_km, mu_h + 1e-4, steps)
        return tuple(c * fade for c in base)  # type: ignore[return-value]
    length = _ray_sphere(r, mu, atm.top)
    dt = length / steps
    depth = [0.0, 0.0, 0.0]
    for i in range(steps):
        t = (i + 0.5) * dt
        h = math.sqrt(r * r + t * t + 2.0 * r * mu * t) - atm.bottom
        e = _extinction(atm, h)
        for c in range(3):
            depth[c] += e[c] * dt
    return tuple(math.exp(-d) for d in depth)  # type: ignore[return-value]


def moon_direction(time_of_day: float, azimuth: float, phase: float,
                   tilt: float = 0.35) -> tuple[float, float, float]:
    """Unit vector towards the moon: the sun's path `phase` of a day later, tilted.

    `phase` 0 is the new moon (with the sun), 0.5 the full moon (opposite the sun).
    """
    angle = (time_of_day + phase - 0.25) * 2.0 * math.pi
    elev, horiz = math.sin(angle), math.cos(angle)
    x, y, z = horiz * math.cos(azimuth), elev, horiz * math.sin(azimuth)
    # tilt the orbit about the horizontal axis of the path so the moon is not on the sun's line
    ax, az = -math.sin(azimuth), math.cos(azimuth)
    c, s = math.cos(tilt), math.sin(tilt)
    dot = x * ax + z * az
    # Rodrigues' rotation about (ax, 0, az)
    rx = x * c + (az * y) * s + ax * dot * (1 - c)
    ry = y * c + (-az * x + ax * z) * s
    rz = z * c + (-ax * y) * s + az * dot * (1 - c)
    n = math.sqrt(rx * rx + ry * ry + rz * rz)
    return (rx / n, ry / n, rz / n)


def moon_illumination(sun: tuple[float, float, float], moon: tuple[float, float, float]) -> float:
    """Lit fraction of the moon's disc seen from the ground, 0 (new) to 1 (full)."""
    cos_elong = sum(a * b for a, b in zip(sun, moon, strict=True))
    return 0.5 * (1.0 - cos_elong)
