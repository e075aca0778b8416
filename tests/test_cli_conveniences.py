"""Everyday use: --version, python -m game, help with descriptions and defaults, progress
only on a terminal, worldgen saying it resumes."""

from __future__ import annotations

import argparse
import io
import subprocess
import sys

import pytest

from game.cli import build_parser, main


def _leaf_parsers() -> dict[str, argparse.ArgumentParser]:
    out = {}

    def walk(p: argparse.ArgumentParser, prefix: str) -> None:
        subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs and prefix:
            out[prefix] = p
        for action in subs:
            for name, sp in action.choices.items():
                walk(sp, f"{prefix} {name}".strip())

    walk(build_parser(), "")
    return out


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith("terra ")


@pytest.mark.parametrize("package", ["game", "terra"])
def test_python_m_package(package):
    res = subprocess.run([sys.executable, "-m", package, "--version"], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0 and res.stdout.startswith("terra ")


@pytest.mark.parametrize("command", sorted(_leaf_parsers()))
def test_every_command_has_a_description_and_shows_defaults(command):
    p = _leaf_parsers()[command]
    assert p.description, f"terra {command} has no description"
    fmt = p._get_formatter()
    for action in p._actions:
        if action.option_strings and action.default not in (None, False, argparse.SUPPRESS,
                                                             []):
            assert "default" in fmt._get_help_string(action), (
                f"terra {command} {action.option_strings[0]}: default not shown")


def test_progress_bar_is_off_when_stderr_is_not_a_terminal(monkeypatch):
    from engine.progress import progress_bar

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with progress_bar(10, "x") as bar:
        bar.update(10)
    assert bar.disable and sys.stderr.getvalue() == ""


def test_worldgen_says_it_resumes(tmp_path, capsys):
    from engine.world.tiled_gen import generate_into_store
    from tests.world_fakes import fake_tile

    path = tmp_path / "w.terra"
    calls = []

    def stop_after_two(done, total):
        calls.append(done)
        if done == 2:
            raise KeyboardInterrupt

    kw = {"recipe": {"seed": 1}, "seed": 1, "block_size": 32, "tile_blocks": 1, "workers": 1,
          "tile_fn": fake_tile, "progress": False}
    with pytest.raises(KeyboardInterrupt):
        generate_into_store(path, 96, on_tile=stop_after_two, **kw)
    capsys.readouterr()
    generate_into_store(path, 96, **kw)
    assert "resuming: 2 of 9 tiles done" in capsys.readouterr().err
