"""Seeking in replays: snapshots beside the file, `--to TICK` reaching the same state as a
run from the first tick, `--dump` naming the fields of a divergence, and bad snapshots
refused with one error line."""

from __future__ import annotations

import json
from pathlib import Path

import esper
import numpy as np
import pytest

from engine.components import Sun
from engine.input import ScriptedInput
from engine.replay import Recorder, Recording, ReplayError, record, snapshot_path
from engine.replay_seek import SnapshotFile, seek
from engine.snapshot import SnapshotError, decode, encode, restore_snapshot, take_snapshot
from game.cli import main
from game.input_scripts import flyover
from game.scene import DEFAULT_CONFIG, build_app

MESH = {"scene": "mesh", "input_script": "flyover"}


def make_app(rec: Recording):  # type: ignore[no-untyped-def]
    return build_app(rec.seed, rec.config, gl=None, script=None, use_entry_points=False)


def _record(path: Path, config: dict, ticks: int, every: int) -> Recording:
    app = build_app(7, config, gl=None, script=None, use_entry_points=False)
    try:
        rec = record(app, ScriptedInput(flyover), ticks, 1, every)
    finally:
        app.close()
    rec.save(path)
    return Recording.load(path)


@pytest.fixture(scope="module")
def mesh_replay(tmp_path_factory):
    path = tmp_path_factory.mktemp("seek") / "mesh.replay"
    return path, _record(path, MESH, 120, 25)


def test_snapshots_lie_beside_the_file_and_make_it_version_3(mesh_replay):
    path, rec = mesh_replay
    assert sorted(rec.snapshots) == [24, 49, 74, 99]
    assert path.read_text().startswith("terra-replay 3\n") and not rec.modified
    assert snapshot_path(path).stat().st_size == sum(r.length for r in rec.snapshots.values())
    state = SnapshotFile(rec, snapshot_path(path)).load(49)
    assert {"camera/Camera.position", "sun/Sun.time_of_day", "input/InputState.held",
            "app/settings"} <= set(state)
    plain = Recording(seed=1, config={}, ticks=1, hashes={0: {"sun": "ab"}})
    assert plain.dumps().startswith("terra-replay 2\n")  # no snapshots: what older terra reads


@pytest.mark.parametrize("tick", [0, 24, 25, 60, 99, 119])
def test_seek_reaches_the_recorded_state(mesh_replay, tick):
    path, rec = mesh_replay
    result = seek(rec, make_app, tick, SnapshotFile(rec, snapshot_path(path)))
    try:
        assert result.app.state_hashes() == rec.hashes[tick]
        assert result.app.clock.tick == tick + 1
    finally:
        result.app.close()
    below = [t for t in rec.snapshots if t < tick]
    assert result.start == (max(below) if below else None)
    assert result.ran == tick - (result.start if result.start is not None else -1)
    assert result.divergence is None and result.checks == result.ran


def test_restore_puts_back_cameras_settings_and_random_generators(mesh_replay):
    _, rec = mesh_replay
    a, b = make_app(rec), make_app(rec)
    try:
        a.run_ticks(30)
        a.settings.set("bloom.intensity", 0.25)
        gen = a.rng("mod_noise")
        gen.random(5)
        b.run_ticks(0)
        b_gen = b.rng("mod_noise")
        restore_snapshot(b, decode(encode(take_snapshot(a))))
        assert b.settings.value("bloom.intensity") == 0.25
        assert b_gen.random() == gen.random()
        assert take_snapshot(b)["camera/Camera.position"].tolist() == \
            take_snapshot(a)["camera/Camera.position"].tolist()
    finally:
        a.close()
        b.close()


def test_cli_seek_prints_the_state_hashes_of_the_tick(mesh_replay, capsys):
    path, rec = mesh_replay
    assert main(["replay", str(path), "--to", "80"]) == 0
    out = capsys.readouterr().out
    assert "from the snapshot of tick 74: 6 ticks run" in out
    line = next(ln for ln in out.splitlines() if ln.startswith("state "))
    assert dict(p.split("=") for p in line.split()[1:]) == rec.hashes[80]


def test_seek_in_an_edited_file_says_so(mesh_replay, tmp_path, capsys):
    replay, _ = _copy(mesh_replay, tmp_path)
    replay.write_text(replay.read_text().replace("e 40 ", "e 41 ", 1))
    assert main(["replay", str(replay), "--to", "30"]) == 0
    assert "was modified after recording (checksum mismatch)" in capsys.readouterr().err


def test_seek_without_the_snapshots_file_runs_from_the_first_tick(mesh_replay, tmp_path,
                                                                  capsys):
    path, rec = mesh_replay
    alone = tmp_path / "alone.replay"
    alone.write_bytes(path.read_bytes())
    assert main(["replay", str(alone), "--to", "30"]) == 0
    out, err = capsys.readouterr()
    assert "is missing: running from the first tick" in err and "31 ticks run" in out


# --- bad snapshots, bad arguments: one error line, exit 2 --------------------------------

def _copy(mesh_replay, tmp_path: Path) -> tuple[Path, Path]:
    path, _ = mesh_replay
    dst = tmp_path / "c.replay"
    dst.write_bytes(path.read_bytes())
    snapshot_path(dst).write_bytes(snapshot_path(path).read_bytes())
    return dst, snapshot_path(dst)


def _replace_snapshot(replay: Path, tick: int, blob: bytes) -> None:
    """Put `blob` at the end of the snapshots file and point tick's line (with a matching
    digest) at it, as someone editing both files would."""
    from engine.replay import snapshot_digest

    side = snapshot_path(replay)
    offset = side.stat().st_size
    with side.open("ab") as f:
        f.write(blob)
    lines = replay.read_text().splitlines()
    lines = [f"s {tick} {offset} {len(blob)} {snapshot_digest(blob)}"
             if ln.startswith(f"s {tick} ") else ln for ln in lines]
    replay.write_text("\n".join(lines) + "\n")


def _error(argv: list[str], capsys) -> str:
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("terra replay: error: ") and err.count("\n") == 1, err
    return err


def test_truncated_snapshots_file(mesh_replay, tmp_path, capsys):
    replay, side = _copy(mesh_replay, tmp_path)
    side.write_bytes(side.read_bytes()[:-100])
    assert "snapshot of tick 99: truncated" in _error(["replay", str(replay), "--to", "110"],
                                                      capsys)


def test_corrupt_snapshot_fails_its_digest(mesh_replay, tmp_path, capsys):
    replay, side = _copy(mesh_replay, tmp_path)
    data = bytearray(side.read_bytes())
    data[-50] ^= 0xFF  # inside the last snapshot, of tick 99
    side.write_bytes(bytes(data))
    err = _error(["replay", str(replay), "--to", "119"], capsys)
    assert "modified after recording (digest mismatch)" in err


def test_garbage_with_a_matching_digest_is_corrupt(mesh_replay, tmp_path, capsys):
    replay, _ = _copy(mesh_replay, tmp_path)
    _replace_snapshot(replay, 74, b"not an npz at all" * 10)
    assert "snapshot of tick 74: corrupt" in _error(["replay", str(replay), "--to", "80"],
                                                    capsys)


def test_nan_in_a_snapshot_is_refused(mesh_replay, tmp_path, capsys):
    replay, _ = _copy(mesh_replay, tmp_path)
    rec = Recording.load(replay)
    state = SnapshotFile(rec, snapshot_path(replay)).load(74)
    state["camera/Camera.position"][0, 1] = np.nan
    _replace_snapshot(replay, 74, encode(state))
    err = _error(["replay", str(replay), "--to", "80"], capsys)
    assert "camera/Camera.position holds values that are not finite" in err


def test_pickled_objects_are_refused():
    with pytest.raises(SnapshotError, match="corrupt"):
        decode(encode({"x/y": np.array([object()], dtype=object)}))


def test_huge_snapshots_are_refused(mesh_replay, tmp_path, capsys, monkeypatch):
    replay, _ = _copy(mesh_replay, tmp_path)
    big = encode({"camera/Camera.position": np.zeros((1 << 16, 3))})  # zeros pack small
    _replace_snapshot(replay, 74, big)
    monkeypatch.setattr("engine.snapshot.MAX_SNAPSHOT_BYTES", 1 << 20)
    assert "over the 1048576 limit" in _error(["replay", str(replay), "--to", "80"], capsys)
    text = replay.read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("s 74 "))
    parts = line.split()
    replay.write_text(text.replace(line, " ".join(parts[:3] + [str(1 << 41)] + parts[4:])))
    err = _error(["replay", str(replay), "--to", "80"], capsys)
    assert "malformed line" in err and "below" in err


def test_snapshots_file_that_is_a_directory(mesh_replay, tmp_path, capsys):
    replay, side = _copy(mesh_replay, tmp_path)
    side.unlink()
    side.mkdir()
    assert "is a directory" in _error(["replay", str(replay), "--to", "80"], capsys)


def test_snapshot_of_another_scene_does_not_fit(mesh_replay, tmp_path, capsys):
    replay, _ = _copy(mesh_replay, tmp_path)
    rec = Recording.load(replay)
    state = SnapshotFile(rec, snapshot_path(replay)).load(74)
    state["camera/Camera.position"] = np.zeros((2, 3))
    state["ghost/Thing.x"] = np.zeros(1)
    _replace_snapshot(replay, 74, encode(state))
    assert "system(s) ghost that this app does not run" in _error(
        ["replay", str(replay), "--to", "80"], capsys)
    del state["ghost/Thing.x"]
    _replace_snapshot(replay, 74, encode(state))
    assert "state of system 'camera' does not fit" in _error(
        ["replay", str(replay), "--to", "80"], capsys)


@pytest.mark.parametrize("argv, why", [
    (["--to", "120"], "has ticks 0..119"),
    (["--to", "-1"], "--to"),
    (["--dump", "d"], "--dump DIR needs --verify"),
    (["--verify", "--dump", "d", "--to", "3"], "cannot be combined"),
])
def test_bad_seek_arguments(mesh_replay, tmp_path, capsys, argv, why):
    path, _ = mesh_replay
    argv = [str(tmp_path / a) if a == "d" else a for a in argv]
    assert why in _error(["replay", str(path), *argv], capsys)


@pytest.mark.parametrize("line, why", [
    ("s 3 0 10", "not enough values"),
    ("s 3 0 0 " + "a" * 32, "length"),
    ("s 3 0 10 xyz", "32 hex digits"),
    ("s 9 0 10 " + "a" * 32, "outside 0..4"),
    ("snapshot-every 0", "snapshot-every must be"),
])
def test_malformed_snapshot_lines(line, why):
    text = f"terra-replay 3\nseed 0\nconfig {{}}\nhash-every 1\nticks 5\n{line}\nend 0 x\n"
    with pytest.raises(ReplayError, match=f":6: malformed.*{why}"):
        Recording.loads(text, "f.replay")


# --- dumping a divergence ---------------------------------------------------------------

def test_dump_names_the_component_and_field_that_diverge(tmp_path, capsys, monkeypatch):
    from systems.sun import SunSystem

    path = tmp_path / "d.replay"
    _record(path, MESH, 60, 10)
    run = SunSystem.run

    def drifting(self, app, dt):  # the replay's sun runs fast from tick 35 on
        run(self, app, dt)
        if app.clock.tick >= 35:
            for _, sun in esper.get_component(Sun):
                sun.time_of_day += 1e-6

    monkeypatch.setattr(SunSystem, "run", drifting)
    out = tmp_path / "dump"
    capsys.readouterr()
    assert main(["replay", str(path), "--verify", "--dump", str(out)]) == 1
    err = capsys.readouterr().err
    assert "replay diverges at tick 35: sun" in err
    assert "states at tick 39 (first divergence at 35): 1 field(s) differ: " \
           "sun/Sun.time_of_day" in err
    diff = json.loads((out / "diff.json").read_text())
    assert diff["tick"] == 39 and diff["diverged_at"] == 35
    [d] = diff["differences"]
    assert (d["system"], d["field"]) == ("sun", "Sun.time_of_day")
    assert d["replayed"] - d["recorded"] == pytest.approx(5e-6)
    with np.load(out / "recorded.npz") as a, np.load(out / "replayed.npz") as b:
        assert a["camera/Camera.position"].tolist() == b["camera/Camera.position"].tolist()
        assert a["sun/Sun.time_of_day"][0] != b["sun/Sun.time_of_day"][0]


# --- with the river's SPH water ---------------------------------------------------------

@pytest.mark.slow
@pytest.mark.opencl
@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_seek_with_sph_water_matches_a_run_from_the_first_tick(tmp_path, monkeypatch, solver):
    monkeypatch.setitem(DEFAULT_CONFIG, "world_size", 257)
    monkeypatch.setitem(DEFAULT_CONFIG, "clipmap_n", 31)
    monkeypatch.setitem(DEFAULT_CONFIG, "clipmap_levels", 2)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    config = {**MESH, "scene": "world", "stream_sync": True, "river_water": True,
              "settings": {"sph.enabled": "true", "sph.particles": "256", "sph.solver": solver}}
    path = tmp_path / "sph.replay"
    rec = _record(path, config, 150, 40)
    assert all("sph" in h for h in rec.hashes.values())
    snaps = SnapshotFile(rec, snapshot_path(path))
    assert "sph/FluidState.positions" in snaps.load(79)
    for tick in (45, 80, 149):
        result = seek(rec, make_app, tick, snaps)
        try:
            assert result.start is not None and result.ran < tick
            assert result.app.state_hashes() == rec.hashes[tick], tick
        finally:
            result.app.close()


def test_a_restored_streaming_ring_keeps_its_centre_not_the_cameras(tmp_path, monkeypatch):
    """The ring moves only once the camera is `threshold` blocks off its centre, so where it
    lies depends on the path; a snapshot keeps it (a seek far from the start had another
    ring, and other vegetation, than the recorded run before)."""
    from engine.components import Camera
    from engine.world.terrain_view import TerrainView

    monkeypatch.setitem(DEFAULT_CONFIG, "world_size", 257)
    monkeypatch.setitem(DEFAULT_CONFIG, "clipmap_n", 31)
    monkeypatch.setitem(DEFAULT_CONFIG, "clipmap_levels", 2)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    config = {"input_script": "idle", "stream_sync": True, "ring": 3}
    a = build_app(3, config, gl=None, script=None, use_entry_points=False)
    b = build_app(3, config, gl=None, script=None, use_entry_points=False)
    try:
        a.run_ticks(1)
        b.run_ticks(1)
        view = a.resources[TerrainView]
        span = view.block_size * view.spacing
        a.activate()
        cam = esper.get_component(Camera)[0][1]
        x, y, z = cam.position
        start = view.center
        far = (start[0] + view.threshold + 2, start[1])
        cam.position = ((far[0] + 0.5) * span, y, z)
        a.run_ticks(1)
        assert view.center[0] == far[0]
        cam.position = ((far[0] - view.threshold + 0.5) * span, y, z)  # back, inside the band
        a.run_ticks(1)
        a.activate()
        assert view.center[0] == far[0] and view.camera_block[0] == far[0] - view.threshold
        restore_snapshot(b, decode(encode(take_snapshot(a))))
        a.run_ticks(1)
        b.run_ticks(1)
        assert b.resources[TerrainView].center == view.center
        assert b.state_hashes() == a.state_hashes()
    finally:
        a.close()
        b.close()


def test_record_writes_snapshots_by_default_and_none_with_0(tmp_path, capsys):
    with_snaps, without = tmp_path / "a.replay", tmp_path / "b.replay"
    assert main(["record", "--scene", "mesh", "--ticks", "30", "--snapshot-every", "10",
                 "--out", str(with_snaps)]) == 0
    assert "3 snapshots of" in capsys.readouterr().out
    assert main(["record", "--scene", "mesh", "--ticks", "30", "--snapshot-every", "0",
                 "--out", str(without)]) == 0
    assert not snapshot_path(without).exists()
    assert without.read_text().startswith("terra-replay 2\n")  # as an older terra wrote it
    assert main(["replay", str(without), "--to", "12"]) == 0
    assert "from the first tick: 13 ticks run" in capsys.readouterr().out
    assert main(["replay", str(without), "--verify"]) == 0


def test_dump_without_snapshots_writes_the_replayed_state_and_says_why(tmp_path, capsys,
                                                                       monkeypatch):
    from systems.sun import SunSystem

    path = tmp_path / "n.replay"
    assert main(["record", "--scene", "mesh", "--ticks", "20", "--snapshot-every", "0",
                 "--out", str(path)]) == 0
    monkeypatch.setattr(SunSystem, "state_hash", lambda self, app: b"other")
    out = tmp_path / "dump"
    capsys.readouterr()
    assert main(["replay", str(path), "--verify", "--dump", str(out)]) == 1
    err = capsys.readouterr().err
    assert "dumped the replayed state of tick 0 (the recording has no snapshot" in err
    diff = json.loads((out / "diff.json").read_text())
    assert diff["recorded"] is None and diff["component"] == "sun"
    assert (out / "replayed.npz").exists() and not (out / "recorded.npz").exists()


def test_an_interrupted_recording_keeps_only_the_snapshots_it_has_hashes_for(tmp_path):
    app = build_app(7, MESH, gl=None, script=None, use_entry_points=False)
    try:
        app.run_ticks(0)
        recorder = Recorder(app, ScriptedInput(flyover), hash_every=10, snapshot_every=5)
        app.run_ticks(17)
        rec = recorder.finish(app, interrupted=True)
    finally:
        app.close()
    assert rec.ticks == 10 and sorted(rec.blobs) == [4, 9]
