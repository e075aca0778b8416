"""Architecture rules: import layers, one source for shared layouts, typed and checked access,
settings, and feature plugins whose order does not matter."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import esper
import numpy as np
import pytest
from pyglm import glm

from engine.access import AccessError, Resources
from engine.app import App
from engine.components import Camera
from engine.gpu.resources import Stage, Target
from engine.layouts import GBUFFER_LAYOUT, shader_defines
from engine.schedule import Phase, System
from engine.settings import SettingsError, SettingsGroup, setting

ROOT = Path(__file__).resolve().parents[1]


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


@pytest.mark.parametrize("package, forbidden", [("engine", {"game", "systems"}),
                                                ("systems", {"game"})])
def test_import_layers(package, forbidden):
    bad = {str(p.relative_to(ROOT)): sorted(imports_of(p) & forbidden)
           for p in (ROOT / package).rglob("*.py") if imports_of(p) & forbidden}
    assert not bad


def test_no_two_modules_are_called_view():
    names = [p.relative_to(ROOT) for pkg in ("engine", "systems", "game")
             for p in (ROOT / pkg).rglob("view.py")]
    assert names == []


GLSL_SOURCES = [p for p in sorted((ROOT / "shaders").rglob("*")) if p.is_file()] + sorted(
    (ROOT / "game" / "mods").glob("*.frag"))
KERNEL_SOURCES = sorted((ROOT / "kernels").glob("*.cl"))
_DEFINED = re.compile(r"#\s*define\s+(\w+)|\bconst\s+\w+\s+(\w+)\s*(?:\[[^]]*\])?\s*=")
_NUMBER = re.compile(r"(?<![\w.])\d+\.?\d*(?:[eE][-+]?\d+)?")


def defined_names(text: str) -> list[str]:
    """Names a GLSL or OpenCL source defines itself (#define NAME, const TYPE NAME =)."""
    return [a or b for a, b in _DEFINED.findall(text)]


def kernel_defines_all() -> dict[str, object]:
    """Every -D define the SPH kernels can get (with terrain, sorted grid and dfsph)."""
    from engine.sph.dfsph import dfsph_defines
    from engine.sph.params import SphParams
    from engine.sph.setup import HeightField
    from engine.sph.solver import kernel_defines

    p = SphParams()
    terrain = HeightField(np.zeros((2, 2), np.float32), (0.0, 0.0), 1.0)
    d = kernel_defines(p, 8, np.zeros(3), np.array([2, 2, 2]), None, terrain, True, 16)
    d.update(dfsph_defines(p, 8, terrain=True))
    return {k.split("(")[0]: v for k, v in d.items()}


def test_defines_helpers_find_what_they_look_for():
    assert defined_names("#define A 1\nconst float B[2] = x;\n  const int C = 2;\nint D = 3;") == [
        "A", "B", "C"]
    assert {"STAT_OVERFLOW", "NSTATS", "H", "VOL", "TNX", "WARM_DT"} <= set(kernel_defines_all())


def test_shaders_do_not_restate_shared_layouts():
    """G-buffer locations and encoding, material ids, shared array lengths and the atmosphere
    come from engine.layouts as #defines: no shader defines one of them again, nor writes a
    distinctive one (the planet's radii) as a number."""
    defines = shader_defines()
    distinctive = {k: float(v) for k, v in defines.items()
                   if isinstance(v, int | float) and abs(float(v)) >= 1000}
    assert {"ATMOSPHERE_BOTTOM", "ATMOSPHERE_TOP"} <= set(distinctive)
    offenders = []
    for path in GLSL_SOURCES:
        text = path.read_text()
        name = path.relative_to(ROOT).as_posix()
        for m in re.finditer(r"layout\s*\(\s*location\s*=\s*(\d+)\s*\)\s*out", text):
            offenders.append(f"{name}: literal output location {m.group(1)}")
        if re.search(r"MATERIAL_COUNT\s*=\s*\d", text):
            offenders.append(f"{name}: literal material count")
        if re.search(r"/\s*25[56]\b|\*\s*256\b", text):
            offenders.append(f"{name}: literal G-buffer encoding (use pack_material)")
        for ident in re.findall(r"\b(GBUFFER_[A-Z_]+|[A-Z_]+_MATERIAL_ID)\b", text):
            if ident not in defines:
                offenders.append(f"{name}: {ident} is no shared define")
        offenders += [f"{name}: defines {d} again" for d in defined_names(text) if d in defines]
        for number in _NUMBER.findall(text):
            for key, value in distinctive.items():
                if abs(float(number) - value) <= 1e-3 * abs(value):
                    offenders.append(f"{name}: {number} restates {key}")
    assert offenders == []
    colour = [n for n, f in GBUFFER_LAYOUT if f != "depth24"]
    assert [defines[f"GBUFFER_{n.upper()}"] for n in colour] == list(range(len(colour)))


def test_kernels_do_not_restate_their_defines():
    """The SPH kernels get their constants and the counter layout as -D defines only."""
    from engine.sph.stats import stats_defines

    defines = kernel_defines_all()
    stats = stats_defines()
    offenders = []
    for path in KERNEL_SOURCES:
        text = path.read_text()
        offenders += [f"{path.name}: defines {d} again" for d in defined_names(text) if d in defines]
        for m in re.finditer(r"\bstats\s*(?:\+|\[)\s*(\d+)", text):
            offenders.append(f"{path.name}: literal counter slot {m.group(1)}")
        for ident in re.findall(r"\bSTAT_[A-Z_]+\b", text):
            if ident not in stats:
                offenders.append(f"{path.name}: {ident} is no counter slot")
    assert KERNEL_SOURCES
    assert offenders == []


def test_gbuffer_writers_use_the_shared_locations(gl_ctx):
    """Every G-buffer fragment shader compiles with the injected defines (no literals left)."""
    from engine.gpu.program import load_program
    from engine.terrain.clipmap.splat import material_defines

    for vert, frag, defines in (("terrain_mesh/mesh.vert", "terrain_mesh/mesh.frag", {}),
                                ("vegetation/gbuffer.vert", "vegetation/gbuffer.frag", {}),
                                ("clipmap/clipmap.vert", "clipmap/clipmap.frag",
                                 material_defines())):
        load_program(gl_ctx, vert, frag, defines).release()


def test_resources_are_keyed_by_class():
    res = Resources()
    with pytest.raises(TypeError, match="resource keys are classes"):
        res["heat_haze.effect"] = 1


class Secret:
    pass


class Declared:
    pass


class Snoop(System):
    name = "snoop"
    phase = Phase.SIM
    reads = (Declared,)

    def run(self, app, dt):
        esper.get_component(Secret)


class Writer(System):
    name = "writer"
    phase = Phase.SIM
    reads = (Secret,)

    def run(self, app, dt):
        app.resources[Secret] = Secret()


def test_a_system_touching_what_it_did_not_declare_fails_with_its_name():
    for system, message in ((Snoop(), r"system 'snoop' reads Secret"),
                            (Writer(), r"system 'writer' writes Secret")):
        with App() as app:
            app.add_system(system)
            with pytest.raises(AccessError, match=message):
                app.run_ticks(1)


class Aim:
    """A component holding a pyglm vector (changed in place by `aim.at.y += 1`)."""

    def __init__(self):
        self.at = glm.vec3(0.0)


class Peeker(System):
    """Declares Camera and Aim only in reads, then changes one of them."""

    name = "peeker"
    phase = Phase.SIM
    reads = (Camera, Aim)

    def __init__(self, change):
        self.change = change

    def run(self, app, dt):
        for _, (cam, aim) in esper.get_components(Camera, Aim):
            self.change(cam, aim)


def _move(cam, aim):
    x, y, z = cam.position
    cam.position = (x, y + 1.0, z)


def _speed_up(cam, aim):
    cam.speed *= 2.0


def _aim_up(cam, aim):
    aim.at.y += 1.0


@pytest.mark.parametrize("change, field", [(_move, "Camera.position"), (_speed_up, "Camera.speed"),
                                           (_aim_up, "Aim.at")], ids=["assigned", "scalar", "in place"])
def test_an_undeclared_write_to_a_read_only_component_fails_with_the_systems_name(change, field):
    kind = field.split(".")[0]
    with App() as app:
        app.activate()
        esper.create_entity(Camera(), Aim())
        app.add_system(Peeker(change))
        with pytest.raises(AccessError, match=rf"system 'peeker' changes {field} in place but "
                                              rf"declares {kind} only in reads"):
            app.run_ticks(1)


def test_a_read_only_array_written_in_place_fails_and_reading_it_does_not():
    class Field:
        def __init__(self):
            self.values = np.zeros(4, np.float32)

    class Reader(System):
        name = "reader"
        phase = Phase.SIM
        reads = (Field,)
        write = False

        def run(self, app, dt):
            values = app.resources[Field].values
            float(values.sum())
            if self.write:
                values[2] = 1.0

    reader = Reader()
    with App() as app:
        app.resources[Field] = Field()
        app.add_system(reader)
        app.run_ticks(2)  # reading only
        reader.write = True
        with pytest.raises(AccessError, match=r"system 'reader' changes Field\.values in place"):
            app.run_ticks(1)


def test_a_pass_touching_ecs_data_fails_with_its_name(gl_ctx):
    app = App(gl=gl_ctx, output_size=(8, 8))

    def peek(ctx):
        esper.get_component(Declared)

    app.graph.add_pass("peek", peek, stage=Stage.TONEMAP, writes=(Target("ldr", "rgba8"),))
    with app:
        app.start()
        with pytest.raises(AccessError, match=r"pass 'peek' reads Declared"):
            app.execute_graph()


def test_settings_parse_validate_and_name_the_choices():
    from dataclasses import dataclass

    @dataclass
    class Fog(SettingsGroup):
        group = "fog"
        enabled: bool = setting(True, "fog on")
        density: float = setting(0.5, "how thick", range=(0.0, 1.0))
        mode: str = setting("exp", "falloff", choices=("exp", "linear"))

    with App() as app:
        fog = app.settings.add(Fog)
        assert app.settings.set("fog.density", "0.25") == 0.25 and fog.density == 0.25
        app.settings.set("fog.enabled", "off")
        assert fog.enabled is False and "fog" in app.graph.disabled_features
        for key, value, message in (("fog.density", "nan", "finite"),
                                    ("fog.density", "2", r"out of range \[0.0, 1.0\]"),
                                    ("fog.density", "abc", "expected a number"),
                                    ("fog.enabled", "maybe", "true or false"),
                                    ("fog.mode", "cubic", "not one of: exp, linear"),
                                    ("fog.colour", "1", r"unknown setting 'fog.colour' \(known: "
                                                        r"fog.density, fog.enabled, fog.mode\)")):
            with pytest.raises(SettingsError, match=message):
                app.settings.set(key, value)


def test_unknown_override_is_reported_at_start():
    from game.scene import build_app

    app = build_app(0, {"scene": "mesh", "mesh_size": 33, "settings": {"nosuch.enabled": "0"}},
                    gl=None, script=None, use_entry_points=False)
    with app, pytest.raises(SettingsError, match=r"unknown setting 'nosuch.enabled' \(known: .*"
                                                  r"shadow.enabled"):
        app.start()


def test_feature_order_does_not_change_the_frame():
    """The render features declared in reverse give the same compiled graph."""
    import game.scene as scene

    def compiled(features):
        saved = scene.RENDER_FEATURES
        scene.RENDER_FEATURES = features
        try:
            app = scene.build_app(0, {"scene": "mesh", "mesh_size": 33}, gl=None, script=None,
                                  use_entry_points=False)
            with app:
                app.start()
                return app.graph.compile((64, 48))
        finally:
            scene.RENDER_FEATURES = saved

    a = compiled(scene.RENDER_FEATURES)
    b = compiled(tuple(reversed(scene.RENDER_FEATURES)))
    assert [p.name for p in a.passes] == [p.name for p in b.passes]
    assert a.io == b.io and a.units == b.units


def test_disabling_a_demo_feature_culls_exactly_its_passes():
    from game.scene import build_app

    def passes(settings):
        app = build_app(0, {"scene": "mesh", "mesh_size": 33, "settings": settings}, gl=None,
                        script=None, use_entry_points=False)
        with app:
            app.start()
            return {p.name for p in app.graph.compile((64, 48)).passes}

    every = passes({})
    assert every - passes({"shadow.enabled": "false"}) == {"shadow", "shadow.terrain",
                                                           "shadow.vegetation"}
    assert every - passes({"vegetation.enabled": "false"}) == {"gbuffer.vegetation",
                                                               "shadow.vegetation"}
    assert every - passes({"sea.enabled": "false"}) == {"water.sea"}
    assert every - passes({"water.enabled": "false"}) == {
        "water.still", "fluid.depth", "fluid.thickness", "fluid.filter_x", "fluid.filter_y",
        "fluid.low", "fluid.normals", "water.composite"}


def test_splat_textures_follow_the_world_seed():
    from engine.terrain.clipmap import ArrayHeightSource, ClipmapConfig
    from systems.clipmap import clipmap

    def seed_of(world_seed):
        import numpy as np

        with App(seed=world_seed) as app:
            clipmap(app, ArrayHeightSource(np.zeros((65, 65), np.float32)), ClipmapConfig(15, 2))
            return app.system("clipmap_draw").seed

    assert seed_of(1) == seed_of(1) != seed_of(2)
