"""World stores are checked before they are trusted: a header against the file and its
checksum, decoded blocks against physical bounds, overwrite and resume against damage, and
read-only opening that writes nothing."""

from __future__ import annotations

import os
import shutil
import sqlite3
import zlib

import numpy as np
import pytest

from engine.terrain.materials import Material
from engine.terrain.placement import default_recipe
from engine.world import CorruptBlockError, StoreFormatError, WorldStore
from engine.world import codec as codec_mod
from engine.world.block import MATERIAL_COUNT, BlockData, filled_block, value_problem
from engine.world.codec import _HEAD, _MAGIC, CODECS, BlobError, checksum, encode_block
from engine.world.tiled_gen import generate_into_store
from game.cli import main

SIZE, BS = 65, 16  # 5 x 5 blocks of a real recipe with lakes and a river


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """A small generated world whose recipe has lakes and a river (so cameras read it all)."""
    recipe = default_recipe(SIZE, 1)
    path = tmp_path_factory.mktemp("trust") / "w.terra"
    generate_into_store(path, SIZE, recipe=recipe, seed=1, block_size=BS, tile_blocks=2,
                        workers=1, progress=False)
    return path


@pytest.fixture
def copy(world, tmp_path):
    path = tmp_path / "w.terra"
    shutil.copy(world, path)
    return path


def _edit_meta(path, drop_crc: bool = False, **values) -> None:
    con = sqlite3.connect(path)
    con.executemany("UPDATE meta SET value = ? WHERE key = ?",
                    [(str(v), k) for k, v in values.items()])
    if drop_crc:  # what a store from before header checksums looks like
        con.execute("DELETE FROM meta WHERE key = 'header_crc'")
    con.commit()
    con.close()


def _put_blob(path, bx: int, bz: int, blob: bytes, nb: int = 5) -> None:
    """Store `blob` as block (bx, bz) with a valid checksum (content damage, not bit rot)."""
    con = sqlite3.connect(path)
    con.execute("UPDATE blocks SET data = ?, crc = ? WHERE id = ?",
                (blob, checksum(blob), bz * nb + bx))
    con.commit()
    con.close()


def _absurd_blob(block: BlockData, codec: str, monkeypatch) -> bytes:
    """Encode a block the encoder would refuse (its value checks switched off)."""
    with monkeypatch.context() as m:
        m.setattr(codec_mod, "value_problem", lambda *a, **k: None)
        return encode_block(block, codec)


def _one_error_line(capsys, command: str) -> str:
    err = capsys.readouterr().err
    assert err.startswith(f"terra {command}: error:") and err.count("\n") == 1, err
    return err


# -- 1. the header against the file and memory ---------------------------------------------
HUGE_READERS = {
    "cameras": lambda p, out: ["cameras", "--world", p],
    "graph": lambda p, out: ["graph", "--world", p, "--allow-partial"],
    "render": lambda p, out: ["render", "--world", p, "--allow-partial", "--size", "32x18",
                              "--frames", "1", "--no-entry-point-mods", "--out", out],
    "replay": lambda p, out: ["replay", out],
}


@pytest.mark.parametrize("command", list(HUGE_READERS))
def test_huge_world_header_is_refused_before_allocating(tmp_path, capsys, command):
    """A valid header claiming 2^24+1 vertices: the lakes' dense map would be 256 TiB;
    every command that reads a store (a replay through its recorded config) refuses it."""
    n = (1 << 24) + 1
    recipe = default_recipe(SIZE, 1).to_dict() | {"size": n}
    path = tmp_path / "huge.terra"
    WorldStore.create(path, size=n, block_size=256, seed=1, recipe=recipe).close()
    out = tmp_path / ("r.replay" if command == "replay" else "f.png")
    if command == "replay":
        from engine.replay import Recording
        Recording(seed=1, config={"world": str(path)}, ticks=1,
                  hashes={0: {"input": "0" * 32}}).save(out)
    assert main(HUGE_READERS[command](str(path), str(out))) == 2
    err = _one_error_line(capsys, command)
    assert str(path) in err and "header field 'size' (16777217)" in err and "GiB" in err
    assert not (tmp_path / "f.png").exists()


def test_old_store_with_an_edited_size_is_refused_naming_the_field(copy, capsys):
    _edit_meta(copy, drop_crc=True, size=(1 << 24) + 1)
    with pytest.raises(StoreFormatError, match=r"header field 'size' \(16777217\) disagrees "
                                               r"with the recipe's size \(65\)"):
        WorldStore.open(copy, readonly=True)
    assert main(["cameras", "--world", str(copy)]) == 2
    assert "header field 'size'" in _one_error_line(capsys, "cameras")


def test_size_smaller_than_the_stored_blocks_is_refused(copy):
    con = sqlite3.connect(copy)  # an old store with no recipe size to compare with
    con.execute("UPDATE meta SET value = '{}' WHERE key = 'recipe'")
    con.commit()
    con.close()
    _edit_meta(copy, drop_crc=True, size=33)  # 3 x 3 blocks, the file holds 5 x 5
    with pytest.raises(StoreFormatError, match=r"header field 'size' \(33\).*makes 3x3 blocks, "
                                               r"but the file holds block id 24"):
        WorldStore.open(copy, readonly=True)


def test_block_size_disagreeing_with_the_blobs_is_refused(copy):
    _edit_meta(copy, drop_crc=True, block_size=32)
    with pytest.raises(StoreFormatError, match=r"header field 'block_size' \(32\) disagrees "
                                               r"with the stored blocks, which are 16x16"):
        WorldStore.open(copy, readonly=True)


@pytest.mark.parametrize(("field", "value", "why"), [
    ("seed", "abc", r"header field 'seed' \('abc'\) is not readable"),
    ("block_size", "7", r"header field 'block_size': block size 7 is not a power of two"),
    ("base_height", "inf", r"header field 'base_height' is not finite"),
    ("recipe", "[]", r"header field 'recipe' is not a JSON object"),
])
def test_unreadable_header_field_is_named(copy, capsys, field, value, why):
    _edit_meta(copy, drop_crc=True, **{field: value})
    with pytest.raises(StoreFormatError, match=why):
        WorldStore.open(copy, readonly=True)
    assert main(["verify", str(copy)]) == 2
    assert f"'{field}'" in _one_error_line(capsys, "verify")


def test_ring_of_huge_blocks_is_refused_before_allocating(tmp_path, monkeypatch):
    import game.scene

    monkeypatch.setattr(game.scene, "require_memory", _refuse_over(64 << 20))
    path = tmp_path / "big-blocks.terra"
    WorldStore.create(path, size=16385, block_size=8192).close()
    from engine.errors import TerraError

    with pytest.raises(TerraError, match=r"header field 'block_size' \(8192\): the streamed "
                                         "ring"):
        game.scene.build_app(0, {"world": str(path)}, gl=None, script=None,
                             use_entry_points=False)


def _refuse_over(limit: int):
    from engine.errors import TerraError

    def check(nbytes: float, what: str) -> None:
        if nbytes > limit:
            raise TerraError(f"{what} needs about {nbytes / 2**30:.1f} GiB of memory")
    return check


# -- header checksum ------------------------------------------------------------------------
def test_new_stores_have_a_checked_header(copy):
    with WorldStore.open(copy, readonly=True) as s:
        assert s.header_state == "ok"


def test_tampered_header_is_refused_and_verify_reports_it(copy, capsys):
    _edit_meta(copy, seed=2)
    with pytest.raises(StoreFormatError, match="header does not match its checksum"):
        WorldStore.open(copy, readonly=True)
    assert main(["cameras", "--world", str(copy)]) == 2
    assert "header does not match its checksum" in _one_error_line(capsys, "cameras")
    assert main(["verify", str(copy)]) == 1
    out = capsys.readouterr()
    assert "damaged: header: seed, size or another header value was changed" in out.out
    assert "header tampered" in out.err


def test_store_without_header_checksum_is_reported_unchecked(copy, capsys):
    _edit_meta(copy, drop_crc=True)
    assert main(["verify", str(copy)]) == 0
    assert "header unchecked" in capsys.readouterr().out


# -- 2. decoded blocks within bounds --------------------------------------------------------
def _huge_height_blob(bx: int, bz: int, n: int = BS) -> bytes:
    """A q16 block whose heights are all 3e38 (finite float32; hstep 0)."""
    payload = zlib.compress(bytes(n * n * 5))
    return _HEAD.pack(_MAGIC, CODECS["q16"], 4, n, bx, bz, 3e38, 0.0) + payload


def test_huge_heights_are_damage_naming_the_block(copy, capsys):
    _put_blob(copy, 2, 1, _huge_height_blob(2, 1))
    with WorldStore.open(copy, readonly=True) as s:
        with pytest.raises(CorruptBlockError, match=r"block \(2, 1\): height 3e\+38 m is beyond"):
            s.read_block(2, 1)
    assert main(["cameras", "--world", str(copy)]) == 2
    err = _one_error_line(capsys, "cameras")
    assert "damaged world store" in err and "block (2, 1)" in err


@pytest.mark.gl
def test_render_of_huge_heights_is_one_error_line(copy, tmp_path, capsys):
    """Heights of 3e38 used to reach the SPH grid set-up and end in an OverflowError."""
    _put_blob(copy, 1, 1, _huge_height_blob(1, 1))
    out = tmp_path / "r.png"
    assert main(["render", "--world", str(copy), "--size", "64x36", "--out", str(out)]) == 2
    err = _one_error_line(capsys, "render")
    assert "damaged world store" in err and "block (1, 1): height 3e+38 m" in err
    assert not out.exists()


@pytest.mark.parametrize("codec", ["q16", "f32"])
def test_material_outside_the_table_is_damage(copy, codec, monkeypatch, capsys):
    if codec == "f32":
        _edit_meta(copy, drop_crc=True, codec="f32")
    block = filled_block(3, 0, BS, 5.0, material=255)
    _put_blob(copy, 3, 0, _absurd_blob(block, codec, monkeypatch))
    with WorldStore.open(copy, readonly=True) as s:
        with pytest.raises(CorruptBlockError, match=r"block \(3, 0\): material id 255"):
            s.read_block(3, 0)
    assert main(["verify", str(copy)]) == 1
    out = capsys.readouterr()
    assert "damaged: " in out.out and "block (3, 0): material id 255" in out.out


def test_verify_lists_each_absurd_block(copy, monkeypatch, capsys):
    _put_blob(copy, 0, 0, _huge_height_blob(0, 0))
    _put_blob(copy, 4, 4, _absurd_blob(filled_block(4, 4, BS, 1e30), "f32", monkeypatch))
    _put_blob(copy, 1, 0, _absurd_blob(filled_block(1, 0, BS, material=200), "q16", monkeypatch))
    assert main(["verify", str(copy)]) == 1
    out = capsys.readouterr()
    assert out.out.count("damaged: ") == 3
    for bid in ("(0, 0)", "(4, 4)", "(1, 0)"):
        assert f"block {bid}" in out.out
    assert "3 of 25 blocks damaged" in out.err


def test_value_problem_names_each_kind():
    ok = filled_block(0, 0, 8, 10.0, material=int(max(Material)))
    assert value_problem(ok) is None
    assert MATERIAL_COUNT == len(Material)
    zero = filled_block(0, 0, 8)
    zero.normal[2, 3] = 0.0
    assert "normal 19 has length 0" in value_problem(zero)
    nan = filled_block(0, 0, 8)
    nan.normal[0, 0] = np.nan
    assert "normal 0" in value_problem(nan)
    assert "beyond" in value_problem(filled_block(0, 0, 8, -2e5))
    inf = filled_block(0, 0, 8)
    inf.height[1, 1] = np.inf
    assert "1 heights are not finite" in value_problem(inf)


def test_encoder_refuses_absurd_values():
    with pytest.raises(BlobError, match=r"block \(0, 0\): material id 9"):
        encode_block(filled_block(0, 0, 8, material=9))
    with pytest.raises(BlobError, match="beyond"):
        encode_block(filled_block(0, 0, 8, 3e38))


def test_sph_grid_of_a_huge_domain_is_a_clean_error(cl_device):
    """Heights of +-3e38 made the SPH grid's cell count overflow int64 (an OverflowError)."""
    from engine.errors import TerraError
    from engine.sph.params import SphParams
    from engine.sph.setup import Box
    from engine.sph.solver import SphSolver

    box = Box((0.0, -3e38, 0.0), (10.0, 3e38, 10.0))
    with pytest.raises(TerraError, match="shrink the domain"):
        SphSolver(cl_device, SphParams(), np.array([[5.0, 0.0, 5.0]]), box)


# -- 5. --overwrite replaces only a world store, and only once the new one is complete ------
def _fake_gen(path, **kw):
    from tests.world_fakes import fake_tile

    kw = {"recipe": {"seed": 3}, "seed": 3, "block_size": 32, "tile_blocks": 1, "workers": 1,
          "tile_fn": fake_tile, "progress": False} | kw
    return generate_into_store(path, 100, **kw)


def _listing(folder) -> list[str]:
    """Files in `folder`, but SQLite's -wal/-shm beside a store (a reader may leave them)."""
    return sorted(p.name for p in folder.iterdir() if not p.name.endswith(("-wal", "-shm")))


@pytest.mark.parametrize("content", [b"# notes\nkeep me\n", b"SQLite format 3\x00" + bytes(80)])
def test_overwrite_refuses_a_file_that_is_no_world_store(tmp_path, capsys, content):
    victim = tmp_path / "victim.md"
    victim.write_bytes(content)
    rc = main(["worldgen", "--size", "65", "--out", str(victim), "--overwrite", "--workers", "1",
               "--block-size", "32", "--no-progress"])
    err = _one_error_line(capsys, "worldgen")
    assert rc == 2 and "victim.md: exists and is not a terra world store" in err
    assert victim.read_bytes() == content
    assert _listing(tmp_path) == ["victim.md"]


def test_overwrite_refuses_a_foreign_sqlite_database(tmp_path):
    db = tmp_path / "app.db"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE users(name TEXT)")
    con.commit()
    con.close()
    before = db.read_bytes()
    with pytest.raises(StoreFormatError, match="no such table: meta"):
        _fake_gen(db, overwrite=True)
    assert db.read_bytes() == before


def test_overwrite_of_an_empty_file_makes_a_store(tmp_path):
    path = tmp_path / "w.terra"
    path.touch()
    _fake_gen(path, overwrite=True)
    with WorldStore.open(path, readonly=True) as s:
        assert s.complete and s.verify() == []


def test_failed_overwrite_keeps_the_old_store(tmp_path, monkeypatch):
    """The new world is built beside the old one; an error mid-generation leaves it as it was."""
    from engine.world.block import StoreWriteError
    from tests.world_fakes import fake_tile

    path = tmp_path / "w.terra"
    _fake_gen(path)
    before = path.read_bytes()
    calls = [0]
    original = WorldStore.write_blobs

    def full_after_two(self, blobs, meta=None):
        calls[0] += 1
        if calls[0] > 2:
            raise StoreWriteError(f"{self.path}: cannot write: database or disk is full")
        return original(self, blobs, meta)

    monkeypatch.setattr(WorldStore, "write_blobs", full_after_two)
    with pytest.raises(StoreWriteError, match="disk is full"):
        _fake_gen(path, overwrite=True, seed=4, recipe={"seed": 4})
    assert path.read_bytes() == before and _listing(tmp_path) == ["w.terra", "w.terra.lock"]
    monkeypatch.setattr(WorldStore, "write_blobs", original)

    def boom(recipe, x0, z0, w, h):
        if x0 > 0:
            raise RuntimeError("generator failed")
        return fake_tile(recipe, x0, z0, w, h)

    with pytest.raises(RuntimeError, match="generator failed"):
        _fake_gen(path, overwrite=True, seed=4, recipe={"seed": 4}, tile_fn=boom)
    assert path.read_bytes() == before and _listing(tmp_path) == ["w.terra", "w.terra.lock"]
    _fake_gen(path, overwrite=True, seed=4, recipe={"seed": 4})
    with WorldStore.open(path, readonly=True) as s:
        assert s.header.seed == 4 and s.complete and s.verify() == []


# -- 4. resume checks each stored block's checksum before skipping its tile -----------------
def test_resume_regenerates_a_block_that_fails_its_checksum(tmp_path, capsys):
    path = tmp_path / "w.terra"
    args = ["worldgen", "--size", "65", "--out", str(path), "--workers", "1", "--block-size",
            "32", "--tile-blocks", "2", "--no-progress"]
    assert main(args) == 0
    capsys.readouterr()
    with WorldStore.open(path, readonly=True) as s:
        good = s.read_blob(2, 1)
    con = sqlite3.connect(path)  # flip one byte of block (2, 1): its checksum fails
    blob = bytearray(good)
    blob[60] ^= 0xFF
    con.execute("UPDATE blocks SET data = ? WHERE id = ?", (bytes(blob), 1 * 3 + 2))
    con.commit()
    con.close()
    assert main(["verify", str(path)]) == 1
    capsys.readouterr()
    assert main(args) == 0
    out = capsys.readouterr()
    assert "1 damaged block(s) fail their checksum and are regenerated: (2, 1)" in out.err
    assert "1 tiles generated (3 already done, 1 damaged blocks regenerated)" in out.out
    with WorldStore.open(path, readonly=True) as s:
        assert s.verify() == [] and s.read_blob(2, 1) == good


# -- 6. identifying and reading a store writes nothing --------------------------------------
def test_foreign_sqlite_file_is_refused_without_a_write(tmp_path, capsys):
    db = tmp_path / "app.db"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE users(name TEXT)")
    con.execute("INSERT INTO users VALUES ('ada')")
    con.commit()
    con.close()
    before = db.read_bytes()
    rc = main(["worldgen", "--size", "65", "--out", str(db), "--workers", "1", "--no-progress"])
    assert rc == 2 and "not a terra world store" in _one_error_line(capsys, "worldgen")
    assert main(["verify", str(db)]) == 2
    assert "not a terra world store" in _one_error_line(capsys, "verify")
    assert db.read_bytes() == before  # still in rollback-journal mode, not switched to WAL
    assert not (tmp_path / "app.db-wal").exists()


def test_reader_in_an_unwritable_folder_opens_immutable(copy, monkeypatch, capsys):
    """Where no -shm can be made beside the store, read-only opening uses immutable=1."""
    import engine.world.store as store_mod

    real = store_mod.os.access
    monkeypatch.setattr(store_mod.os, "access",
                        lambda p, mode: False if mode == store_mod.os.W_OK else real(p, mode))
    assert "immutable=1" in store_mod.readonly_uri(copy)
    assert main(["verify", str(copy)]) == 0
    assert "25 blocks ok, store complete, header ok" in capsys.readouterr().out
    assert main(["cameras", "--world", str(copy)]) == 0
    assert not (copy.parent / "w.terra-shm").exists()


@pytest.mark.gl
def test_render_from_an_unwritable_folder_streams_the_store_immutable(copy, monkeypatch,
                                                                     capsys, tmp_path):
    """Read-only media: the streaming reader opens the store immutable too, so a render
    works and leaves nothing beside it."""
    import engine.world.store as store_mod

    real = store_mod.os.access
    monkeypatch.setattr(store_mod.os, "access",
                        lambda p, mode: False if mode == store_mod.os.W_OK else real(p, mode))
    before = sorted(p.name for p in copy.parent.iterdir())
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "frame.png"
    assert main(["render", "--world", str(copy), "--size", "32x18", "--frames", "1",
                 "--no-entry-point-mods", "--preset", "low", "--out", str(out)]) == 0
    assert out.stat().st_size > 0 and "error" not in capsys.readouterr().err
    assert sorted(p.name for p in copy.parent.iterdir() if p.name != "out") == before


@pytest.mark.skipif(os.geteuid() == 0, reason="chmod does not bind root (the test above "
                    "simulates an unwritable folder)")
def test_verify_and_cameras_in_a_read_only_folder(world, tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    shutil.copy(world, folder / "w.terra")
    (folder / "w.terra").chmod(0o444)
    folder.chmod(0o555)
    try:
        assert main(["verify", str(folder / "w.terra")]) == 0
        assert "25 blocks ok, store complete, header ok" in capsys.readouterr().out
        assert main(["cameras", "--world", str(folder / "w.terra")]) == 0
        assert sorted(p.name for p in folder.iterdir()) == ["w.terra"]
    finally:
        folder.chmod(0o755)


# -- 7. the demo world's cache ---------------------------------------------------------------
def _demo(cache, seed: int = 1):
    from game.world import demo_world_path

    return demo_world_path(SIZE, seed, 2.0, cache)


def _cap_pages(monkeypatch, pages: int) -> None:
    """SQLite's own page limit: a real SQLITE_FULL ("database or disk is full") for writers."""
    original = WorldStore._conn

    def capped(self):
        con = original(self)
        if not self.readonly and not getattr(self, "_capped", False):
            self._capped = True
            con.execute(f"PRAGMA max_page_count = {pages}")
        return con

    monkeypatch.setattr(WorldStore, "_conn", capped)


def _check_demo(path, seed: int = 1) -> None:
    with WorldStore.open(path, readonly=True) as s:
        assert s.header.seed == seed and s.complete and s.verify() == []
        assert s.header_state == "ok"


def test_full_disk_while_the_cache_is_created_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TERRA_CACHE_DIR", str(tmp_path))
    _cap_pages(monkeypatch, 1)  # not even the tables fit
    assert main(["cameras"]) == 2
    err = capsys.readouterr().err
    (line,) = [ln for ln in err.strip().splitlines() if not ln.startswith("terra: generating")]
    assert line.startswith("terra cameras: error:") and "disk is full" in line
    assert "Traceback" not in err
    assert [p for p in (tmp_path / "worlds").iterdir() if p.suffix != ".lock"] == []


def test_cache_interrupted_by_a_full_disk_resumes(tmp_path, monkeypatch):
    from engine.world.block import StoreWriteError

    def full(self, blobs, meta=None):
        raise StoreWriteError(f"{self.path}: cannot write: database or disk is full")

    monkeypatch.setattr(WorldStore, "write_blobs", full)  # the tables fit, the blocks do not
    with pytest.raises(StoreWriteError, match="disk is full"):
        _demo(tmp_path)
    assert [p.name for p in tmp_path.glob("*.terra")] == []  # only the .partial file
    assert len(list(tmp_path.glob("*.terra.partial"))) == 1
    monkeypatch.undo()
    path = _demo(tmp_path)
    _check_demo(path)
    assert not list(tmp_path.glob("*.partial"))


@pytest.mark.parametrize("broken", ["no-tables", "garbage", "empty"])
def test_half_made_cache_is_rebuilt(tmp_path, capsys, broken):
    from engine.terrain import GENERATOR_REVISION

    path = tmp_path / f"demo-{SIZE}-1-2-r{GENERATOR_REVISION}.terra"
    if broken == "no-tables":
        sqlite3.connect(path).close()
        con = sqlite3.connect(path)
        con.execute("PRAGMA journal_mode=WAL")
        con.close()
    elif broken == "garbage":
        path.write_bytes(b"\x00garbage" * 100)
    else:
        path.touch()
    assert _demo(tmp_path) == path
    assert "unusable" in capsys.readouterr().err
    _check_demo(path)


def test_half_made_partial_file_is_started_again(tmp_path, capsys):
    from engine.terrain import GENERATOR_REVISION

    partial = tmp_path / f"demo-{SIZE}-1-2-r{GENERATOR_REVISION}.terra.partial"
    con = sqlite3.connect(partial)
    con.execute("CREATE TABLE blocks(id INTEGER)")  # the tables half made, no meta
    con.commit()
    con.close()
    _check_demo(_demo(tmp_path))
    assert "starting it again" in capsys.readouterr().err


def test_swapped_in_cache_of_another_world_is_rebuilt(tmp_path, capsys):
    other = _demo(tmp_path / "other", seed=2)
    path = tmp_path / other.name.replace(f"-{SIZE}-2-", f"-{SIZE}-1-")
    shutil.copy(other, path)
    assert _demo(tmp_path) == path
    assert "its header says seed 2, the demo's is 1" in capsys.readouterr().err
    _check_demo(path)


def test_cache_from_another_generator_revision_is_rebuilt(tmp_path, capsys):
    path = _demo(tmp_path)
    con = sqlite3.connect(path)
    con.execute("UPDATE meta SET value = '0' WHERE key = 'generator_revision'")
    con.commit()
    con.close()
    assert _demo(tmp_path) == path
    assert "made by generator revision 0" in capsys.readouterr().err
    _check_demo(path)


def test_store_with_uri_characters_in_its_name_opens(world, tmp_path, capsys):
    path = tmp_path / "a?mode=rwc#b%20.terra"
    shutil.copy(world, path)
    assert main(["verify", str(path)]) == 0
    assert "25 blocks ok" in capsys.readouterr().out


@pytest.mark.parametrize("codec", sorted(CODECS))
@pytest.mark.parametrize("bad", [(0.0, 0.0, 0.0), (np.nan, 1.0, 0.0), (np.inf, 0.0, 0.0)],
                         ids=["zero", "nan", "inf"])
def test_a_normal_without_a_direction_is_refused_and_stored_normals_are_unit(codec, bad):
    """The octahedral encoding makes whatever it stores a unit normal, so `verify` has no
    normal range to check on a stored block; what it cannot store faithfully (a NaN's bits
    depend on the CPU) the encoder refuses, naming the block and the normal."""
    block = filled_block(1, 2, 16, 10.0)
    block.normal[3, 5] = bad
    with pytest.raises(BlobError, match=r"block \(1, 2\): normal 53 \(.*\) has no direction"):
        encode_block(block, codec)
    rng = np.random.default_rng(5)
    good = filled_block(1, 2, 16, 10.0)
    good.normal[:] = rng.normal(size=good.normal.shape)  # any direction, any length
    decoded = codec_mod.decode_block(encode_block(good, codec))
    length = np.linalg.norm(decoded.normal, axis=-1)
    assert np.allclose(length, 1.0, atol=1e-5) and value_problem(decoded) is None
