"""Every generated plant model imports cleanly, within its triangle budget, and is up to date."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from engine.assets.images import load_image
from engine.assets.obj import load_obj
from engine.paths import ASSETS
from game.plants import PLANTS, PROP_BUDGET, TREE_BUDGET, budget

MODELS = ASSETS / "models"


@pytest.mark.parametrize("name", list(PLANTS))
def test_committed_model_imports_within_budget(name):
    model = load_obj(MODELS / name / f"{name}.obj", root=ASSETS)
    assert model.warnings == []
    assert 0 < model.triangle_count <= budget(name)
    for part in model.parts:
        assert np.isfinite(part.vertices).all()
        np.testing.assert_allclose(np.linalg.norm(part.normals, axis=1), 1.0, atol=1e-3)
        assert part.indices.max() < part.vertex_count
        kd = part.material.maps.get("Kd")
        assert kd is not None and kd.path is not None, f"{part.material.name} has no texture"
        img = load_image(kd.path)
        if part.material.d < 1.0:  # alpha-tested card: the texture has holes and a map_d
            assert "d" in part.material.maps
            assert (img[..., 3] <= 255 * part.material.d).any()
            assert (img[..., 3] > 255 * part.material.d).any()


def test_budgets_match_the_report():
    trees = {n for n, (_, b) in PLANTS.items() if b == TREE_BUDGET}
    assert {"palm", "broadleaf", "birch", "fir", "cactus"} <= trees
    assert {n for n, (_, b) in PLANTS.items() if b == PROP_BUDGET} == {
        "bush", "mushroom", "flower", "stone"}


def test_every_model_has_trunk_or_foliage_parts():
    foliage = {n for n in PLANTS if any(
        p.material.d < 1 for p in load_obj(MODELS / n / f"{n}.obj").parts)}
    assert {"palm", "broadleaf", "birch", "fir", "bush", "flower"} <= foliage


# Numeric back-ends whose last bit may differ: numpy's SIMD dispatch (its AVX2/FMA kernels
# off with X86_V3 disabled) and OpenBLAS's kernels for the matrix products and inverses.
CPU_VARIANTS = {
    "default": {},
    "numpy without x86-64-v3 kernels": {"NPY_DISABLE_CPU_FEATURES": "X86_V3"},
    "OpenBLAS Prescott kernels": {"OPENBLAS_CORETYPE": "Prescott"},
    "OpenBLAS Sandybridge kernels": {"OPENBLAS_CORETYPE": "Sandybridge"},
}


def first_difference(old: bytes, new: bytes, fname: str) -> str:
    """Where two generated files differ, and the likely reason, for the failure message."""
    if fname.endswith(".png"):
        a, b = load_image_bytes(old), load_image_bytes(new)
        if a.shape != b.shape:
            return f"{fname}: image size {a.shape} committed, {b.shape} regenerated"
        where = np.argwhere(a != b)
        if not len(where):
            return f"{fname}: same pixels, different PNG encoding (a different Pillow/zlib)"
        y, x, c = where[0]
        return (f"{fname}: {len(where)} channel values differ, first at pixel ({x}, {y}) channel {c}: "
                f"{a[y, x, c]} committed, {b[y, x, c]} regenerated")
    for n, (a, b) in enumerate(zip(old.decode().splitlines(), new.decode().splitlines(),
                                   strict=False), start=1):
        if a == b:
            continue
        why = "a number differs in its last written digit: the generator's arithmetic " \
              "differs in the last bit on this CPU and crossed a rounding boundary"
        if a.replace("-0.0000", "0.0000") == b.replace("-0.0000", "0.0000"):
            why = "a negative zero: a value that is 0 in exact arithmetic came out as -1e-17 " \
                  "on one CPU (see engine.assets.vegetation.mesh.written)"
        return f"{fname}:{n}: committed {a!r}, regenerated {b!r} ({why})"
    return f"{fname}: different line count"


def load_image_bytes(data: bytes) -> np.ndarray:
    """Pixels of a PNG held in memory."""
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))


@pytest.mark.slow
@pytest.mark.parametrize("variant", list(CPU_VARIANTS))
def test_every_committed_asset_regenerates_byte_identical(tmp_path, variant):
    """`terra assets build` under each numeric back-end writes exactly the committed files."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE")}
    env.update(CPU_VARIANTS[variant])
    out = tmp_path / "models"
    subprocess.run([sys.executable, "-m", "game", "assets", "build", "--out", str(out)],
                   env=env, check=True, capture_output=True, timeout=300)
    committed = sorted(p.relative_to(MODELS) for p in MODELS.rglob("*") if p.is_file())
    assert committed == sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
    for rel in committed:
        old, new = (MODELS / rel).read_bytes(), (out / rel).read_bytes()
        assert old == new, f"[{variant}] " + first_difference(old, new, str(rel))


def test_written_numbers_have_no_negative_zero_and_absorb_last_bit_noise():
    """The OBJ writer's rounding: -1e-17 prints as 0.0000, and one ulp either side of a
    rounding boundary prints the same."""
    from engine.assets.vegetation.mesh import written

    tiny = np.array([-1e-17, 1e-17, -0.0, -0.00004])
    assert [f"{v:.4f}" for v in written(tiny)] == ["0.0000"] * 4
    edge = np.array([0.18095])
    pair = np.array([np.nextafter(edge[0], 0.0), np.nextafter(edge[0], 1.0)])
    assert len({f"{v:.4f}" for v in written(pair)}) == 1
    assert [f"{v:.4f}" for v in written(np.array([-0.00005, 0.2634]))] == ["-0.0001", "0.2634"]


def test_first_difference_names_the_line_and_the_reason():
    msg = first_difference(b"v 1\nv -0.0000 2\n", b"v 1\nv 0.0000 2\n", "palm.obj")
    assert msg.startswith("palm.obj:2: committed 'v -0.0000 2'") and "negative zero" in msg
    assert "last written digit" in first_difference(b"v 0.1809\n", b"v 0.1810\n", "a.obj")
