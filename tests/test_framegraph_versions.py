"""Frame graph v2: stages, versioned resources, unordered writers, richer declarations (no GPU)."""

import json

import pytest

from engine.gpu.framegraph import FrameGraph
from engine.gpu.resources import (
    OPAQUE,
    Buffer,
    FrameGraphError,
    HdrSlot,
    PassState,
    Read,
    Relative,
    Stage,
    Target,
    Write,
)


def noop(ctx):
    pass


def base():
    g = FrameGraph()
    g.add_pass("gbuffer", noop, stage=Stage.GEOMETRY,
               writes=(Target("albedo", "rgba8"), Target("depth", "depth24")))
    g.add_pass("lighting", noop, stage=Stage.LIGHTING, reads=("albedo", "depth"),
               writes=(Target("hdr", "rgba16f"),))
    g.add_pass("tonemap", noop, stage=Stage.TONEMAP, reads=("hdr",), writes=(Target("ldr", "rgba8"),))
    return g


def test_effects_chain_through_versions_without_naming_neighbours():
    g = base()
    g.add_pass("bloom", noop, stage=Stage.HDR_POST, reads=("hdr",), writes=("hdr",),
               after=("god_rays",))
    g.add_pass("god_rays", noop, stage=Stage.HDR_POST, reads=("hdr", "depth"), writes=("hdr",))
    g.add_pass("water", noop, stage=Stage.TRANSLUCENT, reads=("hdr", "depth"), writes=("hdr",))
    c = g.compile((64, 32))
    assert [p.name for p in c.passes] == ["gbuffer", "lighting", "water", "god_rays", "bloom",
                                          "tonemap"]
    assert c.io["water"].reads["hdr"] == "hdr" and c.io["water"].writes["hdr"] == "hdr#2"
    assert c.io["god_rays"].reads["hdr"] == "hdr#2" and c.io["god_rays"].writes["hdr"] == "hdr#3"
    assert c.io["tonemap"].reads["hdr"] == "hdr#4"
    # a pass reading and writing hdr gets a fresh texture (ping-pong), never its own input
    for name in ("water", "god_rays", "bloom"):
        assert c.io[name].read_physical["hdr"] != c.io[name].write_physical["hdr"]
    # and the chain needs only two hdr textures
    hdr_textures = {c.io[n].write_physical["hdr"] for n in ("lighting", "water", "god_rays", "bloom")}
    assert len(hdr_textures) == 2


def test_order_does_not_depend_on_declaration_order():
    def build(order):
        g = FrameGraph()
        decls = {
            "gbuffer": dict(stage=Stage.GEOMETRY, writes=(Target("albedo", "rgba8"),
                                                           Target("depth", "depth24"))),
            "terrain": dict(stage=Stage.GEOMETRY, writes=(Write("albedo", True), Write("depth", True))),
            "plants": dict(stage=Stage.GEOMETRY, writes=(Write("albedo", True), Write("depth", True))),
            "lighting": dict(stage=Stage.LIGHTING, reads=("albedo",),
                             writes=(Target("hdr", "rgba16f"),)),
            "fx": dict(stage=Stage.HDR_POST, reads=("hdr",), writes=("hdr",)),
            "tonemap": dict(stage=Stage.TONEMAP, reads=("hdr",), writes=(Target("ldr", "rgba8"),)),
        }
        for name in order:
            g.add_pass(name, noop, **decls[name])
        return g.compile((16, 16))

    a = build(["tonemap", "fx", "lighting", "plants", "terrain", "gbuffer"])
    b = build(["gbuffer", "terrain", "plants", "lighting", "fx", "tonemap"])
    assert [p.name for p in a.passes] == [p.name for p in b.passes]
    assert a.io == b.io and a.units == b.units


def test_unordered_writers_of_one_version_name_both():
    g = base()
    g.add_pass("bloom", noop, stage=Stage.HDR_POST, reads=("hdr",), writes=("hdr",))
    g.add_pass("god_rays", noop, stage=Stage.HDR_POST, reads=("hdr",), writes=("hdr",))
    with pytest.raises(FrameGraphError,
                       match=r"unordered writers: passes 'bloom' and 'god_rays' both write hdr#2 "
                             r"in stage HDR_POST"):
        g.compile((8, 8))


def test_commutative_writers_need_no_order_but_a_plain_one_does():
    g = base()
    g.add_pass("terrain", noop, stage=Stage.GEOMETRY, writes=(Write("albedo", True),),
               state=OPAQUE)
    g.add_pass("plants", noop, stage=Stage.GEOMETRY, writes=(Write("albedo", True),))
    c = g.compile((8, 8))
    assert c.io["lighting"].reads["albedo"] == "albedo#3"
    g.add_pass("decals", noop, stage=Stage.GEOMETRY, writes=("albedo",))
    with pytest.raises(FrameGraphError, match=r"unordered writers: passes '(decals|plants)'"):
        g.compile((8, 8))


def test_reader_in_a_writers_stage_needs_an_order():
    g = base()
    g.add_pass("fx", noop, stage=Stage.HDR_POST, reads=("hdr",), writes=("hdr",))
    g.add_pass("probe", noop, stage=Stage.HDR_POST, reads=("hdr",),
               writes=(Target("probe_out", "r8"),), side_effect=True)
    with pytest.raises(FrameGraphError, match=r"unordered reader: pass 'probe' reads 'hdr'.*'fx'"):
        g.compile((8, 8))
    g.get_pass("probe").after = ("fx",)
    assert g.compile((8, 8)).io["probe"].reads["hdr"] == "hdr#2"


def test_constraint_against_the_stage_order_is_an_error():
    g = base()
    g.add_pass("fx", noop, stage=Stage.HDR_POST, reads=("hdr",), writes=("hdr",),
               before=("gbuffer",))
    with pytest.raises(FrameGraphError, match=r"'fx' \(HDR_POST\) wants to run before 'gbuffer'"):
        g.compile((8, 8))


def test_sizes_relative_to_any_resource_and_settings():
    side = {"n": 512}
    g = base()
    g.add_pass("shadow", noop, stage=Stage.SHADOW,
               writes=(Target("shadow_map", "depth24", lambda: (side["n"], side["n"])),))
    g.add_pass("half", noop, stage=Stage.HDR_POST, reads=("hdr", "shadow_map"),
               writes=(Target("half", "rgba16f", Relative(0.5, of="hdr")),))
    g.add_pass("quarter", noop, stage=Stage.HDR_POST, reads=("half",), after=("half",),
               writes=(Target("quarter", "rgba16f", Relative(0.5, of="half")),))
    g.add_pass("apply", noop, stage=Stage.HDR_POST, reads=("hdr", "quarter"), writes=("hdr",),
               after=("quarter",))
    c = g.compile((200, 100))
    assert c.resources["half"].size == (100, 50) and c.resources["quarter"].size == (50, 25)
    assert c.resources["shadow_map"].size == (512, 512)
    side["n"] = 1024
    assert g.compile((200, 100)).resources["shadow_map"].size == (1024, 1024)


def test_relative_size_cycle_and_unknown_base():
    g = base()
    g.add_pass("a", noop, stage=Stage.HDR_POST, reads=("hdr",),
               writes=(Target("x", "r8", Relative(1, of="y")),))
    g.add_pass("b", noop, stage=Stage.HDR_POST, reads=("x",), after=("a",),
               writes=(Target("y", "r8", Relative(1, of="x")),), side_effect=True)
    with pytest.raises(FrameGraphError, match="sizes depend on each other in a cycle"):
        g.compile((8, 8))
    g = base()
    g.add_pass("a", noop, stage=Stage.HDR_POST, reads=("hdr",),
               writes=(Target("x", "r8", Relative(1, of="nothing")),), side_effect=True)
    with pytest.raises(FrameGraphError, match="'x': size relative to 'nothing'"):
        g.compile((8, 8))


def test_arrays_cubes_mips_and_buffers_are_resources():
    g = base()
    g.add_pass("cascades", noop, stage=Stage.SHADOW, state=OPAQUE,
               writes=(Target("shadow_cascades", "depth24", (256, 256), layers=3),))
    g.add_pass("env", noop, stage=Stage.LIGHT_INPUTS,
               writes=(Target("env_cube", "rgba16f", (32, 32), cube=True),))
    g.add_pass("particles", noop, stage=Stage.TRANSLUCENT,
               writes=(Buffer("particles", 16 * 1000),))
    g.add_pass("thickness", noop, stage=Stage.TRANSLUCENT, reads=("particles",),
               after=("particles",), state=PassState(blend="additive"),
               writes=(Target("thickness", "r16f", Relative(0.5)),))
    g.add_pass("bloom", noop, stage=Stage.HDR_POST, reads=("hdr",),
               writes=(Target("bloom_chain", "rgba16f", Relative(0.5, of="hdr"), mips=6),))
    g.add_pass("final", noop, stage=Stage.HDR_POST, after=("bloom",),
               reads=("hdr", "bloom_chain", "thickness", "env_cube", "shadow_cascades"),
               writes=("hdr",))
    c = g.compile((64, 64))
    r = c.resources
    assert (r["shadow_cascades"].shape, r["shadow_cascades"].layers) == ("array", 3)
    assert r["env_cube"].shape == "cube" and r["bloom_chain"].mips == 6
    assert r["particles"].shape == "buffer" and "particles" not in c.units["thickness"]
    assert r["particles"].nbytes == 16000
    assert c.passes[[p.name for p in c.passes].index("thickness")].state.blend == "additive"


def test_optional_read_without_producer_gets_a_default_unit():
    g = FrameGraph()
    g.add_pass("gbuffer", noop, stage=Stage.GEOMETRY, writes=(Target("albedo", "rgba8"),))
    g.add_pass("lighting", noop, stage=Stage.LIGHTING,
               reads=("albedo", Read("shadow_map", optional=True, default=1.0)),
               writes=(Target("ldr", "rgba8"),))
    c = g.compile((8, 8))
    assert "shadow_map" in c.io["lighting"].missing and "shadow_map" in c.units["lighting"]
    with pytest.raises(FrameGraphError, match="unknown input"):
        g.add_pass("x", noop, stage=Stage.UI, reads=("nope",), writes=("ldr",))
        g.compile((8, 8))


def test_disabling_a_feature_culls_exactly_its_passes():
    g = base()
    g.add_pass("bloom.bright", noop, stage=Stage.HDR_POST, slot=HdrSlot.BLOOM, reads=("hdr",),
               writes=(Target("bloom_bright", "rgba16f", Relative(0.5)),), feature="bloom")
    g.add_pass("bloom.apply", noop, stage=Stage.HDR_POST, slot=HdrSlot.BLOOM,
               reads=("hdr", "bloom_bright"), writes=("hdr",), after=("bloom.bright",),
               feature="bloom")
    g.add_pass("rays", noop, stage=Stage.HDR_POST, slot=HdrSlot.LIGHT, reads=("hdr",),
               writes=("hdr",), feature="god_rays")
    on = {p.name for p in g.compile((8, 8)).passes}
    g.set_feature_enabled("bloom", False)
    off = g.compile((8, 8))
    assert on - {p.name for p in off.passes} == {"bloom.bright", "bloom.apply"}
    assert off.io["tonemap"].reads["hdr"] == "hdr#2" and "bloom_bright" not in off.resources


def test_json_lists_passes_resources_and_units():
    g = base()
    g.add_pass("fx", noop, stage=Stage.HDR_POST, reads=("hdr",), writes=("hdr",))
    data = json.loads(g.compile((64, 32)).to_json())
    fx = next(p for p in data["passes"] if p["name"] == "fx")
    assert fx == {**fx, "stage": "HDR_POST", "reads": ["hdr"], "writes": ["hdr#2"]}
    hdr = next(r for r in data["resources"] if r["name"] == "hdr")
    assert hdr["format"] == "rgba16f" and hdr["size"] == [64, 32] and hdr["kind"] == "transient"
    assert data["texture_units"]["available"] == 16 and data["texture_units"]["max_per_pass"] == 2
    text = g.compile((64, 32)).describe()
    assert "stage HDR_POST:" in text and "hdr#2" in text


def test_aliasing_can_be_switched_off_for_read_back():
    g = base()
    g.add_pass("a", noop, stage=Stage.HDR_POST, reads=("hdr",),
               writes=(Target("t0", "rgba16f"),))
    g.add_pass("b", noop, stage=Stage.HDR_POST, reads=("t0",), after=("a",),
               writes=(Target("t1", "rgba16f"),))
    g.add_pass("c", noop, stage=Stage.HDR_POST, reads=("hdr", "t1"), after=("b",),
               writes=("hdr",))
    shared = g.compile((16, 16))
    assert shared.bytes_saved > 0
    g.aliasing = False
    own = g.compile((16, 16))
    assert own.bytes_saved == 0
    assert all(len({lbl.split("#")[0] for lbl in p.resources}) == 1 for p in own.physical)
