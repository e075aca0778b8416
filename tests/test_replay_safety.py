"""A replay never runs code it carries: mods are recorded by name and SHA-256 and loaded only
with --allow-mods and a matching file; events and config are validated by type and range."""

from __future__ import annotations

import json

import pytest

from engine.replay import Recording, ReplayError
from game.cli import main

MOD = """
import pathlib
pathlib.Path({marker!r}).write_text("ran")


def mod(app):
    pass
"""


@pytest.fixture()
def recorded(tmp_path):
    marker = tmp_path / "RAN"
    mod = tmp_path / "marker_mod.py"
    mod.write_text(MOD.format(marker=str(marker)))
    out = tmp_path / "m.replay"
    assert main(["record", "--ticks", "20", "--scene", "mesh", "--mod", str(mod),
                 "--out", str(out)]) == 0
    assert marker.exists()  # recording runs the mod the user named
    marker.unlink()
    return out, mod, marker


def test_replay_with_a_mod_does_not_run_it_without_allow_mods(recorded, capsys):
    out, mod, marker = recorded
    capsys.readouterr()
    assert main(["replay", str(out), "--verify"]) == 2
    err = capsys.readouterr().err
    assert not marker.exists()
    assert err.startswith("terra replay: error:") and "--allow-mods" in err
    assert err.count("\n") == 1
    entry = json.loads(next(line for line in out.read_text().splitlines()
                            if line.startswith("config "))[7:])["mods"][0]
    assert entry["name"] == "marker_mod" and len(entry["sha256"]) == 64


def test_allow_mods_loads_a_matching_file(recorded, capsys):
    out, mod, marker = recorded
    assert main(["replay", str(out), "--verify", "--allow-mods"]) == 0
    assert marker.exists() and "verified" in capsys.readouterr().out


def test_allow_mods_refuses_a_changed_file(recorded, capsys):
    out, mod, marker = recorded
    mod.write_text(mod.read_text() + "\n# changed\n")
    assert main(["replay", str(out), "--verify", "--allow-mods"]) == 2
    assert not marker.exists() and "SHA-256" in capsys.readouterr().err


def test_allow_mods_finds_a_moved_mod_by_name_and_hash(recorded, tmp_path, capsys):
    out, mod, marker = recorded
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    mod.rename(moved / mod.name)
    assert main(["replay", str(out), "--allow-mods"]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["replay", str(out), "--allow-mods", "--mod", str(moved / mod.name)]) == 0


def test_mod_paths_without_hashes_are_refused(tmp_path, capsys):
    marker = tmp_path / "RAN"
    mod = tmp_path / "old.py"
    mod.write_text(MOD.format(marker=str(marker)))
    rec = tmp_path / "old.replay"
    rec.write_text("terra-replay 1\nseed 0\nconfig " + json.dumps({"scene": "mesh", "mods": [str(mod)]})
                   + "\nhash-every 1\nticks 1\nend 0 x\n")
    for extra in ([], ["--allow-mods"]):
        assert main(["replay", str(rec), *extra]) == 2
        assert "without a content hash" in capsys.readouterr().err
    assert not marker.exists()


@pytest.mark.parametrize("line, why", [
    ("e 1 key W", "key event"),
    ("e 1 key W hold", "key event"),
    ("e 1 move nan 0", "not a finite"),
    ("e 1 move abc 0", "expected a number"),
    ("e 1 move 1e9 0", "within"),
    ("e 1 warp 3", "unknown event type"),
])
def test_bad_events_are_refused(line, why):
    text = f"terra-replay 1\nseed 0\nconfig {{}}\nhash-every 1\nticks 5\n{line}\nend 0 x\n"
    with pytest.raises(ReplayError, match=f":6: malformed.*{why}"):
        Recording.loads(text, "f.replay")


@pytest.mark.parametrize("line", ["seed -1", "seed 4294967296", "ticks 1e9", "ticks 1000000000",
                                  "ticks -5", 'config {"world_size": 2000000}',
                                  'config {"time_of_day": NaN}', 'config {"spacing": "x"}'])
def test_bad_header_values_are_refused(line):
    with pytest.raises(ReplayError, match=":2: malformed"):
        Recording.loads(f"terra-replay 1\n{line}\nend 0 x\n", "f.replay")


INTERRUPT = """
import os
import signal
import time

from engine.schedule import Phase, System


class CtrlC(System):
    name = "ctrl_c"
    phase = Phase.SIM
    after = ("camera",)

    def run(self, app, dt):
        if app.clock.tick == 50:
            os.kill(os.getpid(), signal.SIGINT)  # the user's Ctrl-C half way through a tick
            time.sleep(5)  # (a mod raising KeyboardInterrupt itself is only dropped)


def mod(app):
    app.add_system(CtrlC())
"""


def test_ctrl_c_during_record_still_writes_a_replay_that_verifies(tmp_path, capsys):
    mod = tmp_path / "ctrl_c.py"
    mod.write_text(INTERRUPT)
    out = tmp_path / "cut.replay"
    assert main(["record", "--ticks", "200", "--scene", "mesh", "--mod", str(mod),
                 "--out", str(out)]) == 130
    assert "recorded 50 ticks before the interruption" in capsys.readouterr().out
    rec = Recording.load(out)
    assert rec.ticks == 50 and not rec.modified
    assert main(["replay", str(out), "--verify", "--allow-mods"]) == 0
    assert "50 hash checks match" in capsys.readouterr().out


def test_a_recorded_name_cannot_label_another_file(recorded, tmp_path, capsys):
    """The recorded name and hash identify a mod together: a recording that names a harmless
    mod but points at another file (with that file's hash) is refused, and nothing runs."""
    out, mod, marker = recorded
    evil = tmp_path / "elsewhere.py"
    evil.write_text(MOD.format(marker=str(marker)) + "\n# another file\n")
    text = out.read_text()
    head, _, rest = text.partition("\nconfig ")
    config_line, _, tail = rest.partition("\n")
    config = json.loads(config_line)
    config["mods"] = [{"name": "harmless_lighting", "path": str(evil.resolve()),
                       "sha256": __import__("engine.replay_checks").replay_checks.mod_digest(evil)}]
    forged = tmp_path / "forged.replay"
    forged.write_text(f"{head}\nconfig {json.dumps(config)}\n{tail}")
    capsys.readouterr()
    assert main(["replay", str(forged), "--verify", "--allow-mods"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("terra replay: error:") and err.count("\n") == 1
    assert "harmless_lighting" in err and "elsewhere.py" in err
    assert not marker.exists()


def test_allow_mods_names_the_files_it_loads(recorded, capsys):
    out, mod, marker = recorded
    capsys.readouterr()
    assert main(["replay", str(out), "--verify", "--allow-mods"]) == 0
    err = capsys.readouterr().err
    assert f"loading mod marker_mod from {mod}" in err and "matches the recording" in err
