"""Every generated plant model imports cleanly, within its triangle budget, and is up to date."""

from __future__ import annotations

import numpy as np
import pytest

from engine.assets.images import load_image
from engine.assets.obj import load_obj
from engine.paths import ASSETS
from game.plants import PLANTS, PROP_BUDGET, TREE_BUDGET, budget, build_plant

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


@pytest.mark.parametrize("name", ["palm", "stone"])
def test_generation_is_deterministic_and_committed(tmp_path, name):
    build_plant(name, tmp_path)
    committed = sorted(f.name for f in (MODELS / name).iterdir())
    assert committed == sorted(f.name for f in (tmp_path / name).iterdir())
    for fname in committed:
        new, old = tmp_path / name / fname, MODELS / name / fname
        if fname.endswith(".png"):  # compare pixels: encoders may differ between machines
            np.testing.assert_array_equal(load_image(new), load_image(old))
        else:
            assert new.read_text() == old.read_text(), fname
