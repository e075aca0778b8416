"""Procedural tileable splat textures (albedo + normal maps), seeded, made with NumPy.

Six layers — grass, sand, earth, rock, snow, river bed — each from periodic
spectral noise (filtered white noise through the FFT, so every texture tiles
seamlessly), coloured from a small palette; normal maps come from the same noise
as a height, with wrap-around differences. `MATERIAL_LAYERS` maps the terrain's
material ids to a layer, a tint and specular values.

The clipmap shader reads one packed texel per layer (`splat_packed`): the noise value
in red, from which it mixes the layer's dark and light colour (tinted per material, in
`material_uniforms`; the mix is linear, so filtering the value filters the colour), and
the normal in gba.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["LAYERS", "MATERIAL_LAYERS", "splat_textures", "splat_packed", "periodic_noise",
           "material_uniforms", "material_defines"]

LAYERS = ("grass", "sand", "earth", "rock", "snow", "river_bed")

# material id -> (layer, tint, specular strength, shininess); ids as in source.MATERIALS.
# Ids above 7 (the generator's lake bed) are drawn as river bed: the vertex shader
# clamps ids to the eight weight slots it carries.
MATERIAL_LAYERS = (
    (5, (0.75, 0.75, 0.7), 0.10, 24.0),   # sea bed
    (1, (1.0, 1.0, 1.0), 0.08, 16.0),     # sand
    (0, (1.0, 1.0, 1.0), 0.05, 12.0),     # grass
    (2, (1.0, 1.0, 1.0), 0.05, 12.0),     # earth
    (3, (0.95, 0.9, 0.82), 0.25, 32.0),   # light rock: warm grey, not the white of snow
    (3, (0.6, 0.58, 0.56), 0.20, 32.0),   # dark rock
    (4, (1.0, 1.0, 1.0), 0.45, 64.0),     # snow
    (5, (1.0, 1.0, 1.0), 0.30, 48.0),     # river bed
)

# per layer: dark colour, light colour, (octave amplitudes by feature scale), bump strength
_STYLE = {
    "grass": ((0.16, 0.30, 0.08), (0.36, 0.52, 0.18), (0.2, 0.5, 1.0), 2.0),
    "sand": ((0.68, 0.60, 0.40), (0.84, 0.77, 0.56), (0.6, 0.4, 0.6), 1.5),
    "earth": ((0.28, 0.20, 0.12), (0.48, 0.36, 0.24), (0.8, 0.8, 0.5), 3.0),
    "rock": ((0.36, 0.35, 0.33), (0.62, 0.60, 0.57), (1.0, 0.6, 0.4), 6.0),
    "snow": ((0.82, 0.85, 0.92), (0.97, 0.98, 1.0), (0.7, 0.3, 0.15), 1.0),
    "river_bed": ((0.30, 0.28, 0.22), (0.55, 0.52, 0.42), (0.3, 1.0, 0.7), 4.0),
}


def periodic_noise(rng: np.random.Generator, size: int, scales: tuple[float, ...]) -> np.ndarray:
    """Tileable noise in [0, 1]: white noise band-filtered at wavelengths size/4, /16, /64."""
    f = np.fft.fftfreq(size)
    k = np.sqrt(f[None, :] ** 2 + f[:, None] ** 2)
    spectrum = np.fft.fft2(rng.standard_normal((size, size)))
    out = np.zeros((size, size))
    for amp, wavelength in zip(scales, (4.0, 16.0, 64.0), strict=False):
        centre = wavelength / size
        band = np.exp(-((k - centre) ** 2) / (2 * (0.5 * centre) ** 2))
        layer = np.real(np.fft.ifft2(spectrum * band))
        out += amp * layer / (layer.std() + 1e-9)
    out -= out.min()
    return out / max(out.max(), 1e-9)


@lru_cache(maxsize=4)
def _layer_fields(size: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Per layer the noise value (layers, size, size) in [0, 1] and the normal map as
    (layers, size, size, 4) uint8 (xyz * 0.5 + 0.5, alpha 255)."""
    rng = np.random.default_rng(seed)
    value = np.zeros((len(LAYERS), size, size))
    normal = np.zeros((len(LAYERS), size, size, 4), np.uint8)
    for i, name in enumerate(LAYERS):
        _, _, scales, bump = _STYLE[name]
        h = value[i] = periodic_noise(rng, size, scales)
        dx = (np.roll(h, -1, 1) - np.roll(h, 1, 1)) * 0.5 * bump
        dy = (np.roll(h, -1, 0) - np.roll(h, 1, 0)) * 0.5 * bump
        n = np.stack([-dx, -dy, np.ones_like(h)], -1)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        normal[i, ..., :3] = np.clip((n * 0.5 + 0.5) * 255 + 0.5, 0, 255).astype(np.uint8)
        normal[i, ..., 3] = 255
    value.flags.writeable = normal.flags.writeable = False  # cached: shared by every caller
    return value, normal


@lru_cache(maxsize=4)
def splat_textures(size: int = 128, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Albedo and tangent-space normal maps, each (layers, size, size, 4) uint8, tileable."""
    value, normal = _layer_fields(size, seed)
    albedo = np.zeros_like(normal)
    for i, name in enumerate(LAYERS):
        dark, light = _STYLE[name][:2]
        t = value[i][..., None]
        col = np.array(dark) * (1 - t) + np.array(light) * t
        albedo[i, ..., :3] = np.clip(col * 255 + 0.5, 0, 255).astype(np.uint8)
        albedo[i, ..., 3] = 255
    albedo.flags.writeable = False
    return albedo, normal


@lru_cache(maxsize=4)
def splat_packed(size: int = 128, seed: int = 0) -> np.ndarray:
    """The layers as one (layers, size, size, 4) uint8 array: r the noise value that mixes
    the layer's colours (`material_uniforms`), gba the normal map's xyz; tileable."""
    value, normal = _layer_fields(size, seed)
    packed = np.empty_like(normal)
    packed[..., 0] = np.clip(value * 255 + 0.5, 0, 255).astype(np.uint8)
    packed[..., 1:] = normal[..., :3]
    packed.flags.writeable = False
    return packed


def material_uniforms() -> dict[str, list]:
    """The material table as the clipmap shader's uniform arrays (one source for both sides):
    per material its albedo as base + range * the layer texel's red (the layer's dark colour
    and light minus dark, tinted) and its specular strength and shininess."""
    dark = [np.array(_STYLE[LAYERS[m[0]]][0]) * m[1] for m in MATERIAL_LAYERS]
    light = [np.array(_STYLE[LAYERS[m[0]]][1]) * m[1] for m in MATERIAL_LAYERS]
    return {"u_material_base": [tuple(d.tolist()) for d in dark],
            "u_material_range": [tuple((li - d).tolist()) for d, li in zip(dark, light, strict=True)],
            "u_material_spec": [(m[2], m[3]) for m in MATERIAL_LAYERS]}


def material_defines() -> dict[str, object]:
    """Each material's layer as a GLSL constant array, so the clipmap shaders index their
    per-layer values with constants (a per-pixel index costs a gather in software)."""
    layers = ", ".join(str(m[0]) for m in MATERIAL_LAYERS)
    return {"CLIPMAP_MATERIAL_LAYERS": f"int[{len(MATERIAL_LAYERS)}]({layers})"}
