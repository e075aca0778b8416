"""MTL statements, texture options, several libraries, names with spaces, missing files."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from engine.assets.obj import load_obj
from engine.assets.text import split_filenames

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"


def png(path, size=(4, 4)):
    """Write a small RGBA test image."""
    Image.fromarray(np.full((size[1], size[0], 4), 200, np.uint8)).save(path)


def test_all_mtl_fields_and_map_options(tmp_path):
    for name in ("a.png", "b.png", "c.png", "d.png", "e.png", "bump map.png"):
        png(tmp_path / name)
    (tmp_path / "m.mtl").write_text(
        "newmtl leaf\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nKe 0.01 0.02 0.03\n"
        "Ns 96\nNi 1.45\nd 0.5\nillum 4\nmap_Ka a.png\n"
        "map_Kd -o 0.5 0.25 -s 2 2 1 -clamp on b.png\n"
        "map_Ks c.png\nmap_Ns d.png\nmap_d -imfchan m e.png\nmap_bump -bm 0.3 bump map.png\n"
        "newmtl glass\nTr 0.25\nKd 1\nbump -bm 2 a.png\n")
    m = load_obj(_obj(tmp_path, "mtllib m.mtl\nusemtl leaf\nf 1/1/1 2/2/1 3/3/1\n"))
    leaf = m.materials["leaf"]
    assert (leaf.ka, leaf.kd, leaf.ks, leaf.ke) == ((0.1, 0.2, 0.3), (0.4, 0.5, 0.6),
                                                    (0.7, 0.8, 0.9), (0.01, 0.02, 0.03))
    assert (leaf.ns, leaf.ni, leaf.d, leaf.illum) == (96.0, 1.45, 0.5, 4)
    assert set(leaf.maps) == {"Ka", "Kd", "Ks", "Ns", "d", "bump"}
    kd = leaf.maps["Kd"]
    assert kd.file == "b.png" and kd.options["o"] == (0.5, 0.25) and kd.options["s"] == (2, 2, 1)
    assert kd.options["clamp"] == ("on",) and kd.path is not None and kd.path.is_file()
    assert leaf.maps["d"].options["imfchan"] == ("m",)
    bump = leaf.maps["bump"]
    assert bump.file == "bump map.png" and bump.option("bm", (1,)) == (0.3,)
    glass = m.materials["glass"]
    assert glass.d == pytest.approx(0.75) and glass.kd == (1.0, 1.0, 1.0)
    assert glass.maps["bump"].options["bm"] == (2.0,)
    assert not m.warnings


def _obj(tmp, text, name="m.obj"):
    p = tmp / name
    p.write_text(TRI + text)
    return p


def test_normal_mapped_material_gives_tangents(tmp_path):
    png(tmp_path / "n.png")
    (tmp_path / "m.mtl").write_text("newmtl bumpy\nmap_bump n.png\n")
    part = load_obj(_obj(tmp_path, "mtllib m.mtl\nusemtl bumpy\nf 1/1/1 2/2/1 3/3/1\n")).parts[0]
    assert part.has_tangents and part.vertices.shape[1] == 12
    np.testing.assert_allclose(part.vertices[:, 8:11], [[1, 0, 0]] * 3, atol=1e-6)  # u along +x
    np.testing.assert_allclose(part.vertices[:, 11], 1.0)


def test_several_mtllibs_and_names_with_spaces(tmp_path):
    (tmp_path / "bark material.mtl").write_text("newmtl bark\nKd 0.5 0.3 0.1\n")
    (tmp_path / "leaf.mtl").write_text("newmtl leaf\nKd 0.1 0.6 0.1\n")
    m = load_obj(_obj(tmp_path, "mtllib bark material.mtl leaf.mtl\nusemtl bark\nf 1 2 3\n"
                                "usemtl leaf\nf 1 3 2\n"))
    assert [p.material.kd for p in m.parts] == [(0.5, 0.3, 0.1), (0.1, 0.6, 0.1)]
    assert not m.warnings


def test_split_filenames():
    assert split_filenames("a.mtl b c.mtl") == ["a.mtl", "b c.mtl"]
    assert split_filenames('"x y.mtl" z.mtl') == ["x y.mtl", "z.mtl"]
    assert split_filenames("one two.mtl", exists=lambda n: n == "one two.mtl") == ["one two.mtl"]


def test_missing_mtl_and_texture_are_warnings(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl x\nmap_Kd nothere.png\n")
    m = load_obj(_obj(tmp_path, "mtllib gone.mtl m.mtl\nusemtl x\nf 1 2 3\nusemtl y\nf 1 3 2\n"))
    text = "\n".join(m.warnings)
    assert "m.obj:8: material library 'gone.mtl' not found" in text
    assert "m.mtl:2: texture 'nothere.png' not found" in text
    assert "material 'y' not defined; default used" in text
    assert m.materials["x"].maps["Kd"].path is None
    assert [p.material.name for p in m.parts] == ["x", "y"]


def test_no_usemtl_gives_default_material_without_warning(tmp_path):
    m = load_obj(_obj(tmp_path, "f 1 2 3\n"))
    assert m.parts[0].material.name == "default" and not m.warnings
