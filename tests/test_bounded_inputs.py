"""Inputs that used to take hours or unbounded memory: each has a stated limit and is
either refused with one error line or done in bounded work (no timing asserts)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from engine.assets.obj import parse_obj
from engine.assets.triangulate import MAX_EAR_CLIP, ear_clip_batch
from game.cli import main


def _star(k: int, shift: float = 0.0) -> np.ndarray:
    """A concave k-corner star (alternate corners pulled in), counter-clockwise."""
    a = np.arange(k) * 2 * np.pi / k + shift
    r = np.where(np.arange(k) % 2 == 0, 1.0, 0.45 + 0.1 * np.sin(3 * a))
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def _area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _tri_area(p: np.ndarray, tris: np.ndarray) -> float:
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    return float(np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
                        - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])).sum() / 2)


@pytest.mark.slow
def test_obj_info_on_1000_concave_256_gons_is_bounded(tmp_path, capsys):
    """Ear clipping was O(k^3) a face: this 0.9 MB file took 104 s; it is O(k^2) now."""
    k, faces = MAX_EAR_CLIP, 1000
    lines = []
    rng = np.random.default_rng(0)
    for f in range(faces):
        p = _star(k, shift=rng.uniform(0, 1)) * rng.uniform(0.5, 2.0)
        lines += [f"v {x:.5f} {y:.5f} {f}\n" for x, y in p]
    for f in range(faces):
        lines.append("f " + " ".join(str(f * k + i + 1) for i in range(k)) + "\n")
    path = tmp_path / "stars.obj"
    path.write_text("".join(lines))
    assert main(["obj", "info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert sum(p["triangles"] for p in info["parts"]) == faces * (k - 2)
    assert info["warnings"] == []


def test_ear_clipping_work_grows_with_k_squared_not_k_cubed(monkeypatch):
    """The bound of the 104 s file, counted instead of timed: each corner test looks at
    the k corners of its face, and a face of k corners gets at most 2 tests a cut plus
    _MAX_RETESTS full re-tests of k, so O(k^2) work a face (it re-tested every corner at
    every cut, k^2 tests and O(k^3) work, before)."""
    from engine.assets import triangulate

    tested = [0]
    real = triangulate._Clipper.test

    def counting(self, rows, corners):
        tested[0] += len(rows)
        return real(self, rows, corners)

    monkeypatch.setattr(triangulate._Clipper, "test", counting)
    k, faces = MAX_EAR_CLIP, 20
    rng = np.random.default_rng(0)
    polys = np.stack([_star(k, shift=rng.uniform(0, 1)) * rng.uniform(0.5, 2.0)
                      for _ in range(faces)])
    _, ok = triangulate.ear_clip_batch(polys)
    assert ok.all()
    per_face = tested[0] / faces
    print(f"{per_face:.0f} corner tests a face of {k} corners")
    assert per_face <= (3 + triangulate._MAX_RETESTS) * k


@pytest.mark.parametrize("k", [5, 12, 64, MAX_EAR_CLIP])
def test_ear_clipping_covers_the_polygon_exactly(k):
    polys = np.stack([_star(k, shift=s) * (1 + s) for s in (0.0, 0.3, 1.1)])
    tris, ok = ear_clip_batch(polys)
    assert ok.all()
    assert tris.shape == (3, k - 2, 3)
    for p, t in zip(polys, tris, strict=True):
        assert sorted(set(t.reshape(-1))) == list(range(k))
        assert _tri_area(p, t) == pytest.approx(_area(p), rel=1e-9)  # overlap would add area


def test_concave_face_past_the_limit_is_fanned_with_a_warning(tmp_path):
    k = MAX_EAR_CLIP + 2
    p = _star(k)
    text = "".join(f"v {x:.6f} {y:.6f} 0\n" for x, y in p)
    text += "f " + " ".join(str(i + 1) for i in range(k)) + "\n"
    model = parse_obj(text.encode(), "big.obj", tmp_path, tmp_path)
    assert model.triangle_count == k - 2
    assert any(w.startswith(f"big.obj:{k + 1}: concave face of {k} corners kept as a fan")
               for w in model.warnings)


def _replay_text(config: dict, hash_every: int, ticks: int) -> str:
    """A replay file whose only hash line is after its last tick."""
    return (f"terra-replay 2\nseed 1\nconfig {json.dumps(config)}\nhash-every {hash_every}\n"
            f"ticks {ticks}\nh {ticks - 1} input={'0' * 32}\nend 1 0\n")


def _one_error_line(capsys, argv: list[str], command: str, info: str = "") -> str:
    """Exit 2 with one `terra CMD: error:` line on stderr (besides lines starting `info`)."""
    assert main(argv) == 2
    err = [ln for ln in capsys.readouterr().err.strip().splitlines()
           if not (info and ln.startswith(info))]
    assert len(err) == 1 and err[0].startswith(f"terra {command}: error: "), err
    return err[0]


def test_replay_of_10m_ticks_with_one_hash_is_refused(tmp_path, capsys):
    """hash-every 10 M let one hash line at the end justify hours of replay."""
    path = tmp_path / "long.replay"
    path.write_text(_replay_text({"scene": "mesh"}, 10_000_000, 10_000_000))
    line = _one_error_line(capsys, ["replay", str(path), "--verify"], "replay")
    assert "long.replay:" in line and "hash-every must be 1..3600" in line


@pytest.mark.parametrize("hash_every", [1, 3600])
def test_replay_of_10m_ticks_with_one_hash_stops_at_the_first_missing_one(tmp_path, capsys,
                                                                          hash_every):
    """Within the allowed hash-every, 10 M ticks with only the last tick's hash line: the
    replay ends at the first tick whose line is missing (exit 1, a failed verification),
    not after hours."""
    path = tmp_path / "long.replay"
    path.write_text(_replay_text({"scene": "mesh"}, hash_every, 10_000_000))
    assert main(["replay", str(path), "--verify"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"terra replay: {path}: replay file lacks the hash line of tick "
                   f"{hash_every - 1} (edited or truncated)"], err


@pytest.mark.parametrize(("n", "levels", "what"), [
    (1023, 12, "out of range"),
    (511, 10, "coarsest level"),
    (100, 3, "2^k - 1"),
])
def test_replay_clipmap_size_is_bounded(tmp_path, capsys, n, levels, what):
    """clipmap_n=1023, clipmap_levels=12 passed the checks and then grew ~330 MB/s."""
    path = tmp_path / "clip.replay"
    path.write_text(_replay_text({"clipmap_n": n, "clipmap_levels": levels}, 1, 1))
    line = _one_error_line(capsys, ["replay", str(path)], "replay")
    assert "clip.replay:" in line and "clipmap" in line and what in line


@pytest.mark.parametrize(("body", "line", "key"), [
    ("wavelength = 1e-300\n", 3, "wavelength"),  # was an IndexError in the noise
    ("spacing = 1e-300\n", 3, "spacing"),  # was NaN normals, then OverflowError rendering
    ("octaves = 32\n", None, "wavelength"),  # the finest octave: 2^31 lattice cells a metre
    ("ds_roughness = 0.0\n", 3, "ds_roughness"),
    ("[[lakes]]\nx = 10\nz = 10\nradius = 5\ndepth = 2\nstretch = 0\n", 8, "lakes[0].stretch"),
    ("[[lakes]]\nx = 10\nz = 10\nradius = 5\ndepth = 2\n[[lakes]]\nx = 10\nz = 10\n"
     "radius = 5\ndepth = 2\nrotation = 1e5\n", 13, "lakes[1].rotation"),
    ("[[deserts]]\nx = 1\nz = 1\nrange = 5\ndunes = -1\n", 7, "deserts[0].dunes"),
])
def test_recipe_numbers_out_of_range_name_file_line_and_key(tmp_path, capsys, body, line, key):
    path = tmp_path / "bad.toml"
    path.write_text("seed = 1\nsize = 65\n" + body)
    err = _one_error_line(capsys, ["worldgen", "--config", str(path)], "worldgen")
    where = f"bad.toml:{line}: " if line is not None else "bad.toml"
    assert where in err and f"key '{key}'" in err, err


def _many(group: str, n: int, entry: str) -> str:
    return "seed = 1\nsize = 1025\n" + f"\n[[{group}]]\n{entry}" * n


@pytest.mark.parametrize(("group", "entry"), [
    ("lakes", "x = 512\nz = 512\nradius = 4000\ndepth = 5\n"),
    ("mountains", "x = 512\nz = 512\nrange = 4000\nheight = 50\n"),
    ("rivers", "start = [0, 0]\nend = [1024, 1024]\nwidth = 1024\nwiggle = 2\n"),
    ("rivers", "start = [0, 0]\nend = [1024, 1024]\nwidth = 0.1\n"),
])
def test_recipe_with_1000_full_world_biomes_is_refused(tmp_path, capsys, group, entry):
    """1,000 full-world lakes, mountains or rivers at size 1025 ran past 90 s."""
    path = tmp_path / "many.toml"
    path.write_text(_many(group, 1000, entry))
    err = _one_error_line(capsys, ["worldgen", "--config", str(path)], "worldgen")
    assert "many.toml:" in err and f"key '{group}[" in err, err


@pytest.mark.parametrize("size", [3, 5, 65, 1025, 4097, 65537, 1048577])
def test_default_recipes_stay_within_the_limits(size):
    from engine.terrain import default_recipe
    from engine.terrain.recipe import WorldRecipe

    r = default_recipe(size, 7)
    r.validate()
    assert WorldRecipe.from_text(r.to_toml()) == r


READER = '''
from engine.gpu.resources import HdrSlot, Stage


def mod(app):
    app.graph.add_pass("reader.pass", lambda ctx: None, stage=Stage.HDR_POST,
                       slot=HdrSlot.LENS, reads=("no_such_texture",), side_effect=True)
'''


def _mod_args(tmp_path, name: str, source: str, command: str, *extra: str) -> list[str]:
    path = tmp_path / f"{name}.py"
    path.write_text(source)
    args = [command, "--scene", "mesh", "--no-entry-point-mods", "--mod", str(path), *extra]
    if command == "render":
        args += ["--size", "64x36", "--out", str(tmp_path / "out.png")]
    if command == "profile":
        args += ["--size", "64x36", "--frames", "2", "--warmup", "0",
                 "--out", str(tmp_path / "prof")]
    return args


@pytest.mark.parametrize("command", ["graph", "render", "profile"])
def test_a_mod_reading_a_missing_resource_is_dropped_alike(tmp_path, capsys, command):
    assert main(_mod_args(tmp_path, "reader", READER, command)) == 0
    err = [ln for ln in capsys.readouterr().err.splitlines() if "mod 'reader'" in ln]
    assert len(err) == 1 and err[0].startswith(
        "terra: mod 'reader' failed at frame graph (pass 'reader.pass'): unknown input")
    line = _one_error_line(capsys, _mod_args(tmp_path, "reader", READER, command,
                                             "--strict-mods"), command)
    assert "mod 'reader' failed at frame graph" in line


@pytest.mark.parametrize("command", ["graph", "render"])
def test_a_setting_of_a_mod_dropped_at_import_is_ignored_once(tmp_path, capsys, command):
    """--set broken.speed=2 failed the run with 'unknown setting' when broken.py failed."""
    args = _mod_args(tmp_path, "broken", "def mod(app:\n", command,
                     "--set", "broken.speed=2", "--set", "broken.size=3")
    assert main(args) == 0
    err = capsys.readouterr().err.splitlines()
    assert [ln for ln in err if "setting" in ln] == [
        "terra: settings broken.speed, broken.size of mod 'broken' ignored: the mod was dropped"]
    assert sum("mod 'broken' failed at import" in ln for ln in err) == 1
    # a key of no mod is still an error (after the warnings), and --strict-mods stops at
    # the import
    assert main(args + ["--set", "nosuch.key=1"]) == 2
    err = capsys.readouterr().err.splitlines()
    errors = [ln for ln in err if ln.startswith(f"terra {command}: error: ")]
    assert len(errors) == 1 and "unknown setting 'nosuch.key'" in errors[0]
    assert "Traceback" not in "\n".join(err)
    line = _one_error_line(capsys, args + ["--strict-mods"], command)
    assert "mod 'broken' failed at import" in line


@pytest.fixture
def http_responder():
    """A local HTTP server on a free port (anything but a Dask scheduler)."""
    import http.server
    import threading

    server = http.server.HTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


def test_worldgen_against_an_http_server_is_one_error_line(tmp_path, capsys, monkeypatch,
                                                           http_responder):
    """An HTTP responder's reply read as a Dask frame length: ArrayMemoryError (3.07 EiB)."""
    pytest.importorskip("distributed")
    import engine.world.tiled_gen as tiled_gen

    monkeypatch.setattr(tiled_gen, "HANDSHAKE_TIMEOUT", 0.5)
    out = tmp_path / "w.terra"
    line = _one_error_line(capsys, ["worldgen", "--size", "65", "--no-progress", "--out",
                                    str(out), "--scheduler", http_responder], "worldgen",
                           "connecting to Dask scheduler")
    assert f"{http_responder} is not a Dask scheduler" in line and "handshake" in line
    assert not out.exists()


def test_a_server_greeting_with_a_huge_length_is_refused(tmp_path, capsys):
    """A banner whose first 8 bytes read as a length of exabytes."""
    pytest.importorskip("distributed")
    import socket
    import threading

    listener = socket.create_server(("127.0.0.1", 0))

    def greet() -> None:
        try:
            conn, _ = listener.accept()
            with conn:
                conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")
                conn.recv(1)
        except OSError:  # the client went away: all this server had to say was said
            pass

    threading.Thread(target=greet, daemon=True).start()
    address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    try:
        line = _one_error_line(capsys, ["worldgen", "--size", "65", "--no-progress", "--out",
                                        str(tmp_path / "w.terra"), "--scheduler", address],
                               "worldgen", "connecting to Dask scheduler")
    finally:
        listener.close()
    assert "is not a Dask scheduler: its first message claims" in line


def test_obj_import_reports_progress_by_faces(tmp_path):
    """obj info's bar counts the faces triangulated, block by block, up to all of them."""
    from engine.assets.obj import load_obj

    k = 40
    text = "".join(f"v {x:.5f} {y:.5f} 0\n" for x, y in _star(k))
    text += ("f " + " ".join(str(i + 1) for i in range(k)) + "\n") * 3
    text += "f 1 2 3\nf 1 2 3 4\n"
    (tmp_path / "p.obj").write_text(text)
    calls: list[tuple[int, int]] = []
    model = load_obj(tmp_path / "p.obj", progress=lambda done, total: calls.append((done, total)))
    assert model.triangle_count == 3 * (k - 2) + 1 + 2
    assert calls and calls[-1] == (5, 5) and [d for d, _ in calls] == sorted(d for d, _ in calls)


@pytest.mark.parametrize(("body", "expected"), [
    ("colour = 1\n", "bad.toml:3: key 'colour': unknown key"),
    ("[[lakes]]\nx = 1\nz = 1\nradius = 2\ndepth = 1\nsize = 9\n", "bad.toml:8: key 'lakes[0].size'"),
    ("[[lakes]]\nx = 1\nz = 1\nradius = 2\n", "bad.toml:3: key 'lakes[0].depth': missing"),
])
def test_unknown_and_missing_recipe_keys_name_their_line(tmp_path, capsys, body, expected):
    path = tmp_path / "bad.toml"
    path.write_text("seed = 1\nsize = 65\n" + body)
    assert expected in _one_error_line(capsys, ["worldgen", "--config", str(path)], "worldgen")
