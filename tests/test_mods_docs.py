"""The worked examples in docs/mods.md load as mods and do what the page says, and its
commands run."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import esper
import pytest

from engine.components import Camera, Sun
from game.scene import build_app

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "mods.md"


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


def _commands() -> list[list[str]]:
    """The page's `terra ...` command lines (indented blocks), split like a shell would."""
    return [shlex.split(line.strip()) for line in DOC.read_text().splitlines()
            if line.startswith("    terra ") and ": error:" not in line]


@pytest.mark.slow
@pytest.mark.gl
def test_the_commands_run(tmp_path):
    """Each command as printed, on the small mesh scene, its files under tmp_path."""
    commands = _commands()
    assert [c[1] for c in commands] == ["render", "record", "replay"]
    for words in commands:
        args = [str(tmp_path / w) if w.endswith(".replay") else w for w in words[1:]]
        if args[0] in ("render", "record"):
            args += ["--scene", "mesh", "--size", "64x36", "--no-entry-point-mods"]
        if args[0] == "render":
            args += ["--out", str(tmp_path / "render")]
        res = subprocess.run([sys.executable, "-m", "game.cli", *args], capture_output=True,
                             text=True, timeout=300, cwd=ROOT)
        assert res.returncode == 0 and "failed" not in res.stderr, (words, res.stderr)
    assert "replay verified: 60 ticks" in res.stdout
