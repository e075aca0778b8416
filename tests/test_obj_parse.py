"""OBJ statements: vertex forms, face forms, indices, polygons, groups, smoothing, text quirks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from engine.assets.obj import load_obj, parse_obj
from engine.assets.obj_fast import parse_fast

CUBE_V = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def write(tmp: Path, name: str, text: str | bytes) -> Path:
    """Write a file for the test and return its path."""
    p = tmp / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def tri_area(part) -> float:
    """Total area of a part's triangles."""
    p = part.positions.astype(np.float64)[part.indices.reshape(-1, 3)]
    return float(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum() / 2)


def both_paths(tmp: Path, text: str):
    """Import `text` through the normal path and force the slow path; both must agree."""
    path = write(tmp, "m.obj", text)
    fast = load_obj(path)
    import engine.assets.obj as obj_mod

    orig = obj_mod.parse_fast
    obj_mod.parse_fast = lambda data: None
    try:
        slow = load_obj(path)
    finally:
        obj_mod.parse_fast = orig
    assert [p.material.name for p in fast.parts] == [p.material.name for p in slow.parts]
    for a, b in zip(fast.parts, slow.parts, strict=True):
        np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-6)
        np.testing.assert_array_equal(a.indices, b.indices)
    return fast


def test_vertex_with_w_and_uv_with_w(tmp_path):
    m = both_paths(tmp_path, "v 0 0 0 1\nv 1 0 0 1\nv 0 1 0 0.5\nvt 0.25 0.5 0\nvt 1 0\nvt 0\n"
                             "f 1/1 2/2 3/3\n")
    part = m.parts[0]
    assert part.triangle_count == 1
    uv = {tuple(np.round(u, 3)) for u in part.uvs}
    assert uv == {(0.25, 0.5), (1.0, 0.0), (0.0, 0.0)}


@pytest.mark.parametrize("face", ["f 1 2 3", "f 1/1 2/2 3/3", "f 1//1 2//1 3//1",
                                  "f 1/1/1 2/2/1 3/3/1"])
def test_four_face_forms(tmp_path, face):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n" + face + "\n"
    m = both_paths(tmp_path, text)
    part = m.parts[0]
    assert part.triangle_count == 1 and part.vertex_count == 3
    np.testing.assert_allclose(part.normals, [[0, 0, 1]] * 3, atol=1e-6)
    if "/" in face and "//" not in face:
        assert part.uvs.max() == 1.0


def test_fast_path_is_used_for_plain_files():
    ir = parse_fast(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert ir is not None and ir.blocks[0].k == 3


def test_negative_indices_are_relative(tmp_path):
    text = "v 9 9 9\n" + CUBE_V + "f -4 -3 -2 -1\nv 5 5 5\nf -1 -2 -3\n"
    m = both_paths(tmp_path, text)
    part = m.parts[0]
    assert part.triangle_count == 3
    used = {tuple(p) for p in part.positions.tolist()}
    assert (9.0, 9.0, 9.0) not in used and (5.0, 5.0, 5.0) in used


def test_concave_polygon_area(tmp_path):
    # an L shape of area 3 with its reflex corner at (1, 1)
    text = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n"
    m = both_paths(tmp_path, text)
    assert m.parts[0].triangle_count == 4
    assert tri_area(m.parts[0]) == pytest.approx(3.0)


def test_concave_polygon_not_starting_at_convex_corner(tmp_path):
    # arrow head; fan from vertex 1 would cover area outside the polygon
    text = "v 0 0 0\nv 2 -2 0\nv 1 0 0\nv 2 2 0\nf 3 4 1 2\n"
    m = both_paths(tmp_path, text)
    assert tri_area(m.parts[0]) == pytest.approx(2.0)


def test_convex_polygon_in_tilted_plane(tmp_path):
    text = "v 0 0 0\nv 1 0 1\nv 1 1 1\nv 0 1 0\nf 1 2 3 4\n"
    m = both_paths(tmp_path, text)
    assert tri_area(m.parts[0]) == pytest.approx(np.sqrt(2))


def test_groups_and_usemtl_switch_inside_group(tmp_path):
    write(tmp_path, "m.mtl", "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n")
    text = ("mtllib m.mtl\n" + CUBE_V + "o tree\ng trunk\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 4\n"
            "g leaves\nusemtl a\nf 2 3 4\n")
    m = both_paths(tmp_path, text)
    assert [(p.name, p.material.name, p.triangle_count) for p in m.parts] == [
        ("trunk", "a", 2), ("trunk", "b", 1)]
    assert m.parts[0].material.kd == (1.0, 0.0, 0.0)


def test_smoothing_groups_share_normals_and_off_is_flat(tmp_path):
    # two triangles folded along the edge 2-3
    base = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\n"
    smooth = both_paths(tmp_path, base + "s 1\nf 1 2 3\nf 2 4 3\n").parts[0]
    flat = both_paths(tmp_path, base + "s off\nf 1 2 3\nf 2 4 3\n").parts[0]
    split = both_paths(tmp_path, base + "s 1\nf 1 2 3\ns 2\nf 2 4 3\n").parts[0]
    assert smooth.vertex_count == 4
    assert flat.vertex_count == 6 and split.vertex_count == 6  # the fold splits them
    np.testing.assert_allclose(np.linalg.norm(smooth.normals, axis=1), 1.0, atol=1e-6)
    shared = smooth.normals[np.all(np.isclose(smooth.positions, [1, 0, 0]), axis=1)][0]
    assert 0.1 < shared[2] < 0.99  # averaged between the two faces


def test_flat_quad_shares_its_vertices(tmp_path):
    m = both_paths(tmp_path, CUBE_V + "f 1 2 3 4\n")
    assert m.parts[0].vertex_count == 4 and m.parts[0].triangle_count == 2


def test_dedup_keeps_distinct_uv_seams(tmp_path):
    text = CUBE_V + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nf 1/1 2/2 3/3\nf 1/5 3/3 4/4\n"
    part = both_paths(tmp_path, text).parts[0]
    assert part.vertex_count == 5  # vertex 1 appears with two uvs


def test_comments_bom_crlf_continuation(tmp_path):
    text = ("\ufeff# header\r\nv 0 0 0 # trailing comment\r\nv 1 \\\r\n 0 0\r\nv 0 1 0\r\n"
            "\r\n  # indented comment\r\nf 1 2 \\\n3\r\nbogus 1 2\r\n")
    m = both_paths(tmp_path, text)
    assert m.parts[0].triangle_count == 1
    assert any(w.startswith("m.obj:10:") and "bogus" in w for w in m.warnings), m.warnings


def test_unknown_and_unsupported_statements_warn(tmp_path):
    m = both_paths(tmp_path, CUBE_V + "l 1 2\nfoo bar\nf 1 2 3\n")
    text = " ".join(m.warnings)
    assert "m.obj:5: 'l' statement not supported" in text
    assert "m.obj:6: unknown statement 'foo'" in text


def test_indented_and_tabbed_lines_parse(tmp_path):
    m = load_obj(write(tmp_path, "m.obj", "  v 0 0 0\nv\t1 0 0\nv 0 1 0\n\tf 1 2 3\n"))
    assert m.parts[0].triangle_count == 1


def test_mixed_face_sizes_keep_file_order(tmp_path):
    text = CUBE_V + "v 2 0 0\nf 1 2 3 4\nf 2 5 3\nf 1 2 4\n"
    part = both_paths(tmp_path, text).parts[0]
    assert part.triangle_count == 4


def test_vertices_are_float32_interleaved_and_indices_uint32(tmp_path):
    part = load_obj(write(tmp_path, "m.obj", CUBE_V + "f 1 2 3\n")).parts[0]
    assert part.vertices.dtype == np.float32 and part.vertices.shape[1] == 8
    assert part.indices.dtype == np.uint32


def test_parse_obj_from_bytes(tmp_path):
    m = parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "mem.obj", tmp_path, tmp_path)
    assert m.source == "mem.obj" and m.triangle_count == 1


@pytest.mark.parametrize("text", [
    b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 4/1/1 3/1/1\n",
    b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvn 0 0 1\r\nf 1//1 2//1 3//1\r\n",
    b"o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\no b\nv 0 0 1\nf 1 2 -1\n",
])
def test_fast_path_covers_common_forms(text):
    assert parse_fast(text) is not None


def test_many_comments_are_stripped(tmp_path):
    text = "v 0 0 0 # a\nv 1 0 0 # b\nv 0 1 0\n" + "# c\n" * 25000 + "f 1 2 3 # d\n"
    ir = parse_fast(text.encode())
    assert ir is not None and ir.blocks[0].line.tolist() == [25004]
    assert both_paths(tmp_path, text).parts[0].triangle_count == 1


def test_vertex_colours_are_read_past(tmp_path):
    text = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 1 0.5 0 1\nf 1 2 3\n"
    assert parse_fast(text.encode()) is not None
    m = both_paths(tmp_path, text)
    np.testing.assert_allclose(np.sort(m.parts[0].positions[:, 0]), [0, 0, 1])


@pytest.mark.parametrize("objects", [40, 6000])
def test_many_interleaved_objects(tmp_path, objects):
    # v and f runs alternate; 6000 runs take the masked-block branch of the fast reader
    rows = [f"o obj{i}\nv {i} 0 0\nv {i} 1 0\nv {i} 0 1\nf -3 -2 -1\n" for i in range(objects)]
    text = "".join(rows)
    assert parse_fast(text.encode()) is not None
    m = both_paths(tmp_path, text)
    assert m.parts[0].triangle_count == objects and m.parts[0].name == "obj0"
