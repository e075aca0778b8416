"""World store: header, codec bounds, checksums, corruption reports, concurrent reader."""

from __future__ import annotations

import sqlite3
import threading

import numpy as np
import pytest

from engine.world import (
    BlockData,
    CorruptBlockError,
    StoreFormatError,
    WorldStore,
    filled_block,
)
from engine.world.codec import decode_block, encode_block, oct_decode, oct_encode


def _block(bx: int, bz: int, n: int, seed: int = 0) -> BlockData:
    """A bumpy block with consistent normals and a few materials."""
    rng = np.random.default_rng(seed + 1000 * bx + bz)
    z, x = np.mgrid[0:n, 0:n].astype(np.float64)
    h = 40 * np.sin((x + bx * n) * 0.05) * np.cos((z + bz * n) * 0.03) + rng.normal(0, 0.5, (n, n))
    gz, gx = np.gradient(h)
    nrm = np.stack([-gx, np.ones_like(gx), -gz], -1)
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    mat = np.digitize(h, [-20, 0, 20]).astype(np.uint8)
    return BlockData(bx, bz, h.astype(np.float32), nrm.astype(np.float32), mat)


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))


@pytest.mark.parametrize("codec", ["q16", "f32"])
def test_codec_round_trip_within_stated_bounds(codec):
    b = _block(3, 5, 64)
    d = decode_block(encode_block(b, codec), expect=(3, 5))
    assert d.id == (3, 5)
    span = float(b.height.max() - b.height.min())
    bound = 0.0 if codec == "f32" else span / 65535 / 2 + 1e-4
    assert np.abs(d.height - b.height).max() <= bound
    assert _angle_deg(d.normal, b.normal).max() < (1.0 if codec == "q16" else 0.05)
    np.testing.assert_allclose(np.linalg.norm(d.normal, axis=-1), 1.0, atol=1e-5)
    np.testing.assert_array_equal(d.material, b.material)


def test_octahedral_handles_downward_normals():
    rng = np.random.default_rng(0)
    n = rng.normal(size=(1000, 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    back = oct_decode(*oct_encode(n, 16), 16)
    assert _angle_deg(back, n).max() < 0.05


def test_flat_block_is_exact_and_tiny():
    b = filled_block(0, 0, 256, height=12.5, material=3)
    blob = encode_block(b)
    d = decode_block(blob)
    assert np.all(d.height == 12.5) and np.all(d.material == 3)
    assert len(blob) < 2000


def test_header_round_trip(tmp_path):
    p = tmp_path / "w.terra"
    recipe = {"name": "hills", "octaves": 6}
    WorldStore.create(p, size=1000, block_size=128, seed=42, recipe=recipe).close()
    with WorldStore.open(p) as s:
        h = s.header
        assert (h.size, h.block_size, h.seed, h.recipe, h.codec) == (1000, 128, 42, recipe, "q16")
        assert h.blocks_per_side == 8
        assert h.format_version == 1


def test_bad_headers_are_clear_errors(tmp_path):
    with pytest.raises(StoreFormatError, match="power of two"):
        WorldStore.create(tmp_path / "a.terra", size=100, block_size=100)
    WorldStore.create(tmp_path / "b.terra", size=100, block_size=64).close()
    with pytest.raises(StoreFormatError, match="already exists"):
        WorldStore.create(tmp_path / "b.terra", size=100, block_size=64)
    with pytest.raises(StoreFormatError, match="no such world store"):
        WorldStore.open(tmp_path / "missing.terra")
    (tmp_path / "junk.terra").write_bytes(b"not a database at all" * 100)
    with pytest.raises(StoreFormatError, match="not a terra world store"):
        WorldStore.open(tmp_path / "junk.terra")


def test_blocks_round_trip_and_missing_is_none(tmp_path):
    with WorldStore.create(tmp_path / "w.terra", size=256, block_size=64, codec="f32") as s:
        s.write_blocks([_block(1, 2, 64), _block(3, 3, 64)])
        assert s.block_ids() == {(1, 2), (3, 3)}
        np.testing.assert_array_equal(s.read_block(1, 2).height, _block(1, 2, 64).height)
        assert s.read_block(0, 0) is None
        with pytest.raises(IndexError, match="outside"):
            s.read_block(4, 0)


def _corrupt(path, bid_row: int, how: str) -> None:
    con = sqlite3.connect(path)
    if how == "flip":
        (blob,) = con.execute("SELECT data FROM blocks WHERE id = ?", (bid_row,)).fetchone()
        blob = bytearray(blob)
        blob[len(blob) // 2] ^= 0x40
        con.execute("UPDATE blocks SET data = ? WHERE id = ?", (bytes(blob), bid_row))
    else:  # a valid blob of another block, with a matching crc: caught by the id inside
        con.execute(
            "UPDATE blocks SET data = (SELECT data FROM blocks WHERE id = 0),"
            " crc = (SELECT crc FROM blocks WHERE id = 0) WHERE id = ?",
            (bid_row,),
        )
    con.commit()
    con.close()


@pytest.mark.parametrize("how", ["flip", "swap"])
def test_corrupt_blob_reported_by_block_id(tmp_path, how):
    p = tmp_path / "w.terra"
    with WorldStore.create(p, size=256, block_size=64) as s:
        s.write_blocks([_block(bx, bz, 64) for bx in range(4) for bz in range(4)])
    _corrupt(p, 2 * 4 + 1, how)  # block (1, 2)
    with WorldStore.open(p) as s:
        with pytest.raises(CorruptBlockError, match=r"block \(1, 2\)") as err:
            s.read_block(1, 2)
        assert err.value.block == (1, 2)
        bad = s.verify()
        assert [bid for bid, _ in bad] == [(1, 2)]
        assert s.read_block(2, 1) is not None  # the others still read


def test_reader_keeps_reading_while_writer_writes(tmp_path):
    p = tmp_path / "w.terra"
    n, nb = 64, 4
    store = WorldStore.create(p, size=n * nb, block_size=n)
    store.write_blocks([filled_block(bx, bz, n, 0.0) for bx in range(nb) for bz in range(nb)])
    stop = threading.Event()
    written = []

    def writer():
        gen = 1
        while not stop.is_set():
            store.write_blocks([filled_block(bx, bz, n, float(gen)) for bx in range(nb)
                                for bz in range(nb)])
            written.append(gen)
            gen += 1

    t = threading.Thread(target=writer)
    t.start()
    reads, seen = 0, set()
    reader = WorldStore.open(p, readonly=True)
    try:
        while len(written) < 20 and reads < 20000:
            b = reader.read_block(reads % nb, (reads // nb) % nb)
            assert np.all(b.height == b.height[0, 0])  # whole blocks, old or new
            seen.add(float(b.height[0, 0]))
            reads += 1
    finally:
        stop.set()
        t.join()
        reader.close()
        store.close()
    assert reads > 0 and len(written) >= 1
    assert len(seen) > 1  # the reader saw the writer's progress
