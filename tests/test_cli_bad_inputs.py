"""A matrix of user mistakes across every subcommand: each is one line on stderr starting with
`terra`, exit status 2, and never a traceback -- and none of them starts real work."""

from __future__ import annotations

import os

import pytest

from game.cli import main

# Placeholders replaced per test: {tmp} a folder, {file} an existing text file, {fifo} a FIFO,
# {bin} a binary file, {utf16} a UTF-16 file, {replay} a bad replay, {toml} a bad recipe.
BAD: list[tuple[str, ...]] = [
    # the top level
    ("nope",),
    ("--frobnicate",),
    # play / demo
    ("play", "--size", "0x0"),
    ("play", "--seed", "-1"),
    ("play", "--frames", "-3"),
    ("play", "--mod", "{tmp}/missing_mod.py"),
    ("play", "--record", "{tmp}"),
    ("play", "--world", "{tmp}/missing.terra"),
    ("demo", "--frames", "abc"),
    ("demo", "--size", "99999x10"),
    ("demo", "--out", "{file}/sub"),
    # render
    ("render", "--seed", "-1"),
    ("render", "--seed", "99999999999999999999"),
    ("render", "--size", "big"),
    ("render", "--size", "10x"),
    ("render", "--frames", "0"),
    ("render", "--frames", "1e9"),
    ("render", "--ticks-per-frame", "100000000"),
    ("render", "--ticks-per-frame", "-1"),
    ("render", "--time-of-day", "nan"),
    ("render", "--time-of-day", "inf"),
    ("render", "--time-of-day", "7"),
    ("render", "--out", "{file}/x.png"),
    ("render", "--out", "{tmp}/x.avi"),
    ("render", "--out", "/proc/x.png"),
    ("render", "--script", "nosuch", "--out", "{tmp}/r"),
    ("render", "--scene", "moon"),
    ("render", "--debug", "everything"),
    ("render", "--world", "{fifo}"),
    ("render", "--world", "{tmp}"),
    ("render", "--world", "{file}"),
    ("render", "--scene", "mesh", "--world", "{file}"),
    ("render", "--mod", "{tmp}/typo.py", "--out", "{tmp}/r"),
    ("render", "--frames", "100000", "--size", "8192x8192", "--out", "{tmp}/r"),
    # record / replay
    ("record", "--ticks", "0", "--out", "{tmp}/a.replay"),
    ("record", "--ticks", "1e9", "--out", "{tmp}/a.replay"),
    ("record", "--hash-every", "-2", "--out", "{tmp}/a.replay"),
    ("record", "--input-script", "nope", "--out", "{tmp}/a.replay"),
    ("record", "--out", "{tmp}"),
    ("record", "--ticks", "5"),
    ("replay",),
    ("replay", "{tmp}/missing.replay"),
    ("replay", "{tmp}"),
    ("replay", "{fifo}"),
    ("replay", "{bin}"),
    ("replay", "{utf16}"),
    ("replay", "{replay}"),
    # profile / graph
    ("profile", "--frames", "0"),
    ("profile", "--frames", "x"),
    ("profile", "--out", "{file}"),
    ("profile", "--compare", "{tmp}"),
    ("profile", "--compare", "{tmp}", "{tmp}"),
    ("profile", "--compare", "{file}", "{tmp}/missing"),
    ("profile", "--compare", "{fifo}", "{fifo}"),
    ("profile", "--compare", "{tmp}", "{tmp}", "--warmup", "-1"),
    ("profile", "--compare", "{tmp}", "{tmp}", "--alpha", "nan"),
    ("graph", "--max-units", "0"),
    ("graph", "--size", "1x1"),
    ("graph", "--seed", "abc"),
    # worldgen
    ("worldgen", "--size", "2"),
    ("worldgen", "--size", "2000000"),
    ("worldgen", "--size", "abc"),
    ("worldgen", "--seed", "-1"),
    ("worldgen", "--method", "fractal"),
    ("worldgen", "--workers", "0"),
    ("worldgen", "--config", "{tmp}/missing.toml"),
    ("worldgen", "--config", "{bin}"),
    ("worldgen", "--config", "{utf16}"),
    ("worldgen", "--config", "{fifo}"),
    ("worldgen", "--config", "{toml}"),
    ("worldgen", "--size", "65", "--preview", "{tmp}/x.toml"),
    ("worldgen", "--size", "65", "--preview", "{file}/x.png"),
    ("worldgen", "--size", "65", "--dump-recipe", "{tmp}"),
    ("worldgen", "--size", "65", "--out", "{tmp}"),
    ("worldgen", "--size", "65", "--out", "{file}/w.terra"),
    ("worldgen", "--size", "65", "--out", "{tmp}/w.terra", "--scheduler", "garbage"),
    ("worldgen", "--size", "65", "--out", "{tmp}/w.terra", "--block-size", "100"),
    ("worldgen", "--size", "65", "--out", "{tmp}/w.terra", "--block-size", "0"),
    ("worldgen", "--size", "65", "--out", "{tmp}/w.terra", "--tile-blocks", "0"),
    ("worldgen", "--size", "65", "--out", "{tmp}/w.terra", "--codec", "png"),
    ("worldgen", "--size", "65", "--out", "{tmp}/w.terra", "--workers", "2", "--scheduler",
     "tcp://127.0.0.1:1"),
    # assets
    ("assets",),
    ("assets", "build", "--only", "baobab", "--out", "{tmp}/m"),
    ("assets", "build", "--seed", "-5"),
    ("assets", "build", "--only"),
    ("assets", "build", "--out", "{file}"),
    ("assets", "preview", "--size", "huge"),
    ("assets", "preview", "--out", "{tmp}/p.jpg"),
    # obj
    ("obj",),
    ("obj", "info"),
    ("obj", "info", "{tmp}/missing.obj"),
    ("obj", "info", "{tmp}"),
    ("obj", "info", "{fifo}"),
    ("obj", "info", "{bin}"),
    ("obj", "info", "{utf16}"),
    # sph
    ("sph",),
    ("sph", "bench", "--particles", "0"),
    ("sph", "bench", "--particles", "1e9"),
    ("sph", "bench", "--particles", "1000000000"),
    ("sph", "bench", "--substeps", "1000000000"),
    ("sph", "bench", "--grid", "hash"),
    ("sph", "scene", "waterfall"),
    ("sph", "scene", "dambreak", "--steps", "1e9"),
    ("sph", "scene", "dambreak", "--steps", "1000000000"),
    ("sph", "scene", "dambreak", "--steps", "0"),
    ("sph", "scene", "dambreak", "--video", "/proc/x.mp4"),
    ("sph", "scene", "dambreak", "--video", "{tmp}/x.gif"),
    ("sph", "scene", "dambreak", "--video", "{tmp}/x.avi"),
    # settings, and --set on the engine commands
    ("settings", "--mod", "{tmp}/missing.py"),
    ("settings", "--json", "extra"),
    ("render", "--set", "nonsense"),
    ("render", "--set", "=3"),
    ("graph", "--set", "shadow.enabled"),
    ("graph", "--set", "no_such.key=1"),
    ("graph", "--set", "shadow.enabled=maybe"),
    # verify
    ("verify",),
    ("verify", "{tmp}/missing.terra"),
    ("verify", "{tmp}"),
    ("verify", "{fifo}"),
    ("verify", "{file}"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad")
    (tmp / "plain.txt").write_text("hello\n")
    fifo = tmp / "pipe"
    os.mkfifo(fifo)
    (tmp / "blob.bin").write_bytes(bytes(range(256)) * 64)
    (tmp / "u16.txt").write_bytes("terra-replay 1\nseed = 3\n".encode("utf-16"))
    (tmp / "bad.replay").write_text("terra-replay 1\nseed 0\nticks 5\ne 1 key W\nend 0 x\n")
    (tmp / "bad.toml").write_text("seed = 1\nsize = 65\nbase = inf\n")
    return {"tmp": str(tmp), "file": str(tmp / "plain.txt"), "fifo": str(fifo),
            "bin": str(tmp / "blob.bin"), "utf16": str(tmp / "u16.txt"),
            "replay": str(tmp / "bad.replay"), "toml": str(tmp / "bad.toml")}


def test_matrix_has_every_subcommand_and_enough_cases():
    commands = {case[0] for case in BAD}
    assert {"play", "demo", "render", "record", "replay", "profile", "graph", "worldgen",
            "assets", "obj", "sph", "verify", "settings"} <= commands
    assert len(BAD) >= 60


@pytest.mark.parametrize("case", BAD, ids=[" ".join(c) for c in BAD])
def test_bad_input_is_one_line_and_exit_2(case, files, capsys):
    argv = [a.format(**files) for a in case]
    rc = main(argv)
    out = capsys.readouterr()
    assert rc == 2, out
    assert "Traceback" not in out.err and "Traceback" not in out.out
    lines = out.err.splitlines()
    assert len(lines) == 1, out.err
    assert lines[0].startswith("terra") and ": error: " in lines[0], lines[0]
