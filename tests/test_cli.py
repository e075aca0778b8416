"""The `terra` command line: help for every command, user mistakes without tracebacks."""

import subprocess
import sys

import pytest

from game.cli import build_parser, main

COMMANDS = ["play", "demo", "render", "record", "replay", "profile", "graph"]


def test_every_command_has_help(capsys):
    for cmd in COMMANDS:
        with pytest.raises(SystemExit) as exit_:
            main([cmd, "--help"])
        assert exit_.value.code == 0
        assert "usage: terra " + cmd in capsys.readouterr().out


def test_all_commands_registered():
    import argparse

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert set(COMMANDS) | {"settings"} <= set(sub.choices)


def run(*args):
    return subprocess.run([sys.executable, "-m", "game.cli", *args], capture_output=True, text=True)


def test_bad_replay_file_is_one_line_not_a_traceback(tmp_path):
    path = tmp_path / "x.replay"
    path.write_text("terra-replay 9\n")
    res = run("replay", str(path), "--verify")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "version 9" in res.stderr and res.stderr.count("\n") == 1


def test_unknown_script_and_bad_size():
    res = run("record", "--ticks", "5", "--input-script", "nope", "--out", "x.replay")
    assert res.returncode == 2 and "unknown input script 'nope'" in res.stderr
    assert "Traceback" not in res.stderr
    res = run("render", "--size", "big")
    assert res.returncode == 2 and "size must look like" in res.stderr


def test_record_and_replay_verify_via_cli(tmp_path):
    out = tmp_path / "f.replay"
    # the river's SPH water is not what this tests: its warm-up would triple the time
    assert run("record", "--ticks", "120", "--out", str(out),
               "--set", "sph.enabled=false").returncode == 0
    res = run("replay", str(out), "--verify")
    assert res.returncode == 0 and "verified" in res.stdout
    out.write_text(out.read_text().replace("e 60 key E press", "e 60 key S press"))
    res = run("replay", str(out), "--verify")
    assert res.returncode == 1 and "tick 60" in res.stderr


def test_graph_prints_units_and_aliasing():
    res = run("graph", "--size", "320x180")
    assert res.returncode == 0
    assert "lighting" in res.stdout and "unit" in res.stdout and "aliasing" in res.stdout
    res = run("graph", "--dot")
    assert res.stdout.startswith("digraph")


@pytest.mark.gl
def test_render_writes_png(tmp_path):
    out = tmp_path / "f.png"
    res = run("render", "--size", "64x40", "--out", str(out), "--set", "sph.enabled=false")
    assert res.returncode == 0 and out.exists() and str(out) in res.stdout
