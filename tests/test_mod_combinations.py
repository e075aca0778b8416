"""The shipped example mods load together with every built-in effect: every combination of
their `enabled` switches renders, and the effect chain's order does not depend on the
order the mods were loaded in."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from engine.gpu.resources import Stage

MODS_DIR = Path(__file__).resolve().parent.parent / "game" / "mods"
MODS = [MODS_DIR / f"{n}.py" for n in ("heat_haze", "vignette", "colour_grade", "film_grain")]
BUILT_IN = ("ssao", "god_rays", "bloom", "exposure")
MOD_FEATURES = ("heat_haze", "vignette", "colour_grade", "film_grain")
FEATURES = BUILT_IN + MOD_FEATURES  # k = 8: 256 combinations
CHAIN = (Stage.HDR_POST, Stage.TONEMAP, Stage.LDR_POST)


def build(mods, gl=None, settings=None):
    from game.scene import build_app

    return build_app(0, {"scene": "mesh", "mesh_size": 33, "settings": settings or {}}, gl=gl,
                     size=(64, 36), script=None, mods=[str(m) for m in mods],
                     use_entry_points=False)


def chain(app) -> list[str]:
    """The compiled post chain: HDR effects, tone mapping, LDR effects."""
    compiled = app.graph.compile((64, 36))
    return [p.name for p in compiled.passes if p.stage in CHAIN]


def all_pairs(k: int) -> list[tuple[bool, ...]]:
    """A covering subset of {on, off}^k holding every on/off pair of any two switches
    (greedy: add the combination covering most uncovered pairs)."""
    every = list(itertools.product((False, True), repeat=k))
    todo = {(i, j, a, b) for i, j in itertools.combinations(range(k), 2)
            for a in (False, True) for b in (False, True)}
    chosen = [every[0], every[-1]]
    for c in chosen:
        todo -= {(i, j, c[i], c[j]) for i, j in itertools.combinations(range(k), 2)}
    while todo:
        best = max(every, key=lambda c: sum((i, j, c[i], c[j]) in todo
                                            for i, j in itertools.combinations(range(k), 2)))
        chosen.append(best)
        todo -= {(i, j, best[i], best[j]) for i, j in itertools.combinations(range(k), 2)}
    return chosen


def test_all_pairs_covers_every_pair():
    combos = all_pairs(len(FEATURES))
    for i, j in itertools.combinations(range(len(FEATURES)), 2):
        assert {(c[i], c[j]) for c in combos} == {(a, b) for a in (False, True)
                                                   for b in (False, True)}
    assert len(combos) < 2 ** len(FEATURES) // 10


def test_the_chain_is_the_same_whatever_order_the_mods_load_in():
    on = {f"{f}.enabled": "true" for f in FEATURES}
    orders = [MODS, MODS[::-1], [MODS[2], MODS[0], MODS[3], MODS[1]],
              [MODS[1], MODS[3], MODS[0], MODS[2]]]
    chains = []
    for order in orders:
        app = build(order, settings=on)
        try:
            assert not app.mod_reports
            chains.append(chain(app))
        finally:
            app.close()
    assert all(c == chains[0] for c in chains)
    effects = [n for n in chains[0] if n in ("god_rays", "bloom.apply", *MOD_FEATURES,
                                             "tonemap")]
    assert effects == ["god_rays", "bloom.apply", "heat_haze", "vignette", "film_grain",
                       "tonemap", "colour_grade"]


def render_combinations(gl_ctx, combos) -> int:
    """Render one frame per combination of FEATURES' switches; return the frames drawn."""
    app = build(MODS, gl=gl_ctx)
    drawn = 0
    try:
        app.start()
        app.run_ticks(1)
        for combo in combos:
            for feature, on in zip(FEATURES, combo, strict=True):
                app.settings.set(f"{feature}.enabled", on)
            app.frame(0.0)
            assert not app.mod_reports, (combo, app.mod_reports)
            live = {f for p in app.compiled.passes for f in p.features}
            assert {f for f, on in zip(FEATURES, combo, strict=True) if on} <= live | {"ssao"}
            image = app.runtime.read_output()
            assert image.shape == (36, 64, 4) and np.isfinite(image).all()
            drawn += 1
    finally:
        app.close()
    return drawn


@pytest.mark.gl
def test_every_pair_of_switches_renders(gl_ctx):
    combos = all_pairs(len(FEATURES))
    assert render_combinations(gl_ctx, combos) == len(combos)


@pytest.mark.gl
@pytest.mark.slow
def test_every_combination_of_switches_renders(gl_ctx):
    combos = list(itertools.product((False, True), repeat=len(FEATURES)))
    assert render_combinations(gl_ctx, combos) == 256
