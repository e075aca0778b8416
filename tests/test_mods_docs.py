"""The worked examples in docs/mods.md load as mods and do what the page says."""

from __future__ import annotations

import re
from pathlib import Path

import esper

from engine.components import Camera, Sun
from game.scene import build_app

DOC = Path(__file__).resolve().parent.parent / "docs" / "mods.md"


def _examples() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)


def _run(tmp_path, code: str, ticks: int = 30):
    path = tmp_path / "example_mod.py"
    path.write_text(code)
    app = build_app(gl=None, script="flyover", mods=[path], use_entry_points=False,
                    config={"scene": "mesh"})
    app.run_ticks(ticks)
    return app


def test_doc_has_two_examples():
    assert len(_examples()) == 2


def test_fast_day_example(tmp_path):
    app = _run(tmp_path, _examples()[0])
    try:
        assert not app.mod_reports
        assert [s.day_length_s for _, s in esper.get_component(Sun)] == [20.0]
        assert "fast_day" in app.state_hashes()
    finally:
        app.close()


def test_sea_skimmer_example(tmp_path):
    app = _run(tmp_path, _examples()[1], ticks=120)
    try:
        assert not app.mod_reports
        (_, cam), = esper.get_component(Camera)
        assert 5.0 <= cam.position[1] <= 40.0  # the mesh scene's sea is at 0 m
        assert "sea_skimmer" in app.state_hashes()
    finally:
        app.close()
