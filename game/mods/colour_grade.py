"""Example mod: colour grading through a 3D look-up table, in LDR.

The table (16 x 16 x 16 colours, laid out as a 256 x 16 strip of 16 blue slices) is
computed here in NumPy from the settings (`colour_grade.warmth`, a white-balance shift,
and a gentle contrast curve) and imported into the frame graph as `colour_grade.lut`; one
LDR_POST pass in the GRADE slot maps every pixel through it, mixed by
`colour_grade.amount`. Its shader, `colour_grade.frag`, sits beside this file. Load it
with `terra render --mod game/mods/colour_grade.py --set colour_grade.warmth=0.5`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import moderngl
import numpy as np

from engine.app import App
from engine.gpu.handles import LDR
from engine.gpu.resources import LdrSlot, Stage, TextureHandle
from engine.settings import SettingsGroup, setting
from systems.post import fullscreen_effect

LUT_SIZE = 16  # entries per channel
LUT = TextureHandle("colour_grade.lut")


@dataclass(slots=True)
class ColourGradeSettings(SettingsGroup):
    """How much of the grade is applied, and its white balance."""

    group = "colour_grade"
    enabled: bool = setting(True, "grade the colours through a look-up table")
    amount: float = setting(1.0, "mix between the image (0) and the graded image (1)",
                            range=(0.0, 1.0))
    warmth: float = setting(0.3, "white balance: < 0 cooler (blue), > 0 warmer (orange)",
                            range=(-1.0, 1.0))


def grade(rgb: np.ndarray, warmth: float) -> np.ndarray:
    """The grade of display colours `rgb` (..., 3) in 0..1: white balance, then contrast."""
    balance = np.array([1.0 + 0.15 * warmth, 1.0, 1.0 - 0.15 * warmth], np.float32)
    c = np.clip(rgb * balance, 0.0, 1.0)
    return c * c * (3.0 - 2.0 * c) * 0.35 + c * 0.65  # 35 % of a smoothstep S-curve


def lut_strip(warmth: float, n: int = LUT_SIZE) -> np.ndarray:
    """The table as an (n, n * n, 4) uint8 strip: texel (b * n + r, g) holds grade(r, g, b)."""
    axis = np.arange(n, dtype=np.float32) / (n - 1)
    g, b, r = np.meshgrid(axis, axis, axis, indexing="ij")  # shape (g, b, r)
    graded = grade(np.stack([r, g, b], axis=-1), warmth)
    strip = graded.reshape(n, n * n, 3)
    alpha = np.ones(strip.shape[:2] + (1,), np.float32)
    return np.round(np.concatenate([strip, alpha], axis=-1) * 255.0).astype(np.uint8)


def mod(app: App) -> None:
    """Add the settings, the table and the grading pass."""
    s = app.settings.add(ColourGradeSettings)
    state: dict[str, Any] = {"texture": None, "warmth": None}

    def table() -> Any:
        tex = state["texture"]
        if tex is not None and state["warmth"] != s.warmth:
            tex.write(lut_strip(s.warmth).tobytes())
            state["warmth"] = s.warmth
        return tex

    app.graph.import_texture(LUT.name, "rgba8", (LUT_SIZE * LUT_SIZE, LUT_SIZE), table)

    def prepare(gl: moderngl.Context) -> None:
        tex = gl.texture((LUT_SIZE * LUT_SIZE, LUT_SIZE), 4, lut_strip(s.warmth).tobytes())
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        tex.repeat_x = tex.repeat_y = False
        state["texture"], state["warmth"] = tex, s.warmth
        app.on_close(tex.release)

    fullscreen_effect(app, "colour_grade", "colour_grade.frag", stage=Stage.LDR_POST,
                      slot=LdrSlot.GRADE, source=LDR, reads=(LUT,), feature="colour_grade",
                      root=Path(__file__).parent, defines={"LUT_SIZE": float(LUT_SIZE)},
                      prepare=prepare, uniforms=lambda: {"u_amount": s.amount})
