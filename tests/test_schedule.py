"""Schedule: the demo's order, constraints, cycles, unknown names, determinism, clock."""

import pytest

from engine.clock import FixedClock
from engine.schedule import Phase, ScheduleError, System, resolve


def make(name, phase=Phase.SIM, after=(), before=()):
    cls = type(name.title(), (System,), {"name": name, "phase": phase,
                                         "after": tuple(after), "before": tuple(before)})
    return cls()


def test_ties_are_broken_by_name_whatever_the_registration_order():
    import itertools

    systems = [make("c"), make("a"), make("d", after=("c",)), make("b")]
    for perm in itertools.permutations(systems):
        assert [s.name for s in resolve(list(perm))] == ["a", "b", "c", "d"]
    systems = [make("c"), make("a", after=("c",)), make("b")]  # b ties with c, then a
    assert [s.name for s in resolve(systems)] == ["b", "c", "a"]


def test_before_constraint():
    systems = [make("a"), make("b"), make("c", before=("a",))]
    assert [s.name for s in resolve(systems)] == ["b", "c", "a"]


def test_cycle_names_the_systems():
    systems = [make("a", after=("c",)), make("b", after=("a",)), make("c", after=("b",)), make("d")]
    with pytest.raises(ScheduleError) as err:
        resolve(systems)
    msg = str(err.value)
    assert "cycle" in msg and all(n in msg for n in ("a", "b", "c")) and "'d'" not in msg


def test_cycle_with_a_blocked_bystander():
    systems = [make("x", after=("b",)), make("a", after=("b",)), make("b", after=("a",))]
    with pytest.raises(ScheduleError, match=r"a -> b -> a|b -> a -> b"):
        resolve(systems)


def test_an_absent_target_is_ignored_with_a_debug_note(caplog):
    """As for passes: a plugin orders itself against a system that may not be loaded."""
    import logging

    with caplog.at_level(logging.DEBUG, logger="engine.schedule"):
        order = resolve([make("sph", after=("fog",)), make("rain", before=("fog", "sph"))])
    assert [s.name for s in order] == ["rain", "sph"]
    notes = [r.getMessage() for r in caplog.records]
    assert notes == ["system 'sph': after 'fog' is not registered; ignored",
                     "system 'rain': before 'fog' is not registered; ignored"]


def test_duplicate_name():
    with pytest.raises(ScheduleError, match="two systems"):
        resolve([make("a"), make("a")])


def test_constraint_against_phase_order():
    with pytest.raises(ScheduleError, match="phases"):
        resolve([make("camera", after=("gbuffer",)), make("gbuffer", Phase.RENDER)])


def test_sim_runs_before_render_whatever_the_registration():
    order = resolve([make("gbuffer", Phase.RENDER), make("camera")])
    assert [s.name for s in order] == ["camera", "gbuffer"]


def test_clock_is_decoupled_from_frame_rate():
    clock = FixedClock(60.0)
    ticks = sum(clock.advance(1 / 144) for _ in range(1440))
    assert ticks == 600 and 0.0 <= clock.alpha < 1.0
    clock = FixedClock(60.0)
    assert sum(clock.advance(1 / 30) for _ in range(30)) == 60
    clock = FixedClock(60.0, max_ticks=8)
    assert clock.advance(1.0) == 8 and clock.dropped_s > 0.8
    assert clock.advance(float("inf")) == 8 and clock.advance(float("nan")) == 0


# The product's order of the demo's systems, as the README describes it.
SIM_ORDER = ("input", "camera", "streaming", "clipmap", "scatter")
RENDER_ORDER = ("view", "clipmap_draw", "present")


def _demo_order(shuffle_seed=None):
    import random

    from game.scene import build_app

    app = build_app(gl=None, script=None, use_entry_points=False)
    try:
        systems = list(app.systems)
        if shuffle_seed is not None:
            random.Random(shuffle_seed).shuffle(systems)
        return [s.name for s in resolve(systems)], systems
    finally:
        app.close()


def test_demo_systems_follow_the_product_order_whatever_the_registration():
    for seed in (None, 1, 2, 3):
        names, systems = _demo_order(seed)
        sim = [n for n in names if n in SIM_ORDER]
        render = [n for n in names if n in RENDER_ORDER]
        assert sim == list(SIM_ORDER) and render == list(RENDER_ORDER), (seed, names)
        index = {n: i for i, n in enumerate(names)}
        for s in systems:  # and every declared constraint holds
            assert all(index[a] < index[s.name] for a in s.after if a in index)
            assert all(index[s.name] < index[b] for b in s.before if b in index)


def test_unordered_writers_of_one_component_are_reported():
    from dataclasses import dataclass

    from engine.schedule import ambiguities

    @dataclass
    class Wind:
        speed: float = 0.0

    a = make("gust")
    a.writes = (Wind,)
    b = make("calm")
    b.writes = (Wind,)
    c = make("reader", after=("gust",))
    c.reads = (Wind,)
    assert ambiguities([a, b, c]) == [("calm", "gust", "Wind"), ("calm", "reader", "Wind")]
    b.after = ("reader",)  # now gust -> reader -> calm: fully ordered
    assert ambiguities([a, b, c]) == []


def test_demo_has_no_unordered_writers():
    from engine.schedule import ambiguities
    from game.scene import build_app

    app = build_app(gl=None, script=None, use_entry_points=False)
    try:
        assert ambiguities(app.systems) == []
    finally:
        app.close()


def test_an_ambiguity_among_core_systems_fails_at_start():
    from dataclasses import dataclass

    from engine.app import App

    @dataclass
    class Wind:
        speed: float = 0.0

    a, b = make("gust"), make("calm")
    a.writes = b.writes = (Wind,)
    with App() as app:
        app.add_system(a)
        app.add_system(b)
        with pytest.raises(ScheduleError, match=r"ambiguous order: systems 'calm' and 'gust' "
                                                r"both touch Wind") as err:
            app.start()
    assert err.value.systems == ("calm", "gust")
