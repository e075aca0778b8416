"""The whole render chain the sky, post-chain and water features need, declared and compiled
without a GPU: every pass in its stage, versions, relative sizes, arrays, mip chains, buffers."""

from engine.gpu.framegraph import FrameGraph
from engine.gpu.resources import (
    OPAQUE,
    Buffer,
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


def full_chain() -> FrameGraph:
    g = FrameGraph()
    add = g.add_pass
    # SHADOW: 3 cascades in one depth array; casters draw into it in any order
    add("shadow", noop, stage=Stage.SHADOW, feature="shadow",
        writes=(Target("shadow_cascades", "depth24", (1024, 1024), layers=3, clear=1.0),))
    for caster in ("terrain", "vegetation"):
        add(f"shadow.{caster}", noop, stage=Stage.SHADOW, state=PassState(depth_test=True,
                                                                          cull="front"),
            feature=("shadow", caster), writes=(Write("shadow_cascades", commutative=True),))
    # GEOMETRY: the G-buffer, then terrain, plants (and impostors), still water
    add("gbuffer", noop, stage=Stage.GEOMETRY,
        writes=(Target("albedo", "rgba8"), Target("normal", "rgba16f"),
                Target("material", "rgba8"), Target("depth", "depth24", clear=1.0)))
    for name in ("terrain", "vegetation", "impostors", "still_water"):
        add(f"gbuffer.{name}", noop, stage=Stage.GEOMETRY, state=OPAQUE, feature=name,
            writes=tuple(Write(n, True) for n in ("albedo", "normal", "material", "depth")))
    # LIGHT_INPUTS: sky LUTs, clouds, environment cubemap, SSAO at half size
    add("sky.transmittance", noop, stage=Stage.LIGHT_INPUTS, feature="sky",
        writes=(Target("sky_transmittance", "rgba16f", (256, 64), persistent=True),))
    add("sky.multiscatter", noop, stage=Stage.LIGHT_INPUTS, feature="sky",
        reads=("sky_transmittance",),
        writes=(Target("sky_multiscatter", "rgba16f", (32, 32), persistent=True),))
    add("sky.view", noop, stage=Stage.LIGHT_INPUTS, feature="sky",
        reads=("sky_transmittance", "sky_multiscatter"),
        writes=(Target("sky_view", "rgba16f", (192, 108)),))
    add("clouds", noop, stage=Stage.LIGHT_INPUTS, feature="clouds", reads=("sky_transmittance",),
        writes=(Target("cloud_layer", "rgba16f", Relative(0.25)),))
    add("environment", noop, stage=Stage.LIGHT_INPUTS, feature="sky", reads=("sky_view",),
        writes=(Target("env_cube", "rgba16f", (64, 64), cube=True, mips=5),))
    add("ssao", noop, stage=Stage.LIGHT_INPUTS, feature="ssao", reads=("depth", "normal"),
        writes=(Target("ao_raw", "r8", Relative(0.5, of="depth")),))
    add("ssao.blur", noop, stage=Stage.LIGHT_INPUTS, feature="ssao", after=("ssao",),
        reads=("ao_raw", "depth"), writes=(Target("ao", "r8", Relative(1.0, of="ao_raw")),))
    # LIGHTING
    add("lighting", noop, stage=Stage.LIGHTING,
        reads=("albedo", "normal", "material", "depth", Read("shadow_cascades", optional=True,
                                                              default=1.0),
               Read("ao", optional=True, default=(1.0, 1.0, 1.0, 1.0)), "sky_view",
               "sky_transmittance", Read("cloud_layer", optional=True), "env_cube"),
        writes=(Target("hdr", "rgba16f", clear=None),))
    # TRANSLUCENT: SPH particles -> depth, additive thickness, filter, normals, composite
    add("sph.upload", noop, stage=Stage.TRANSLUCENT, feature="water",
        writes=(Buffer("particles", 16 * 65536),))
    add("fluid.depth", noop, stage=Stage.TRANSLUCENT, feature="water", after=("sph.upload",),
        reads=("particles",), state=OPAQUE,
        writes=(Target("fluid_depth", "r32f", Relative(0.5, of="hdr")),
                Target("fluid_zbuf", "depth24", Relative(0.5, of="hdr"), clear=1.0)))
    add("fluid.thickness", noop, stage=Stage.TRANSLUCENT, feature="water",
        after=("sph.upload",), reads=("particles",),
        state=PassState(blend="additive", depth_write=False),
        writes=(Target("fluid_thickness", "r16f", Relative(0.5, of="hdr")),))
    add("fluid.filter", noop, stage=Stage.TRANSLUCENT, feature="water", after=("fluid.depth",),
        reads=("fluid_depth",), writes=(Target("fluid_smooth", "r32f",
                                                Relative(1.0, of="fluid_depth")),))
    add("fluid.normals", noop, stage=Stage.TRANSLUCENT, feature="water", after=("fluid.filter",),
        reads=("fluid_smooth",), writes=(Target("fluid_normal", "rgba16f",
                                                 Relative(1.0, of="fluid_depth")),))
    add("water.composite", noop, stage=Stage.TRANSLUCENT, feature="water",
        after=("fluid.normals", "fluid.thickness"),
        reads=("hdr", "depth", "fluid_smooth", "fluid_normal", "fluid_thickness", "env_cube"),
        writes=("hdr",))
    # HDR_POST: god rays, then a 6-level bloom pyramid sized from hdr
    add("god_rays.mask", noop, stage=Stage.HDR_POST, slot=HdrSlot.LIGHT, feature="god_rays",
        reads=("depth",), writes=(Target("rays_mask", "r8", Relative(0.5, of="hdr")),))
    add("god_rays", noop, stage=Stage.HDR_POST, slot=HdrSlot.LIGHT, feature="god_rays",
        after=("god_rays.mask",), reads=("hdr", "rays_mask"), writes=("hdr",))
    add("bloom.down", noop, stage=Stage.HDR_POST, slot=HdrSlot.BLOOM, feature="bloom",
        reads=("hdr",), writes=(Target("bloom_pyramid", "rgba16f", Relative(0.5, of="hdr"),
                                       mips=6),))
    add("bloom.apply", noop, stage=Stage.HDR_POST, slot=HdrSlot.BLOOM, feature="bloom",
        after=("bloom.down",), reads=("hdr", "bloom_pyramid"), writes=("hdr",))
    # TONEMAP: auto exposure (persistent history), local tone mapping
    add("exposure", noop, stage=Stage.TONEMAP, feature="tonemap", reads=("hdr",),
        writes=(Target("exposure", "r32f", (1, 1), persistent=True),))
    add("tonemap.local", noop, stage=Stage.TONEMAP, feature="tonemap", after=("exposure",),
        reads=("hdr", "exposure"), writes=(Target("ldr", "rgba8"),))
    # UI and PRESENT
    add("ui.overlay", noop, stage=Stage.UI, feature="ui", reads=("ldr",), writes=("ldr",),
        state=PassState(blend="alpha"))
    add("present", noop, stage=Stage.PRESENT, reads=("ldr",), side_effect=True)
    return g


def test_the_whole_chain_compiles_in_stage_order_with_versions():
    c = full_chain().compile((480, 270), max_units=16)
    names = [p.name for p in c.passes]
    assert len(names) == 30 and not c.culled
    stages = [p.stage for p in c.passes]
    assert stages == sorted(stages)
    assert names.index("water.composite") < names.index("god_rays") < names.index("bloom.apply")
    io = c.io
    assert io["lighting"].writes["hdr"] == "hdr"
    assert io["water.composite"].writes["hdr"] == "hdr#2"
    assert io["god_rays"].reads["hdr"] == "hdr#2" and io["god_rays"].writes["hdr"] == "hdr#3"
    assert io["bloom.down"].reads["hdr"] == "hdr#3"
    assert io["tonemap.local"].reads["hdr"] == "hdr#4"
    assert io["present"].reads["ldr"] == "ldr#2"
    assert io["lighting"].reads["albedo"] == "albedo#5"  # gbuffer + four geometry features
    r = c.resources
    assert r["shadow_cascades"].layers == 3 and r["shadow_cascades"].shape == "array"
    assert r["ao_raw"].size == (240, 135) and r["ao"].size == (240, 135)
    assert r["bloom_pyramid"].size == (240, 135) and r["bloom_pyramid"].mips == 6
    assert r["env_cube"].shape == "cube" and r["particles"].shape == "buffer"
    assert c.passes[names.index("fluid.thickness")].state.blend == "additive"
    assert c.max_units_per_pass <= 16
    for units in c.units.values():
        assert len(set(units.values())) == len(units)
    assert c.bytes_saved > 0  # transient targets share textures


def test_switching_features_off_culls_their_passes_and_keeps_the_rest_valid():
    g = full_chain()
    every = {p.name for p in g.compile((480, 270)).passes}
    for feature in ("shadow", "ssao", "water", "god_rays", "bloom", "clouds", "vegetation"):
        g.set_feature_enabled(feature, False)
    c = g.compile((480, 270))
    gone = every - {p.name for p in c.passes}
    assert gone == {"shadow", "shadow.terrain", "shadow.vegetation", "gbuffer.vegetation",
                    "ssao", "ssao.blur", "sph.upload", "fluid.depth", "fluid.thickness",
                    "fluid.filter", "fluid.normals", "water.composite", "god_rays.mask",
                    "god_rays", "bloom.down", "bloom.apply", "clouds"}
    assert "cloud_layer" in c.io["lighting"].missing and "particles" not in c.resources
    assert c.io["tonemap.local"].reads["hdr"] == "hdr"  # nothing drew onto hdr after lighting
