"""Schedule: default order, constraints, cycles, unknown names, determinism, clock."""

import pytest

from engine.clock import FixedClock
from engine.schedule import DEFAULT_ORDER, Phase, ScheduleError, System, resolve


def make(name, phase=Phase.SIM, after=(), before=()):
    cls = type(name.title(), (System,), {"name": name, "phase": phase,
                                         "after": tuple(after), "before": tuple(before)})
    return cls()


def product_systems():
    """The product's default systems, declared as a chain, registered shuffled."""
    render = {"shadow", "gbuffer", "lighting", "post", "ui", "present"}
    systems = []
    for i, name in enumerate(DEFAULT_ORDER):
        after = (DEFAULT_ORDER[i - 1],) if i and (name in render) == (DEFAULT_ORDER[i - 1] in render) else ()
        systems.append(make(name, Phase.RENDER if name in render else Phase.SIM, after))
    return systems


def test_default_order_is_the_products():
    systems = product_systems()
    shuffled = systems[5:] + systems[:5]
    assert [s.name for s in resolve(shuffled)] == list(DEFAULT_ORDER)


def test_ties_keep_registration_order_and_repeat_exactly():
    systems = [make("c"), make("a"), make("b", after=("c",))]
    first = [s.name for s in resolve(systems)]
    assert first == ["c", "a", "b"]
    assert all([s.name for s in resolve(systems)] == first for _ in range(20))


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


def test_unknown_name_is_named():
    with pytest.raises(ScheduleError, match=r"'sph'.*'fog'"):
        resolve([make("sph", after=("fog",))])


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


def test_demo_systems_follow_the_product_order():
    from game.scene import build_app

    app = build_app(gl=None, script=None, use_entry_points=False)
    try:
        app.start()
        names = [s.name for s in app.order]
    finally:
        app.close()
    present = [n for n in DEFAULT_ORDER if n in names]
    assert len(present) >= 6  # input, camera, shadow, gbuffer, lighting, post, ui, present
    assert [n for n in names if n in DEFAULT_ORDER] == present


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
