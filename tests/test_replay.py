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
    assert verify(loaded, make_app) == (None, 600) and not loaded.modified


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
    rec = tamper(recording, tmp_path, line, changed)
    div, _ = verify(rec, make_app)
    assert rec.modified
    assert div is not None and div.tick == tick and div.component == "camera"
    assert f"tick {tick}" in str(div)


def test_tampered_hash_caught_at_its_tick(recording, tmp_path):
    hashes = recording.hashes[450]
    line = "h 450 " + " ".join(f"{k}={v}" for k, v in hashes.items())
    rec = tamper(recording, tmp_path, line, line.replace(f"sun={hashes['sun']}", "sun=" + "0" * 16))
    div, _ = verify(rec, make_app)
    assert (div.tick, div.component) == (450, "sun")


def test_dropped_release_caught(recording, tmp_path):
    rec = tamper(recording, tmp_path, "e 120 key E release\n", "")
    div, _ = verify(rec, make_app)
    assert div.tick == 120 and div.component in ("input", "camera")


def test_wrong_version_and_garbage(tmp_path):
    bad = tmp_path / "v4.replay"
    bad.write_text("terra-replay 4\nseed 0\n")
    with pytest.raises(ReplayError, match=r"v4.replay:1: .*version 4"):
        Recording.load(bad)
    bad.write_text("hello\n")
    with pytest.raises(ReplayError, match="not a terra replay"):
        Recording.load(bad)
    bad.write_text("terra-replay 1\nseed zero\n")
    with pytest.raises(ReplayError, match=r":2: malformed"):
        Recording.load(bad)
    with pytest.raises(ReplayError, match="cannot read"):
        Recording.load(tmp_path / "missing.replay")


def test_removed_hash_lines_and_truncation_are_caught(recording, tmp_path):
    text = recording.dumps()
    lines = text.splitlines(keepends=True)
    path = tmp_path / "cut.replay"
    path.write_text("".join(ln for ln in lines if not ln.startswith("h 2")))
    div, _ = verify(Recording.load(path), make_app)
    assert div.component == "hash line" and div.tick == 2
    path.write_text("".join(lines[:-1]))
    with pytest.raises(ReplayError, match="truncated"):
        Recording.load(path)
    path.write_text(text.replace("ticks 600", "ticks 5"))
    with pytest.raises(ReplayError, match=r"cut.replay:\d+: .*tick \d+ outside 0..4"):
        Recording.load(path)


def test_edited_file_whose_hashes_still_match_is_reported(recording, tmp_path):
    text = recording.dumps()
    end = text.rstrip("\n").rsplit("\n", 1)[1]
    path = tmp_path / "edit.replay"
    path.write_text(text.replace(end, end[:-4] + "beef"))
    rec = Recording.load(path)
    assert rec.modified
    div, checks = verify(rec, make_app)
    assert div.component == "checksum" and checks == 600 and "modified" in str(div)


def test_bad_headers_and_configs_are_clear_errors(tmp_path):
    path = tmp_path / "b.replay"
    for text, pattern in [("terra-replay \n", "not a terra replay"),
                          ("terra-replay 1\nconfig [1, 2]\n", r":2: .*JSON object"),
                          ("terra-replay 1\nhash-every 0\n", r":2: .*hash-every must be 1..3600"),
                          ("terra-replay 1\nticks 5\ne 2  key W press\n", r":3: .*empty field")]:
        path.write_text(text)
        with pytest.raises(ReplayError, match=pattern):
            Recording.load(path)
    bad = Recording(0, {"world_size": "abc"}, ticks=1)
    with pytest.raises(ReplayError, match="config cannot build the scene"):
        verify(bad, make_app)


def test_replay_with_blocks_streaming_in_during_the_run(tmp_path):
    """A world of small blocks and a small ring: the flight loads blocks tick by tick."""
    from engine.terrain import default_recipe
    from engine.world.terrain_view import TerrainView
    from engine.world.tiled_gen import generate_into_store

    recipe = default_recipe(257, 5)
    recipe.spacing = 2.0
    path = tmp_path / "small-blocks.terra"
    generate_into_store(path, 257, recipe=recipe, seed=5, block_size=16, tile_blocks=4, workers=1,
                        progress=False)
    config = {"world": str(path), "ring": 5, "stream_sync": True, "clipmap_n": 31,
              "clipmap_levels": 3, "vegetation": False}
    app = build_app(5, config, gl=None, script=None, use_entry_points=False)
    try:
        rec = record(app, ScriptedInput(flyover), 300)
        view = app.resources[TerrainView]
        assert view.disk_reads > 5 * 5  # blocks arrived after the first ring
    finally:
        app.close()
    assert verify(rec, make_app) == (None, 300)
