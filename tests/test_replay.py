"""Record and replay: identical hashes, tampering caught at the right tick, bad files."""

import pytest

from engine.input import ScriptedInput
from engine.replay import Recording, ReplayError, record, verify
from game.input_scripts import flyover
from game.scene import build_app


def make_app(rec):
    return build_app(rec.seed, rec.config, gl=None, script=None, use_entry_points=False)


@pytest.fixture(scope="module")
def recording():
    app = build_app(7, {"input_script": "flyover"}, gl=None, script=None, use_entry_points=False)
    try:
        return record(app, ScriptedInput(flyover), 600)
    finally:
        app.close()


def test_600_ticks_replay_identically(recording, tmp_path):
    assert recording.ticks == 600 and len(recording.hashes) == 600
    assert {"camera", "sun", "input"} <= set(recording.hashes[599])
    path = tmp_path / "run.replay"
    recording.save(path)
    loaded = Recording.load(path)
    assert loaded.events == recording.events and loaded.hashes == recording.hashes
    assert verify(loaded, make_app) is None


def test_camera_actually_moves(recording):
    assert recording.hashes[10]["camera"] != recording.hashes[300]["camera"]


def tamper(recording, tmp_path, old, new):
    path = tmp_path / "t.replay"
    text = recording.dumps()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return Recording.load(path)


def test_tampered_event_caught_at_its_tick(recording, tmp_path):
    tick = 312  # a mouse event every 4 ticks; change the one of tick 312
    line = next(f"e {tick} " + " ".join(ev) for ev in recording.events[tick])
    parts = line.split()
    changed = " ".join(parts[:-2] + [str(float(parts[-2]) + 5.0), parts[-1]])
    div = verify(tamper(recording, tmp_path, line, changed), make_app)
    assert div is not None and div.tick == tick and div.component == "camera"
    assert f"tick {tick}" in str(div)


def test_tampered_hash_caught_at_its_tick(recording, tmp_path):
    h = recording.hashes[450]["sun"]
    rec = tamper(recording, tmp_path, f"h 450 input={recording.hashes[450]['input']} "
                 f"camera={recording.hashes[450]['camera']} sun={h}",
                 f"h 450 input={recording.hashes[450]['input']} "
                 f"camera={recording.hashes[450]['camera']} sun={'0' * 16}")
    div = verify(rec, make_app)
    assert (div.tick, div.component) == (450, "sun")


def test_dropped_release_caught(recording, tmp_path):
    rec = tamper(recording, tmp_path, "e 120 key E release\n", "")
    div = verify(rec, make_app)
    assert div.tick == 120 and div.component in ("input", "camera")


def test_wrong_version_and_garbage(tmp_path):
    bad = tmp_path / "v2.replay"
    bad.write_text("terra-replay 2\nseed 0\n")
    with pytest.raises(ReplayError, match=r"v2.replay:1: .*version 2"):
        Recording.load(bad)
    bad.write_text("hello\n")
    with pytest.raises(ReplayError, match="not a terra replay"):
        Recording.load(bad)
    bad.write_text("terra-replay 1\nseed zero\n")
    with pytest.raises(ReplayError, match=r":2: malformed"):
        Recording.load(bad)
    with pytest.raises(ReplayError, match="cannot read"):
        Recording.load(tmp_path / "missing.replay")
