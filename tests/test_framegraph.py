"""Frame graph compile: validation errors, order, culling, aliasing, texture units (no GPU)."""

import pytest

from engine.gpu.framegraph import FrameGraph
from engine.gpu.resources import FrameGraphError, Read, Relative, Stage, Target

G, L, P = Stage.GEOMETRY, Stage.LIGHTING, Stage.HDR_POST


def noop(ctx):
    pass


def deferred_graph():
    g = FrameGraph()
    g.add_pass("tonemap", noop, stage=Stage.TONEMAP, reads=("hdr",), writes=(Target("ldr", "rgba8"),))
    g.add_pass("gbuffer", noop, stage=G, writes=(Target("albedo", "rgba8"), Target("depth", "depth24")))
    g.add_pass("lighting", noop, stage=L, reads=("albedo", "depth"), writes=(Target("hdr", "rgba16f"),))
    return g


def test_orders_by_dependencies_not_declaration():
    c = deferred_graph().compile((64, 32))
    assert [p.name for p in c.passes] == ["gbuffer", "lighting", "tonemap"]


def test_unknown_input_names_pass_and_resource():
    g = FrameGraph()
    g.add_pass("lighting", noop, stage=P, reads=("shadowmap",), writes=(Target("ldr", "rgba8"),))
    with pytest.raises(FrameGraphError, match=r"unknown input.*'lighting'.*'shadowmap'"):
        g.compile((8, 8))


def test_read_before_write_drawing_on_top_of_nothing():
    g = FrameGraph()
    g.add_pass("vegetation", noop, stage=G, writes=("albedo",))
    g.add_pass("out", noop, stage=P, reads=("albedo",), writes=(Target("ldr", "rgba8"),))
    with pytest.raises(FrameGraphError, match=r"read before write.*'vegetation'.*'albedo'"):
        g.compile((8, 8))


def test_read_before_write_sampling_own_target():
    g = FrameGraph()
    g.add_pass("blur", noop, stage=P, reads=("ldr",), writes=(Target("ldr", "rgba8"),))
    with pytest.raises(FrameGraphError, match=r"read before write.*'blur'.*'ldr'"):
        g.compile((8, 8))


def test_cycle_names_passes():
    g = FrameGraph()
    g.add_pass("a", noop, stage=P, reads=("y",), writes=(Target("x", "rgba8"),))
    g.add_pass("b", noop, stage=P, reads=("x",), writes=(Target("y", "rgba8"),))
    g.add_pass("out", noop, stage=P, reads=("x",), writes=(Target("ldr", "rgba8"),))
    with pytest.raises(FrameGraphError, match=r"cycle.*b -\(y\)-> a -\(x\)-> b"):
        g.compile((8, 8))


def test_format_mismatch_on_read():
    g = deferred_graph()
    g.add_pass("ssao", noop, stage=P, reads=(Read("depth", "r32f"),), writes=(Target("ao", "r8"),))
    g.add_pass("use_ao", noop, stage=P, reads=("ao", "hdr"), writes=("ldr",))
    with pytest.raises(FrameGraphError, match=r"format mismatch.*'ssao'.*'depth'.*depth24"):
        g.compile((8, 8))


def test_format_mismatch_on_second_creator():
    g = deferred_graph()
    g.add_pass("other", noop, stage=P, writes=(Target("hdr", "rgba32f"),))
    with pytest.raises(FrameGraphError, match=r"format mismatch.*'other'.*'hdr'"):
        g.compile((8, 8))


def test_unused_passes_are_culled():
    g = deferred_graph()
    g.add_pass("debug", noop, stage=P, reads=("albedo",), writes=(Target("debug_view", "rgba8"),))
    c = g.compile((8, 8))
    assert c.culled == ["debug"] and "debug_view" not in c.resources


def test_modifiers_run_between_creator_and_readers():
    g = deferred_graph()
    g.add_pass("vegetation", noop, stage=G, writes=("albedo", "depth"))
    order = [p.name for p in g.compile((8, 8)).passes]
    assert order.index("gbuffer") < order.index("vegetation") < order.index("lighting")


def test_relative_sizes_and_resize():
    g = deferred_graph()
    g.add_pass("ssao", noop, stage=P, reads=("depth",), writes=(Target("ao", "r8", Relative(0.5)),))
    g.add_pass("apply", noop, stage=P, reads=("ao", "hdr"), writes=(Target("hdr2", "rgba16f"),))
    g.passes[0].reads = (Read("hdr2"),)
    c = g.compile((200, 100))
    assert c.resources["ao"].size == (100, 50) and c.resources["hdr2"].size == (200, 100)
    assert g.compile((400, 300)).resources["ao"].size == (200, 150)


def test_aliasing_shares_textures_with_disjoint_lifetimes():
    g = FrameGraph()
    g.add_pass("a", noop, stage=P, writes=(Target("t0", "rgba16f"),))
    prev = "t0"
    for i in range(1, 6):
        g.add_pass(f"p{i}", noop, stage=P, reads=(prev,), writes=(Target(f"t{i}", "rgba16f"),))
        prev = f"t{i}"
    g.add_pass("final", noop, stage=P, reads=(prev,), writes=(Target("ldr", "rgba8"),))
    c = g.compile((100, 100))
    used = {c.resources[f"t{i}"].physical for i in range(6)}
    assert len(used) == 2  # a ping-pong pair serves the whole chain
    assert c.bytes_saved == 4 * 100 * 100 * 8
    for p in c.physical:  # no two resources sharing a texture are alive at once
        spans = sorted((c.resources[n].first, c.resources[n].last) for n in p.resources)
        assert all(a[1] < b[0] for a, b in zip(spans, spans[1:], strict=False))


def test_output_and_persistent_targets_never_alias():
    g = FrameGraph()
    g.add_pass("hist", noop, stage=P, writes=(Target("history", "rgba8", persistent=True),))
    g.add_pass("a", noop, stage=P, reads=("history",), writes=(Target("x", "rgba8"),))
    g.add_pass("final", noop, stage=P, reads=("x",), writes=(Target("ldr", "rgba8"),))
    c = g.compile((10, 10))
    assert len({c.resources[n].physical for n in ("history", "x", "ldr")}) == 3


def test_units_distinct_within_pass_and_stable_across_passes():
    g = deferred_graph()
    g.add_pass("fog", noop, stage=P, reads=("depth", "hdr", "albedo"), writes=(Target("hdr2", "rgba16f"),))
    g.passes[0].reads = (Read("hdr2"),)
    c = g.compile((8, 8))
    for units in c.units.values():
        assert len(set(units.values())) == len(units)
        assert all(0 <= u < 16 for u in units.values())
    assert c.units["fog"]["albedo"] == c.units["lighting"]["albedo"]
    assert c.units["fog"]["depth"] == c.units["lighting"]["depth"]


def test_too_many_units_is_an_error_naming_the_pass():
    g = FrameGraph()
    names = [f"tex{i}" for i in range(20)]
    for n in names:
        g.import_texture(n, "rgba8", (4, 4))
    g.add_pass("bloom_combine", noop, stage=P, reads=names, writes=(Target("ldr", "rgba8"),))
    with pytest.raises(FrameGraphError, match=r"'bloom_combine' samples 20 textures but only 16"):
        g.compile((8, 8), max_units=16)
    assert g.compile((8, 8), max_units=32).units["bloom_combine"]["tex19"] < 32


def test_describe_lists_everything():
    text = deferred_graph().compile((64, 32)).describe()
    for word in ("gbuffer", "lighting", "tonemap", "rgba16f", "depth24", "unit", "aliasing", "life"):
        assert word in text


def test_culled_targets_are_not_allocated():
    g = deferred_graph()
    g.add_pass("unused", noop, stage=P, writes=(Target("junk", "rgba32f"),))
    c = g.compile((50, 50))
    assert "unused" in c.culled and "junk" not in c.resources
    assert all("junk" not in p.resources for p in c.physical) and c.bytes_saved >= 0


def test_after_a_disabled_pass_only_orders():
    g = deferred_graph()
    g.add_pass("fx", noop, stage=P, reads=("hdr",), writes=(Target("fx_out", "rgba8"),))
    g.add_pass("ui", noop, stage=Stage.UI, reads=("ldr",), writes=(Target("ui_out", "rgba8"),), after=("fx",))
    g.output = "ui_out"
    g.set_enabled("fx", False)
    assert [p.name for p in g.compile((8, 8)).passes][-1] == "ui"
    g.set_enabled("fx", True)
    c = g.compile((8, 8))
    assert "fx" in c.culled  # after= orders but does not keep a pass alive


def test_pass_writing_targets_of_different_sizes_fails_at_compile():
    g = FrameGraph()
    g.add_pass("p", noop, stage=P, writes=(Target("ldr", "rgba8"), Target("half", "rgba8", Relative(0.5))))
    with pytest.raises(FrameGraphError, match=r"'p' writes targets of different sizes"):
        g.compile((100, 100))


def test_output_must_be_created_by_a_pass():
    g = FrameGraph()
    g.import_texture("ldr", "rgba8", (4, 4))
    g.add_pass("p", noop, stage=P, reads=("ldr",), writes=(Target("x", "rgba8"),))
    with pytest.raises(FrameGraphError, match="output 'ldr' is created by no enabled pass"):
        g.compile((8, 8))


def test_duplicate_reads_take_one_unit():
    g = FrameGraph()
    g.add_pass("a", noop, stage=P, writes=(Target("x", "rgba8"),))
    g.add_pass("b", noop, stage=P, reads=("x", "x"), writes=(Target("ldr", "rgba8"),))
    assert g.compile((8, 8), max_units=1).units["b"] == {"x": 0}
