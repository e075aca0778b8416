"""Bad input: malformed numbers and indices name file:line; paths leaving the root are refused."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from engine.assets.images import ImageRefused, PathRefused, load_image, probe_image
from engine.assets.obj import ObjError, load_obj
from engine.paths import ROOT

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def _obj(tmp, text):
    p = tmp / "bad.obj"
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, line, fragment", [
    (TRI + "v 1 2 zz\n", 4, "malformed number 'zz'"),
    ("v 0 0\n", 1, "'v' needs 3 or 4 numbers"),
    (TRI + "vn 1 0\nf 1 2 3\n", 4, "'vn' needs 3 numbers"),
    (TRI + "f 1 2 4\n", 4, "vertex index 4 out of range"),
    (TRI + "f 1 2 3\nf -1 -2 -4\n", 5, "vertex index -4 out of range"),
    (TRI + "vt 0 0\nf 1/1 2/2 3/1\n", 5, "texture coordinate index 2 out of range"),
    (TRI + "f 1//1 2//1 3//1\n", 4, "normal index 1 out of range"),
    (TRI + "f 0 1 2\n", 4, "index 0 is not valid"),
    (TRI + "f 1 2\n", 4, "at least 3 vertices"),
    (TRI + "f 1 2/1 3\n", 4, "mixes vertex formats"),
    (TRI + "f 1 x 3\n", 4, "malformed index 'x'"),
    (TRI + "s blah\nf 1 2 3\n", 4, "malformed smoothing group"),
])
def test_errors_name_file_and_line(tmp_path, text, line, fragment):
    with pytest.raises(ObjError) as err:
        load_obj(_obj(tmp_path, text))
    assert str(err.value).startswith(f"bad.obj:{line}: "), str(err.value)
    assert fragment in str(err.value)


def test_mtl_malformed_number_names_mtl_line(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 1 0 0\nNs lots\n")
    with pytest.raises(ObjError, match=r"^m\.mtl:3: malformed number 'lots'"):
        load_obj(_obj(tmp_path, "mtllib m.mtl\n" + TRI + "f 1 2 3\n"))


@pytest.mark.parametrize("ref", ["../../etc/passwd", "/etc/passwd", "..\\..\\etc\\passwd",
                                 "sub/../../../outside.png", "C:\\windows\\x.png"])
def test_texture_path_leaving_root_is_refused(tmp_path, ref):
    root = tmp_path / "assets"
    (root / "m").mkdir(parents=True)
    (root / "m" / "m.mtl").write_text(f"newmtl a\nmap_Kd {ref}\n")
    (root / "m" / "m.obj").write_text("mtllib m.mtl\n" + TRI + "f 1 2 3\n")
    with pytest.raises(PathRefused, match=r"^m\.mtl:2: .*refused"):
        load_obj(root / "m" / "m.obj", root=root)


def test_mtllib_path_leaving_root_is_refused(tmp_path):
    p = _obj(tmp_path, "mtllib ../../etc/passwd\n" + TRI + "f 1 2 3\n")
    with pytest.raises(PathRefused, match=r"^bad\.obj:1: "):
        load_obj(p)


def test_texture_in_parent_folder_allowed_when_inside_root(tmp_path):
    (tmp_path / "shared").mkdir()
    (tmp_path / "m").mkdir()
    Image.new("RGBA", (2, 2)).save(tmp_path / "shared" / "t.png")
    (tmp_path / "m" / "m.mtl").write_text("newmtl a\nmap_Kd ../shared/t.png\n")
    (tmp_path / "m" / "m.obj").write_text("mtllib m.mtl\n" + TRI + "f 1 2 3\n")
    m = load_obj(tmp_path / "m" / "m.obj", root=tmp_path)
    assert m.materials["a"].maps["Kd"].path is not None


def test_oversized_image_refused_before_decoding(tmp_path, monkeypatch):
    big = tmp_path / "big.png"
    Image.new("L", (5000, 16)).save(big)
    from PIL import ImageFile

    def no_decode(self, *a, **k):
        raise AssertionError("decoded an oversized image")

    monkeypatch.setattr(ImageFile.ImageFile, "load", no_decode)
    with pytest.raises(ImageRefused, match="5000x16"):
        load_image(big, max_size=4096)
    with pytest.raises(ImageRefused):
        probe_image(big, max_size=4096)


def test_oversized_texture_in_mtl_is_an_error(tmp_path):
    Image.new("L", (300, 8)).save(tmp_path / "big.png")
    (tmp_path / "m.mtl").write_text("newmtl a\nmap_Kd big.png\n")
    with pytest.raises(ObjError, match=r"^m\.mtl:2: .*300x8"):
        load_obj(_obj(tmp_path, "mtllib m.mtl\n" + TRI + "f 1 2 3\n"), max_texture=256)


def test_load_image_is_rgba_bottom_up(tmp_path):
    img = np.zeros((2, 3, 3), np.uint8)
    img[0] = 255  # top row white
    Image.fromarray(img).save(tmp_path / "t.png")
    out = load_image(tmp_path / "t.png")
    assert out.shape == (2, 3, 4) and out[1, 0, 0] == 255 and out[0, 0, 0] == 0


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "game.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=60)


def test_cli_info_json(tmp_path):
    p = _obj(tmp_path, "o thing\n" + TRI + "f 1 2 3\nzap\n")
    r = _cli("obj", "info", str(p), "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["parts"] == [{"name": "thing", "material": "default", "vertices": 3,
                              "triangles": 1}]
    assert "default" in data["materials"]
    assert data["warnings"] == ["bad.obj:6: unknown statement 'zap' skipped"]


def test_cli_info_error_exit_2(tmp_path):
    r = _cli("obj", "info", str(_obj(tmp_path, TRI + "f 1 2 9\n")), "--json")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == "terra obj info: error: bad.obj:4: vertex index 9 out of range (3 defined)"
