"""The world store under faults: concurrent writers, truncation, deleted blocks, zlib bombs,
a full disk. Each fault is detected and named, and a failed write resumes to the reference."""

from __future__ import annotations

import shutil
import sqlite3
import subprocess
import sys
import threading
import zlib

import pytest

from engine.world import CorruptBlockError, StoreFormatError, WorldStore
from engine.world.block import StoreWriteError
from engine.world.codec import _HEAD, _MAGIC, CODECS
from engine.world.lock import StoreLockedError, WriterLock
from engine.world.tiled_gen import generate_into_store
from game.cli import main
from tests.world_fakes import fake_tile

SIZE, BS, TB = 200, 32, 2  # 7 x 7 blocks, 4 x 4 tiles
RECIPE = {"seed": 3, "name": "faults"}


def _gen(path, **kw):
    kw = {"recipe": RECIPE, "seed": 3, "block_size": BS, "tile_blocks": TB, "codec": "q16",
          "workers": 1, "tile_fn": fake_tile, "progress": False} | kw
    return generate_into_store(path, SIZE, **kw)


def _blobs(path) -> dict:
    with WorldStore.open(path, readonly=True) as s:
        return {bid: s.read_blob(*bid) for bid in s.block_ids()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "ref.terra"
    _gen(path)
    return path


def test_overwrite_is_refused_while_another_writer_runs(tmp_path):
    path = tmp_path / "w.terra"
    started, release = threading.Event(), threading.Event()

    def slow_tile(recipe, x0, z0, w, h):
        started.set()
        release.wait(30)
        return fake_tile(recipe, x0, z0, w, h)

    result: dict = {}
    first = threading.Thread(target=lambda: result.update(r=_gen(path, tile_fn=slow_tile)))
    first.start()
    try:
        assert started.wait(30)
        with pytest.raises(StoreLockedError, match="another process is writing"):
            _gen(path, overwrite=True)
    finally:
        release.set()
        first.join(60)
    assert result["r"].tiles_generated == 16
    with WorldStore.open(path) as s:  # the first writer's result is intact
        assert s.completeness() == (49, 49) and s.verify() == []


def test_cli_overwrite_refused_while_locked(tmp_path, capsys):
    path = tmp_path / "w.terra"
    _gen(path)
    with WriterLock(path):
        rc = main(["worldgen", "--size", "65", "--out", str(path), "--overwrite", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("terra worldgen: error:") and "another process" in err
    assert path.exists()


def test_truncated_store_is_detected(reference, tmp_path, capsys):
    path = tmp_path / "t.terra"
    shutil.copy(reference, path)
    size = path.stat().st_size
    with open(path, "r+b") as f:
        f.truncate(int(size * 0.99))
    with WorldStore.open(path, readonly=True) as s:
        bad = s.verify()
    assert bad, "a 1 % truncation went unnoticed"
    rc = main(["verify", str(path)])
    out = capsys.readouterr()
    assert rc == 1 and out.out.count("damaged: ") == len(bad)
    assert f"{len(bad)} of 49 blocks damaged" in out.err


def test_deleted_block_is_named_and_render_refuses(reference, tmp_path, capsys):
    path = tmp_path / "d.terra"
    shutil.copy(reference, path)
    con = sqlite3.connect(path)
    con.execute("DELETE FROM blocks WHERE id = ?", (3 * 7 + 2,))  # block (2, 3)
    con.commit()
    con.close()
    with WorldStore.open(path, readonly=True) as s:
        assert s.completeness() == (48, 49)
        with pytest.raises(CorruptBlockError, match=r"block \(2, 3\): missing"):
            s.read_block(2, 3)
        assert [bid for bid, _ in s.verify()] == [(2, 3)]
    assert main(["verify", str(path)]) == 1
    assert "block (2, 3)" in capsys.readouterr().out
    rc = main(["render", "--world", str(path), "--out", str(tmp_path / "x.png")])
    err = capsys.readouterr().err
    assert rc == 2 and "48 of 49 blocks" in err and "--allow-partial" in err
    assert err.count("\n") == 1


def test_clean_store_verifies(reference, capsys):
    assert main(["verify", str(reference)]) == 0
    assert "49 blocks ok, store complete" in capsys.readouterr().out


def _bomb(n: int, inflated: int) -> bytes:
    """A blob for an n x n q16 block whose payload inflates to `inflated` bytes of zeros."""
    z = zlib.compressobj(9)
    chunk = bytes(1 << 24)
    parts = [z.compress(chunk) for _ in range(inflated // len(chunk))]
    parts.append(z.flush())
    return _HEAD.pack(_MAGIC, CODECS["q16"], 9, n, 0, 0, 0.0, 1.0) + b"".join(parts)


_BOMB_CHILD = """
import resource, sys
from tests.test_store_faults import _bomb
from engine.world.codec import BlobError, decode_block
blob = _bomb(64, 1536 << 20)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
try:
    decode_block(blob, expect=(0, 0), expect_size=64)
except BlobError as exc:
    print("refused", exc, file=sys.stderr)
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(len(blob), before, after)
"""


@pytest.mark.slow
def test_zlib_bomb_is_refused_with_bounded_memory():
    """A 1.5 MB blob that inflates to 1.5 GiB: refused after inflating one block's worth."""
    res = subprocess.run([sys.executable, "-c", _BOMB_CHILD], capture_output=True, text=True,
                         timeout=120)
    assert "inflates past" in res.stderr, res.stderr
    blob_bytes, before_kb, after_kb = map(int, res.stdout.split())
    assert blob_bytes < 2 << 20
    assert after_kb - before_kb < 16 << 10  # under 16 MiB more peak, not 1.5 GiB


def test_zlib_bomb_in_a_store_is_a_named_damaged_block(tmp_path):
    path = tmp_path / "b.terra"
    with WorldStore.create(path, size=64, block_size=32) as s:
        s.write_blobs([(0, 0, _bomb(32, 64 << 20))])
    with WorldStore.open(path, readonly=True) as s:
        with pytest.raises(CorruptBlockError, match=r"block \(0, 0\): payload inflates past"):
            s.read_block(0, 0)


def test_nonfinite_quantization_is_damage(tmp_path):
    path = tmp_path / "n.terra"
    head = _HEAD.pack(_MAGIC, CODECS["q16"], 4, 32, 0, 0, float("nan"), 1.0)
    with WorldStore.create(path, size=64, block_size=32) as s:
        s.write_blobs([(0, 0, head + zlib.compress(bytes(32 * 32 * 5)))])
        with pytest.raises(CorruptBlockError, match="non-finite quantization"):
            s.read_block(0, 0)


def test_disk_full_names_the_cause_and_resumes_to_the_reference(reference, tmp_path,
                                                                monkeypatch):
    """SQLite's own page limit makes a real SQLITE_FULL part way through the tiles."""
    path = tmp_path / "full.terra"
    original = WorldStore._conn

    def capped(self):
        con = original(self)
        if not self.readonly and not getattr(self, "_capped", False):
            self._capped = True
            con.execute("PRAGMA max_page_count = 6")
        return con

    monkeypatch.setattr(WorldStore, "_conn", capped)
    with pytest.raises(StoreWriteError, match="database or disk is full") as err:
        _gen(path)
    assert "rollback" not in str(err.value)
    monkeypatch.setattr(WorldStore, "_conn", original)
    with WorldStore.open(path, readonly=True) as s:
        have, total = s.completeness()
        assert 0 < have < total and not s.complete and s.verify() == []
    r = _gen(path)
    assert 0 < r.tiles_done_before < r.tiles_total
    assert _blobs(path) == _blobs(reference)


def _cap_writers(monkeypatch, pages: int) -> None:
    """Every writing connection of a store capped at `pages` pages: a real SQLITE_FULL."""
    original = WorldStore._conn

    def capped(self):
        con = original(self)
        if not self.readonly:
            con.execute(f"PRAGMA max_page_count = {pages}")
        return con

    monkeypatch.setattr(WorldStore, "_conn", capped)


def test_cli_disk_full_is_one_line(tmp_path, monkeypatch, capsys):
    _cap_writers(monkeypatch, 4)
    rc = main(["worldgen", "--size", "257", "--out", str(tmp_path / "w.terra"), "--workers", "1",
               "--block-size", "32", "--tile-blocks", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("terra worldgen: error:") and "disk is full" in err
    assert err.count("\n") == 1


def test_overwrite_onto_a_full_disk_keeps_the_old_store_and_says_so(tmp_path, monkeypatch,
                                                                   capsys):
    """The message said "what was committed before is kept (run the same command again to
    resume)" about the new world's temporary file, which is removed: nothing to resume."""
    out = tmp_path / "w.terra"
    argv = ["worldgen", "--size", "257", "--out", str(out), "--workers", "1", "--block-size",
            "32", "--tile-blocks", "1", "--no-progress"]
    assert main([*argv[:2], "65", *argv[3:]]) == 0
    capsys.readouterr()
    before = out.read_bytes()
    _cap_writers(monkeypatch, 8)
    assert main([*argv, "--overwrite"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"terra worldgen: error: {out}: cannot write "
                                               "the new world (database or disk is full"), err
    assert err[0].endswith("the old store is kept unchanged") and "resume" not in err[0]
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.terra", "w.terra.lock"]


@pytest.mark.gl
def test_render_of_a_store_with_a_damaged_block_fails_naming_it(tmp_path, capsys):
    path = tmp_path / "s.terra"
    assert main(["worldgen", "--size", "513", "--out", str(path), "--block-size", "64",
                 "--no-progress"]) == 0
    con = sqlite3.connect(path)
    con.execute("UPDATE blocks SET data = zeroblob(50), crc = 0 WHERE id = 36")  # block (0, 4)
    con.commit()
    con.close()
    capsys.readouterr()
    out = tmp_path / "s.png"
    assert main(["render", "--world", str(path), "--size", "64x40", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "terra render: error: damaged world store" in err and "block (0, 4)" in err
    assert not out.exists()


def _edit_meta(path, **values):
    con = sqlite3.connect(path)
    con.executemany("UPDATE meta SET value = ? WHERE key = ?",
                    [(str(v), k) for k, v in values.items()])
    con.commit()
    con.close()


def test_header_claiming_a_huge_world_is_refused_or_bounded(reference, tmp_path):
    """A header edited to claim 10^20 vertices used to make `verify` list 10^38 ids."""
    path = tmp_path / "h.terra"
    shutil.copy(reference, path)
    _edit_meta(path, size=10**20)
    with pytest.raises(StoreFormatError, match="world size"):
        WorldStore.open(path, readonly=True)
    _edit_meta(path, size=(1 << 24) + 1)  # the largest valid world: 2^38 blocks of 32
    with pytest.raises(StoreFormatError, match="header does not match its checksum"):
        WorldStore.open(path, readonly=True)
    con = sqlite3.connect(path)  # a store from before header checksums
    con.execute("DELETE FROM meta WHERE key = 'header_crc'")
    con.commit()
    con.close()
    with WorldStore.open(path, readonly=True) as s:
        assert s.header_state == "unchecked"
        bad = s.verify()
    assert len(bad) <= 49 + 1001  # the stored rows, 1000 missing ones named, one count
    assert sum(why.endswith("more blocks missing") for _, why in bad) == 1


def test_unreachable_scheduler_leaves_no_store(tmp_path):
    pytest.importorskip("distributed")
    from engine.errors import TerraError

    path = tmp_path / "s.terra"
    with pytest.raises(TerraError, match="cannot reach Dask scheduler"):
        _gen(path, scheduler="tcp://127.0.0.1:1", connect_timeout=1.0)
    assert not path.exists()
