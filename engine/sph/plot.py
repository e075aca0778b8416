"""A PNG of dam-break fronts against the experiments, drawn with Pillow (no plotting library).

Z = x / L against T = t sqrt(2 g / L): one polyline per run, Martin & Moyce (1952) as
circles, Koshizuka & Oka (1996) as squares and their own MPS simulation as a dashed line.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from engine.sph.scenes import KOSHIZUKA_OKA, KOSHIZUKA_OKA_MPS, MARTIN_MOYCE

__all__ = ["front_plot"]

_COLOURS = ((200, 60, 40), (30, 100, 200), (40, 150, 70), (150, 80, 170))


def front_plot(runs: Sequence[tuple[str, np.ndarray, np.ndarray]], path: str | Path,
               size: tuple[int, int] = (720, 480), t_max: float = 3.2,
               z_max: float = 4.0) -> None:
    """Write `runs` (label, T, Z) and the experimental points to the PNG `path`."""
    w, h = size
    left, right, top, bottom = 60, 20, 20, 50
    img = Image.new("RGB", size, (255, 255, 255))
    d = ImageDraw.Draw(img)
    font = ImageFont.load_default()

    def px(t: float, z: float) -> tuple[float, float]:
        return (left + (w - left - right) * t / t_max,
                h - bottom - (h - top - bottom) * (z - 1.0) / (z_max - 1.0))

    for t in np.arange(0.0, t_max + 1e-9, 0.5):
        x, _ = px(t, 1.0)
        d.line([(x, top), (x, h - bottom)], fill=(230, 230, 230))
        d.text((x - 8, h - bottom + 6), f"{t:.1f}", fill=(0, 0, 0), font=font)
    for z in np.arange(1.0, z_max + 1e-9, 0.5):
        _, y = px(0.0, z)
        d.line([(left, y), (w - right, y)], fill=(230, 230, 230))
        d.text((left - 30, y - 6), f"{z:.1f}", fill=(0, 0, 0), font=font)
    d.rectangle([left, top, w - right, h - bottom], outline=(0, 0, 0))
    d.text((w // 2 - 60, h - 22), "T = t sqrt(2g/L)", fill=(0, 0, 0), font=font)
    d.text((6, top - 14), "Z = x/L", fill=(0, 0, 0), font=font)
    # the band the acceptance measure uses
    for t in (0.8, 3.0):
        x, _ = px(t, 1.0)
        d.line([(x, top), (x, h - bottom)], fill=(180, 180, 180), width=1)
    legend_y = top + 8
    for k, (label, T, Z) in enumerate(runs):
        colour = _COLOURS[k % len(_COLOURS)]
        sel = np.asarray(T) <= t_max
        pts = [px(float(a), float(b)) for a, b in zip(np.asarray(T)[sel], np.asarray(Z)[sel],
                                                       strict=True)]
        if len(pts) >= 2:
            d.line(pts, fill=colour, width=2)
        d.line([(left + 12, legend_y + 6), (left + 36, legend_y + 6)], fill=colour, width=2)
        d.text((left + 42, legend_y), label, fill=(0, 0, 0), font=font)
        legend_y += 16
    mps = [px(float(t), float(z)) for t, z in KOSHIZUKA_OKA_MPS if t <= t_max]
    for k in range(0, len(mps) - 1, 2):  # dashed: every other segment
        d.line([mps[k], mps[k + 1]], fill=(120, 120, 120), width=2)
    for t, z in MARTIN_MOYCE:
        if t <= t_max:
            x, y = px(t, z)
            d.ellipse([x - 4, y - 4, x + 4, y + 4], outline=(0, 0, 0), width=2)
    for t, z in KOSHIZUKA_OKA:
        if t <= t_max:
            x, y = px(t, z)
            d.rectangle([x - 4, y - 4, x + 4, y + 4], outline=(90, 90, 90), width=2)
    d.ellipse([left + 20, legend_y + 2, left + 28, legend_y + 10], outline=(0, 0, 0), width=2)
    d.text((left + 42, legend_y), "Martin & Moyce 1952", fill=(0, 0, 0), font=font)
    legend_y += 16
    d.rectangle([left + 20, legend_y + 2, left + 28, legend_y + 10], outline=(90, 90, 90),
                width=2)
    d.text((left + 42, legend_y), "Koshizuka & Oka 1996", fill=(0, 0, 0), font=font)
    legend_y += 16
    for k in range(3):
        d.line([(left + 12 + 9 * k, legend_y + 6), (left + 17 + 9 * k, legend_y + 6)],
               fill=(120, 120, 120), width=2)
    d.text((left + 42, legend_y), "Koshizuka & Oka 1996, their MPS simulation", fill=(0, 0, 0),
           font=font)
    img.save(path)
