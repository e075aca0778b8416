"""Slots order passes of different features inside a stage; after/before stay inside one
feature; typed handles; a pass context reaches only what its pass declared."""

import ast
import itertools
from pathlib import Path

import pytest

from engine.gpu.framegraph import FrameGraph
from engine.gpu.handles import HDR
from engine.gpu.resources import (
    FrameGraphError,
    HdrSlot,
    Stage,
    Target,
    TextureHandle,
)

ROOT = Path(__file__).resolve().parent.parent


def noop(ctx):
    pass


def base() -> FrameGraph:
    g = FrameGraph()
    g.add_pass("lighting", noop, stage=Stage.LIGHTING, writes=(Target("hdr", "rgba16f"),))
    g.add_pass("tonemap", noop, stage=Stage.TONEMAP, reads=(HDR,),
               writes=(Target("ldr", "rgba8"),))
    return g


EFFECTS = [("vignette", HdrSlot.LENS, 0), ("grain", HdrSlot.FILM, 0), ("rays", HdrSlot.LIGHT, 0),
           ("haze", HdrSlot.DISTORT, 0), ("lens_dirt", HdrSlot.LENS, 0),
           ("chromatic", HdrSlot.LENS, -1)]


def hdr_chain(order) -> list[str]:
    g = base()
    for name, slot, priority in order:
        g.add_pass(name, noop, stage=Stage.HDR_POST, slot=slot, priority=priority,
                   reads=(HDR,), writes=(HDR,), feature=name)
    c = g.compile((16, 16))
    return [p.name for p in c.passes if p.stage == Stage.HDR_POST]


def test_effects_chain_in_slot_order_then_priority_then_name_whatever_the_declaration():
    expected = ["rays", "haze", "chromatic", "lens_dirt", "vignette", "grain"]
    for order in itertools.permutations(EFFECTS):
        assert hdr_chain(order) == expected


def test_two_effects_in_one_slot_are_ordered_by_name_not_an_error():
    assert hdr_chain([("b", HdrSlot.LENS, 0), ("a", HdrSlot.LENS, 0)]) == ["a", "b"]


def test_versions_follow_the_slot_chain():
    g = base()
    g.add_pass("late", noop, stage=Stage.HDR_POST, slot=HdrSlot.FILM, reads=(HDR,),
               writes=(HDR,), feature="late")
    g.add_pass("early", noop, stage=Stage.HDR_POST, slot=HdrSlot.LIGHT, reads=(HDR,),
               writes=(HDR,), feature="early")
    c = g.compile((16, 16))
    assert c.io["early"].reads["hdr"] == "hdr" and c.io["late"].reads["hdr"] == "hdr#2"
    assert c.io["tonemap"].reads["hdr"] == "hdr#3"


def test_a_reader_of_another_feature_is_placed_by_its_slot():
    g = base()
    g.add_pass("fx", noop, stage=Stage.HDR_POST, slot=HdrSlot.LIGHT, reads=(HDR,),
               writes=(HDR,), feature="fx")
    g.add_pass("probe", noop, stage=Stage.HDR_POST, slot=HdrSlot.FILM, reads=(HDR,),
               writes=(Target("copy", "rgba16f"),), feature="probe", side_effect=True)
    c = g.compile((16, 16))
    assert c.io["probe"].reads["hdr"] == "hdr#2"


def test_after_naming_another_features_pass_is_an_error_naming_both():
    g = base()
    g.add_pass("bloom", noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,),
               feature="bloom")
    g.add_pass("haze", noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,),
               feature="heat_haze", after=("bloom",))
    with pytest.raises(FrameGraphError, match=r"pass 'haze' \(feature 'heat_haze'\) names pass "
                                              r"'bloom' of feature 'bloom' in after="):
        g.compile((16, 16))


def test_after_inside_one_feature_orders_and_an_absent_name_is_ignored():
    g = base()
    g.add_pass("fx.b", noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,), feature="fx",
               after=("fx.a", "gone"))
    g.add_pass("fx.a", noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,),
               feature="fx:method")
    c = g.compile((16, 16))
    assert [p.name for p in c.passes if p.stage == Stage.HDR_POST] == ["fx.a", "fx.b"]


def test_declaring_returns_typed_handles():
    g = base()
    decl = g.add_pass("mask", noop, stage=Stage.HDR_POST, reads=(HDR,),
                      writes=(Target("mask", "r8"),), feature="m")
    mask = decl.output
    assert mask == TextureHandle("mask")
    both = g.add_pass("apply", noop, stage=Stage.HDR_POST, reads=(HDR, mask), writes=(HDR,),
                      feature="m")
    assert both.outputs == (HDR,)
    c = g.compile((16, 16))
    assert c.io["apply"].reads == {"hdr": "hdr", "mask": "mask"}


class _FakeTexture:
    def __init__(self, name):
        self.name = name


class _FakeRuntime:
    """Just enough of GraphRuntime for a PassContext."""

    def __init__(self, compiled):
        self.compiled = compiled

    def texture(self, name, pass_name=None, written=False):
        return _FakeTexture(name)


def _context(decl, compiled):
    from engine.gpu.pass_context import PassContext

    return PassContext(None, decl, None, (16, 16), compiled.units[decl.name],
                       _FakeRuntime(compiled))


def test_an_undeclared_context_access_names_the_pass_and_the_resource():
    g = base()
    decl = g.add_pass("fx", noop, stage=Stage.HDR_POST, reads=("depth_like",),
                      writes=(Target("out", "rgba8"),), side_effect=True, feature="fx")
    g.add_pass("src", noop, stage=Stage.LIGHTING, writes=(Target("depth_like", "r8"),))
    c = g.compile((16, 16))
    ctx = _context(decl, c)
    assert ctx.texture("depth_like").name == "depth_like"
    assert ctx.target("out").name == "out"
    with pytest.raises(FrameGraphError, match=r"pass 'fx' uses resource 'hdr', which it does "
                                              r"not declare"):
        ctx.texture(HDR)
    with pytest.raises(FrameGraphError, match=r"pass 'fx' uses resource 'depth_like'.*writes"):
        ctx.target("depth_like")  # read, not written
    with pytest.raises(FrameGraphError, match=r"pass 'fx' uses resource 'ldr'"):
        ctx.has("ldr")


# --- the source scan: no built-in feature orders itself by another feature's pass ---------

CALLS = ("add_pass", "fullscreen_effect", "add", "add_caster")


def _pass_constraints() -> list[tuple[str, int, str | None, str]]:
    """(file, line, the declared pass's name, a name in its after=/before=) for every
    literal in an after=/before= of a pass declaration in systems/ and game/."""
    found = []
    for path in sorted([*ROOT.glob("systems/*.py"), *ROOT.glob("game/**/*.py")]):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(
                    node.func, "id", None)) in CALLS):
                continue
            names = [a for a in node.args if isinstance(a, ast.Constant | ast.JoinedStr)]
            own = names[0] if names else None
            own_text = own.value if isinstance(own, ast.Constant) else (
                own.values[0].value if isinstance(own, ast.JoinedStr) and own.values
                and isinstance(own.values[0], ast.Constant) else None)
            for kw in node.keywords:
                if kw.arg not in ("after", "before"):
                    continue
                for lit in ast.walk(kw.value):
                    if isinstance(lit, ast.JoinedStr):  # f"bloom.blur{i}": a prefix
                        head = lit.values[0] if lit.values else None
                        text = head.value if isinstance(head, ast.Constant) else ""
                        found.append((path.relative_to(ROOT).as_posix(), lit.lineno,
                                      own_text, f"{text}*"))
                    elif isinstance(lit, ast.Constant) and isinstance(lit.value, str) and not \
                            any(isinstance(j, ast.JoinedStr) and lit in j.values
                                for j in ast.walk(kw.value)):
                        found.append((path.relative_to(ROOT).as_posix(), lit.lineno,
                                      own_text, lit.value))
    return found


def pass_groups(graph) -> dict[str, str]:
    """Each declared pass's feature as the compiler orders it (`PassDecl.group`)."""
    return {p.name: (p.features[0].split(":")[0] if p.features else p.owner or "")
            for p in graph.passes}


def foreign_constraints(constraints, groups) -> list:
    """The after=/before= literals naming a pass of another feature (or no pass at all)."""
    def group_of(own):
        if own in groups:
            return groups[own]  # a prefix (an f-string's) must name passes of one feature
        prefixed = {g for n, g in groups.items() if own and n.startswith(own)}
        return prefixed.pop() if len(prefixed) == 1 else None

    return [c for c in constraints
            if group_of(c[2]) is None or group_of(c[3].rstrip("*")) != group_of(c[2])]


def test_no_built_in_pass_names_another_features_pass_in_after_or_before():
    from game.scene import build_app

    app = build_app(gl=None, script=None, use_entry_points=False,
                    config={"scene": "mesh", "buffer_view": ["ldr", "depth"]})
    try:
        groups = pass_groups(app.graph)
    finally:
        app.close()
    constraints = _pass_constraints()
    assert foreign_constraints(constraints, groups) == []
    assert len(constraints) <= 1  # today: ssao.blur after ssao, inside its own feature


# --- the rule set systems follow too (tests/test_schedule.py) --------------------------------


def test_passes_with_no_order_between_them_tie_by_name_whatever_the_declaration():
    """As for systems: neither depends on the order in which plugins declared them."""
    names = ["probe.c", "probe.a", "probe.b"]
    for order in itertools.permutations(names):
        g = base()
        for name in order:
            g.add_pass(name, noop, stage=Stage.HDR_POST, reads=(HDR,), side_effect=True,
                       writes=(Target(name.replace(".", "_"), "rgba8"),), feature=name)
        c = g.compile((16, 16))
        assert [p.name for p in c.passes if p.stage == Stage.HDR_POST] == sorted(names)


def test_an_absent_after_or_before_is_ignored_with_a_debug_note(caplog):
    """As for systems: a plugin orders its passes against passes that may not be declared."""
    import logging

    g = base()
    g.add_pass("fx.a", noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,), feature="fx",
               after=("fx.gone",), before=("fx.missing",))
    with caplog.at_level(logging.DEBUG, logger="engine.gpu.graph_compile"):
        c = g.compile((16, 16))
    assert "fx.a" in [p.name for p in c.passes]
    assert [r.getMessage() for r in caplog.records] == [
        "pass 'fx.a': after 'fx.gone' is not declared; ignored",
        "pass 'fx.a': before 'fx.missing' is not declared; ignored"]


def test_errors_name_their_passes_in_a_field():
    g = base()
    g.add_pass("bloom", noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,),
               feature="bloom")
    g.add_pass("haze", noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,),
               feature="heat_haze", after=("bloom",))
    with pytest.raises(FrameGraphError) as err:
        g.compile((16, 16))
    assert err.value.passes == ("haze", "bloom")
    g = base()
    for name in ("a", "b"):
        g.add_pass(name, noop, stage=Stage.HDR_POST, reads=(HDR,), writes=(HDR,))
    with pytest.raises(FrameGraphError, match="unordered writers: passes 'a' and 'b'") as err:
        g.compile((16, 16))
    assert set(err.value.passes) == {"a", "b"} and err.value.resource == "hdr"
