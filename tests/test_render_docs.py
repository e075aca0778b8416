"""The worked example of docs/render.md (an effect with its shader beside it) loads as a mod
and does what the page says."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from game.scene import build_app

DOC = Path(__file__).resolve().parent.parent / "docs" / "render.md"


def _recipe() -> tuple[str, str]:
    """The Python file and the shader of the page's recipe."""
    text = DOC.read_text().split("## Adding a feature: the recipe", 1)[1]
    (py,) = re.findall(r"```python\n(.*?)```", text, re.S)
    (glsl,) = re.findall(r"```glsl\n(.*?)```", text, re.S)
    return py, glsl


def _frame(gl_ctx, mods, settings) -> np.ndarray:
    app = build_app(0, {"scene": "mesh", "mesh_size": 33, "settings": settings}, gl=gl_ctx,
                    size=(64, 36), script=None, mods=mods, use_entry_points=False)
    try:
        app.start()
        app.run_ticks(1)
        app.frame(0.0)
        assert not app.mod_reports, app.mod_reports
        return app.runtime.read_output()[..., :3].astype(np.float64)
    finally:
        app.close()


@pytest.mark.gl
def test_the_recipe_mod_greys_the_picture(gl_ctx, tmp_path):
    py, glsl = _recipe()
    (tmp_path / "desaturate.py").write_text(py)
    (tmp_path / "desaturate.frag").write_text(glsl)
    plain = _frame(gl_ctx, [], {})
    grey = _frame(gl_ctx, [str(tmp_path / "desaturate.py")], {"desaturate.amount": "1"})
    spread = lambda im: float((im.max(-1) - im.min(-1)).mean())  # noqa: E731
    assert spread(plain) > 10.0  # the sky and the land have colour
    assert spread(grey) < 1.5  # every pixel grey (8-bit rounding aside)
    assert abs(grey.mean() - plain.mean()) < 0.2 * plain.mean()  # the same light, no colour
