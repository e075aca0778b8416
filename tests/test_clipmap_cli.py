"""`terra render --debug clipmap-levels|wireframe` and the clipmap demo scene."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from game.cli import main

pytestmark = pytest.mark.gl


def test_render_debug_levels_colours_the_terrain_by_level(tmp_path, capsys) -> None:
    out = tmp_path / "levels.png"
    assert main(["render", "--debug", "clipmap-levels", "--size", "96x64", "--out", str(out)]) == 0
    img = np.asarray(Image.open(out)).astype(int)
    bottom = img[-8:].reshape(-1, 3).mean(axis=0)  # nearest ground: level 0, drawn red
    assert bottom[0] > bottom[1] + 40 and bottom[0] > bottom[2] + 40


def test_debug_view_without_a_clipmap_is_a_clear_error(tmp_path, capsys) -> None:
    args = ["render", "--scene", "mesh", "--debug", "wireframe", "--size", "32x32",
            "--out", str(tmp_path / "x.png")]
    assert main(args) == 2
    assert "has no clipmap terrain" in capsys.readouterr().err
