"""`terra gallery` at a tiny size: every sheet written whole, one labelled tile per view,
each tile a picture; the effects' pairs differ where the effect shows; bad input is one
error line."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from game.cli import main
from game.gallery import SHEETS

W, H = 48, 27
LABEL = 14  # the label strip above each tile (game.gallery.sheet_image)


def _tiles(path, per_row: int, count: int) -> list[np.ndarray]:
    img = np.asarray(Image.open(path).convert("RGB")).astype(np.float64)
    out = []
    for i in range(count):
        x, y = (i % per_row) * (W + 4), (i // per_row) * (H + LABEL + 4) + LABEL
        out.append(img[y:y + H, x:x + W])
    return out


@pytest.mark.gl
def test_gallery_writes_every_sheet_with_a_picture_per_view(tmp_path, capsys):
    assert main(["gallery", "--out", str(tmp_path / "g"), "--size", f"{W}x{H}",
                 "--no-entry-point-mods"]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(tmp_path / "g" / f"{n}.png") for n in SHEETS]
    for name, (per_row, views) in SHEETS.items():
        path = tmp_path / "g" / f"{name}.png"
        rows = -(-len(views) // per_row)
        assert Image.open(path).size == (per_row * (W + 4) - 4, rows * (H + LABEL + 4) - 4)
        tiles = _tiles(path, per_row, len(views))
        for view, tile in zip(views, tiles, strict=True):
            assert tile.std() > 3.0, (name, view.label)  # a picture, not a cleared target
    per_row, views = SHEETS["effects"]
    effects = _tiles(tmp_path / "g" / "effects.png", per_row, len(views))
    for i in range(0, len(views), 2):  # each effect changes its showcase view (but bloom:
        if views[i].label.startswith("bloom"):  # at 48x27 the sun is under a pixel, too
            continue  # dim to bloom; tests/test_showcase_effects.py measures it at 160x90)
        change = np.abs(effects[i] - effects[i + 1]).max()
        assert change >= 4.0, (views[i].label, change)
    assert sorted(p.name for p in (tmp_path / "g").iterdir()) == sorted(f"{n}.png" for n in SHEETS)


@pytest.mark.parametrize("argv, message", [
    (["--scene", "mesh"], "the gallery needs the world scene's named cameras"),
    (["--sheet", "nosuch"], "invalid choice: 'nosuch'"),
])
def test_bad_gallery_input_is_one_error_line(tmp_path, capsys, argv, message):
    assert main(["gallery", "--out", str(tmp_path / "g"), "--size", "16x9", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("terra gallery: error:") and message in err[0]


def test_gallery_out_must_be_a_folder(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert main(["gallery", "--out", str(tmp_path / "file"), "--size", "16x9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists and is not a folder" in err[0]
