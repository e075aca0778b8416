"""Robustness: both readers agree on real models; corrupted files fail only with file:line errors."""

from __future__ import annotations

import numpy as np
import pytest

import engine.assets.obj as obj_mod
from engine.assets.obj import load_obj, parse_obj
from engine.errors import TerraError
from engine.paths import ASSETS
from game.plants import PLANTS


@pytest.mark.parametrize("name", ["palm", "fir", "flower"])
def test_fast_and_slow_readers_agree_on_generated_models(name, monkeypatch):
    path = ASSETS / "models" / name / f"{name}.obj"
    assert obj_mod.parse_fast(path.read_bytes()) is not None
    fast = load_obj(path)
    monkeypatch.setattr(obj_mod, "parse_fast", lambda data: None)
    slow = load_obj(path)
    for a, b in zip(fast.parts, slow.parts, strict=True):
        np.testing.assert_array_equal(a.indices, b.indices)
        np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-6)


SAMPLE = (b"mtllib m.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\n"
          b"vt 1 1\nvn 0 0 1\ns 1\nusemtl a\nf 1/1/1 2/2/1 3/3/1 4/3/1\nf -4/-3/-1 -3/-2/-1 -2/-1/-1\n"
          b"g other\nusemtl b\nf 1//1 3//1 4//1\n")


def _parse_both(data: bytes, tmp_path, monkeypatch):
    """(fast-path result or error text, slow-path result or error text)."""
    out = []
    for force_slow in (False, True):
        with monkeypatch.context() as mp:
            if force_slow:
                mp.setattr(obj_mod, "parse_fast", lambda data: None)
            try:
                out.append(parse_obj(data, "m.obj", tmp_path, tmp_path))
            except TerraError as exc:
                out.append(str(exc))
    return out


def test_corrupted_files_fail_cleanly(tmp_path, monkeypatch):
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n")
    rng = np.random.default_rng(3)
    alphabet = np.frombuffer(b"0123456789 /-.\n\\#\rfvtnxe\t+og", np.uint8)
    ok = failed = 0
    for _ in range(600):
        data = np.frombuffer(SAMPLE, np.uint8).copy()
        for _ in range(int(rng.integers(1, 4))):
            data[rng.integers(len(data))] = alphabet[rng.integers(len(alphabet))]
        fast, slow = _parse_both(data.tobytes(), tmp_path, monkeypatch)
        if isinstance(slow, str):
            assert slow.startswith(("m.obj:", "m.mtl:")), slow
            assert fast == slow, data.tobytes()
            failed += 1
            continue
        ok += 1
        assert not isinstance(fast, str), (fast, data.tobytes())
        assert fast.warnings == slow.warnings
        for a, b in zip(fast.parts, slow.parts, strict=True):
            assert a.indices.max(initial=0) < max(a.vertex_count, 1)
            assert np.isfinite(a.vertices).all()
            np.testing.assert_array_equal(a.indices, b.indices)
            np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-6)
    assert ok > 20 and failed > 20


def test_every_plant_listed_has_committed_files():
    for name in PLANTS:
        assert (ASSETS / "models" / name / f"{name}.obj").is_file()
