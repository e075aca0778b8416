"""OBJ/MTL input that used to crash, hang or flood: refused with file:line, or read in bounded
work (no timing asserts: each case would have taken minutes or raised before)."""

from __future__ import annotations

import os
import threading

import numpy as np
import pytest

from engine.assets.model import ObjError
from engine.assets.obj import load_obj, parse_obj
from engine.assets.text import Warnings

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def _parse(text: str | bytes, tmp_path):
    data = text.encode() if isinstance(text, str) else text
    return parse_obj(data, "t.obj", tmp_path, tmp_path)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e999"])
def test_nonfinite_vertex_is_refused_with_its_line(value, tmp_path):
    with pytest.raises(ObjError, match=r"t.obj:2: number .* is not finite"):
        _parse(f"v 0 0 0\nv {value} 0 0\nv 0 1 0\nf 1 2 3\n", tmp_path)


@pytest.mark.parametrize("value", ["nan", "inf", "2.5", "99"])
def test_bad_illum_is_an_error_not_a_traceback(value, tmp_path):
    (tmp_path / "m.mtl").write_text(f"newmtl a\nillum {value}\n")
    with pytest.raises(ObjError, match="m.mtl:2: "):
        _parse("mtllib m.mtl\n" + TRI + "usemtl a\nf 1 2 3\n", tmp_path)


def test_huge_smoothing_group_is_an_error(tmp_path):
    with pytest.raises(ObjError, match="smoothing group .* out of range"):
        _parse(TRI + "s 99999999999999999999999\nf 1 2 3\n", tmp_path)


def test_huge_face_index_is_an_error(tmp_path):
    with pytest.raises(ObjError, match="t.obj:4: "):
        _parse(TRI + "f 1 2 99999999999999999999999\n", tmp_path)


def test_fifo_and_devices_are_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.obj"
    os.mkfifo(fifo)
    result: list = []
    t = threading.Thread(target=lambda: result.append(_refusal(fifo)), daemon=True)
    t.start()
    t.join(20)
    assert result and "not a regular file" in result[0]
    assert "not a regular file" in _refusal("/dev/zero")


def _refusal(path) -> str:
    try:
        load_obj(path)
    except ObjError as exc:
        return str(exc)
    return ""


@pytest.mark.parametrize("data", [
    "v 0 0 0\nf 1 1 1\n".encode("utf-16"),
    bytes(range(256)) * 100,
    b"v 0 0 0\nusemtl caf\xe9\n",
])
def test_non_utf8_is_one_encoding_error(data, tmp_path):
    with pytest.raises(ObjError, match="encoding"):
        _parse(data, tmp_path)


def test_many_usemtl_lines_are_linear(tmp_path):
    """40 000 materials used to take 106 s (list.index per name)."""
    n = 40_000
    lines = [TRI] + [f"usemtl m{i}\nf 1 2 3\n" for i in range(n)]
    model = _parse("".join(lines), tmp_path)
    assert len(model.parts) == n
    assert len(model.warnings) <= Warnings.TOTAL + Warnings.SUMMARIES + 1


def test_huge_concave_polygon_is_bounded(tmp_path):
    """A 6000-corner star used to take 126 s of ear clipping; it keeps its fan now."""
    k = 6000
    a = np.arange(k) * 2 * np.pi / k
    r = np.where(np.arange(k) % 2 == 0, 1.0, 0.5)
    verts = "".join(f"v {x:.6f} {y:.6f} 0\n" for x, y in zip(r * np.cos(a), r * np.sin(a),
                                                              strict=True))
    face = "f " + " ".join(str(i + 1) for i in range(k)) + "\n"
    model = _parse(verts + face, tmp_path)
    assert model.triangle_count == k - 2


def test_small_concave_polygon_is_still_ear_clipped(tmp_path):
    # an L shape: the fan from corner (2, 0) would cross outside it (area 4, not 3)
    text = ("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"
            "f 2 3 4 5 6 1\n")
    model = _parse(text, tmp_path)
    idx = model.parts[0].indices.reshape(-1, 3)
    v = model.parts[0].vertices[:, :2]
    area = 0.0
    for a, b, c in idx:
        (x0, y0), (x1, y1), (x2, y2) = v[a], v[b], v[c]
        area += abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)) / 2
    assert area == pytest.approx(3.0)  # the fan's overlap would add area


def test_junk_file_gives_a_bounded_number_of_warnings(tmp_path):
    junk = "".join(f"kw{i} x\n" for i in range(200_000))
    model = _parse(TRI + junk + "f 1 2 3\n", tmp_path)
    assert len(model.warnings) <= Warnings.TOTAL + Warnings.SUMMARIES + 1
    assert model.warnings[-1].endswith("more warnings not shown")
