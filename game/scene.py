"""The demo scene as plugins: core systems, then the scene's entities.

`build_app` is the one place an App for the demo is made, so `render`,
`record`, `replay`, `profile` and `graph` all run the same engine.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import esper
import moderngl
import numpy as np

from engine.app import App
from engine.components import Camera, InputState, Sun
from engine.errors import DeviceUnavailable, TerraError
from engine.gpu.cl import ClDevice, create_cl_context
from engine.input import InputSource, ScriptedInput
from engine.mods import load_mods
from engine.sph.demo import DEMO_WATER
from engine.terrain import WorldRecipe, default_recipe, generate_world
from engine.terrain.biomes import Desert, Lake
from engine.terrain.clipmap import ClipmapConfig, ViewHeightSource
from engine.terrain.plan import make_plan
from engine.terrain.water import still_water as still_water_levels
from engine.world.block import CorruptBlockError, block_nbytes
from engine.world.store import WorldStore
from game.cameras import CameraTour, NamedCameras, named_cameras, place_camera
from game.commands._checks import require_memory
from game.input_scripts import get_script
from game.presets import graphics, scene_options
from game.river_water import RiverCourse, add_river_water, focus_of
from game.showcase_cameras import showcase_cameras
from game.vegetation import vegetation
from game.world import demo_world_path
from systems.antialias import antialias
from systems.bloom import bloom
from systems.camera import CameraSystem, GroundClamp
from systems.clipmap import clipmap
from systems.gbuffer import gbuffer
from systems.god_rays import god_rays
from systems.input import InputSystem
from systems.lighting import lighting
from systems.menu import menu
from systems.post import tonemap
from systems.present import present
from systems.sea import Sea, sea
from systems.shadow import shadows
from systems.sky import SkySettings, sky
from systems.ssao import ssao
from systems.still_water import StillWater, still_water, still_water_mesh
from systems.streaming import StreamingSystem
from systems.sun import SunSystem
from systems.terrain_mesh import TerrainMesh, terrain_mesh
from systems.ui import BufferView, buffer_view, check_view_names
from systems.view_matrices import ViewSystem
from systems.water import fluid

__all__ = ["core", "world_scene", "mesh_scene", "build_app", "DEFAULT_CONFIG", "RENDER_FEATURES"]

DEFAULT_CONFIG: dict[str, Any] = {
    "scene": "world",  # "world": clipmap over a streamed store; "mesh": one static mesh
    "world": None,  # a store file to stream; None: the generated demo world
    "world_size": 1025, "spacing": 2.0, "world_cache": None,  # None: the user's cache folder
    "stream_sync": False,  # True: wait for streamed blocks each tick (deterministic replays)
    "clipmap_n": 127, "clipmap_levels": 5,
    "ring": None,  # blocks per side of the streamed ring; None: enough for the clipmap
    "river_water": True,  # SPH water on the river reach in view (with sph.enabled)
}


# The render features of the demo; each declares its passes into stages, so this list's
# order does not matter to the frame (a test renders it reversed).
RENDER_FEATURES = (shadows, sky, gbuffer, sea, still_water, fluid, ssao, lighting, god_rays,
                   bloom, tonemap, antialias, buffer_view, menu, present)


def core(app: App) -> None:
    """The engine's core systems and render features, and the input state entity."""
    for system in (InputSystem(), CameraSystem(), SunSystem(), ViewSystem()):
        app.add_system(system)
    app.use(*RENDER_FEATURES)
    esper.create_entity(InputState())


def world_scene(app: App) -> None:
    """The demo: a world store streamed around the camera, drawn as a geometry clipmap.

    Without a `world` file in the config, the default world of the seed is generated
    into `world_cache` once and streamed from there.
    """
    cfg = app.config
    path = cfg.optional_text("world") or demo_world_path(
        cfg.integer("world_size"), app.seed, cfg.number("spacing"), cfg.optional_text("world_cache"))
    clip_cfg = ClipmapConfig(cfg.integer("clipmap_n"), cfg.integer("clipmap_levels"))
    with WorldStore.open(path, readonly=True) as store:
        sea_level = float(store.header.recipe.get("sea_level", 0.0))
        block = store.header.block_size
        water, cameras, course = store_water_and_cameras(store)
    if course is not None:
        app.resources[RiverCourse] = course
    if water is not None:
        esper.create_entity(water)
    if cameras is not None:
        app.resources[NamedCameras] = cameras
    # The ring must hold the coarsest level (n cells of 2^(L-1)) plus the recentring slack;
    # off the world the view serves a dummy block well under the sea.
    reach = clip_cfg.n * (1 << (clip_cfg.levels - 1)) / 2
    k = cfg.integer("ring", 0) or 2 * (math.ceil(reach / block) + 1) + 1
    require_memory(k * k * block_nbytes(block), f"{path}: header field 'block_size' ({block}):"
                                                f" the streamed ring of {k}x{k} blocks")
    streaming = app.add_system(StreamingSystem.over_store(
        str(path), sync=cfg.flag("stream_sync"), k=k, dummy_height=sea_level - 50.0))
    view = streaming.view
    assert view is not None  # over_store opens the view at once
    clipmap(app, ViewHeightSource(view), clip_cfg)
    esper.create_entity(Sea(level=sea_level))
    centre = (view.size - 1) * view.spacing / 2
    start = (centre, 0.0, centre * 1.6)
    view.update(start)
    view.wait_ready()  # the first frame shows real terrain; later blocks stream in behind
    ground = max(view.height_at(start[0], start[2]), sea_level)
    esper.create_entity(Camera(position=(start[0], ground + 90.0, start[2]), yaw=0.0, pitch=-0.3))
    app.resources[GroundClamp] = GroundClamp(view.height_at, clearance=6.0)
    esper.create_entity(Sun(time_of_day=cfg.number("time_of_day", 0.33),
                            day_length_s=app.settings.get(SkySettings).day_length))


def store_water_and_cameras(store: Any) -> tuple[StillWater | None, NamedCameras | None, Any]:
    """The lakes' and the river's surfaces and the named viewpoints of a generated world
    store, and the river's course (None each: a store without a recipe of lakes or rivers)."""
    header = store.header
    if not header.recipe or not (header.recipe.get("lakes") or header.recipe.get("rivers")):
        return None, None, None
    n, bs = header.size, header.block_size
    require_memory(n * n * 5, f"{store.path}: header field 'size' ({n}): the {n}x{n} height "
                              "and material map of the lakes and river")
    recipe = WorldRecipe.from_dict(dict(header.recipe), str(store.path))
    material = np.zeros((n, n), np.uint8)
    height = np.zeros((n, n), np.float32)

    for bz in range(header.blocks_per_side):
        for bx in range(header.blocks_per_side):
            try:
                block = store.read_block(bx, bz)
            except CorruptBlockError as exc:  # the same words as a block met while streaming
                raise TerraError(f"damaged world store: {exc}; `terra verify` lists them all") \
                    from None
            if block is None:
                continue
            z0, x0 = bz * bs, bx * bs
            material[z0:z0 + bs, x0:x0 + bs] = block.material[:n - z0, :n - x0]
            height[z0:z0 + bs, x0:x0 + bs] = block.height[:n - z0, :n - x0]
    plan = make_plan(recipe)
    level = still_water_levels(plan, np.arange(n), np.arange(n), material)
    water = still_water_mesh(level, float(recipe.spacing))
    course = plan_course(plan, height, float(recipe.spacing))
    cameras = plan_cameras(plan, height, float(recipe.spacing), float(recipe.sea_level),
                           material)
    return water, cameras, course


def plan_course(plan: Any, height: Any, spacing: float) -> Any:
    """The first river's course (game.river_water.RiverCourse), None without a river."""
    river = [s for s in plan.stamps if isinstance(s, Lake) and s.carve]
    if len(river) < 2:
        return None
    cells = np.array([(s.cx, s.cz) for s in river])
    levels = np.array([s.level for s in river], np.float32)
    return RiverCourse(cells * spacing, levels, height, spacing)


def plan_cameras(plan: Any, height: Any, spacing: float, sea_level: float,
                 material: Any = None) -> NamedCameras | None:
    """Named viewpoints from a plan's first river and the lake nearest its mouth, and (with
    the material map) the sea, desert, forest and sunset (game.showcase_cameras)."""
    river = [s for s in plan.stamps if isinstance(s, Lake) and s.carve]
    lakes = [s for s in plan.stamps if isinstance(s, Lake) and not s.carve]
    if len(river) < 2 or not lakes:
        return None
    course = np.array([(s.cx, s.cz) for s in river]) * spacing
    mouth = course[-1] / spacing
    lake = min(lakes, key=lambda s: (s.cx - mouth[0]) ** 2 + (s.cz - mouth[1]) ** 2)
    n = height.shape[0]

    def height_at(x: float, z: float) -> float:
        i = int(np.clip(round(z / spacing), 0, n - 1))
        j = int(np.clip(round(x / spacing), 0, n - 1))
        return float(height[i, j])

    cameras = named_cameras(course, (lake.cx * spacing, lake.cz * spacing, lake.ax * spacing),
                            height_at, sea_level)
    if material is None:
        return cameras
    deserts = [(s.cx * spacing, s.cz * spacing, min(s.rx, s.rz) * spacing) for s in plan.stamps
               if isinstance(s, Desert)]
    extra = showcase_cameras(height, material, spacing, sea_level, deserts, Sun().azimuth,
                             height_at)
    return NamedCameras({**cameras.poses, **{p.name: p for p in extra}})


def mesh_scene(app: App) -> None:
    """A small world drawn as one static mesh (no streaming): the sea, the camera, the sun."""
    terrain_mesh(app)
    size = app.config.integer("mesh_size", 257)
    recipe = default_recipe(size, app.seed)
    recipe.spacing = app.config.number("spacing", 2.0)
    world = generate_world(recipe)
    half = (size - 1) * recipe.spacing / 2
    mesh = TerrainMesh(world.height, recipe.spacing, (-half, -half),
                       normals=world.normal, materials=world.material)
    esper.create_entity(mesh)

    level = still_water_levels(make_plan(recipe), np.arange(size), np.arange(size), world.material)
    esper.create_entity(still_water_mesh(level, recipe.spacing, (-half, -half)))
    esper.create_entity(Sea(level=recipe.sea_level))
    app.resources[GroundClamp] = GroundClamp(mesh.height_at, clearance=6.0)
    esper.create_entity(Camera(position=(0.0, 90.0, half * 0.9), yaw=0.0, pitch=-0.3))
    esper.create_entity(Sun(time_of_day=app.config.number("time_of_day", 0.33),
                            day_length_s=app.settings.get(SkySettings).day_length))


def _has_cl_device(app: App) -> bool:
    """Whether the river's SPH water can run: an OpenCL device that compiles kernels. Without
    one the demo goes on with still water on the river and says why, once, on stderr."""
    if app.resources.get(ClDevice) is not None:
        return True
    try:
        app.resources[ClDevice] = create_cl_context()
    except DeviceUnavailable as exc:
        print(f"terra: warning: no SPH water on the river: {exc}", file=sys.stderr)
        return False
    return True


def build_app(seed: int = 0, config: Mapping[str, object] | None = None,
              gl: moderngl.Context | None = None,
              size: tuple[int, int] = (640, 360), profile: bool = False,
              mods: Sequence[str | Path] = (), script: str | None = "flyover",
              use_entry_points: bool = True, strict_mods: bool = False) -> App:
    """Make the demo App: core, scene, mods; input from `script` (None: no source); with
    `strict_mods` a failing mod raises `ModFailure` instead of being dropped."""
    cfg = dict(DEFAULT_CONFIG)
    cfg.update(scene_options(config or {}))  # recorded with the rest, so replays match
    cfg.update(config or {})
    app = App(seed=seed, config=cfg, gl=gl, output_size=size, profile=profile,
              strict_mods=strict_mods)
    # the preset first, the config's own settings on top; validated as features register
    graphics(app, dict(cfg.get("settings") or {}))
    if cfg.get("buffer_view"):
        app.resources[BufferView] = BufferView(list(cfg["buffer_view"]))

    scenes = {"world": world_scene, "mesh": mesh_scene}
    if cfg["scene"] not in scenes:
        raise TerraError(f"unknown scene {cfg['scene']!r} (known: {', '.join(scenes)})")
    app.use(core, scenes[cfg["scene"]], vegetation)
    if cfg.get("camera") is not None:
        cameras = app.resources.get(NamedCameras)
        if cameras is None:
            raise TerraError(f"--camera {cfg['camera']!r}: the {cfg['scene']} scene has no "
                             "named cameras")
        pose = cameras.get(str(cfg["camera"]))
        app.activate()
        pose.apply(esper.get_component(Camera)[0][1])
        if pose.time_of_day is not None and "time_of_day" not in (config or {}):
            for _, sun in esper.get_component(Sun):  # the view is made for its hour
                sun.time_of_day = pose.time_of_day
    if cfg.get("camera_pos") is not None or cfg.get("camera_look_at") is not None:
        app.activate()
        suns = esper.get_component(Sun)
        place_camera(esper.get_component(Camera)[0][1], suns[0][1] if suns else None,
                     cfg.get("camera_pos"), cfg.get("camera_look_at"))
    course = app.resources.get(RiverCourse)
    if course is not None and cfg["river_water"] and app.settings.value("sph.enabled") \
            and _has_cl_device(app):
        app.activate()
        add_river_water(app, course, focus_of(esper.get_component(Camera)[0][1]),
                        int(app.settings.value("sph.particles")),
                        DEMO_WATER.with_solver(str(app.settings.value("sph.solver"))))
    load_mods(app, mods, use_entry_points=use_entry_points)
    if cfg.get("buffer_view") is not None:
        check_view_names(app, list(cfg["buffer_view"]))
    if script == "tour":  # no input: the camera flies through the named viewpoints
        if app.resources.get(NamedCameras) is None:
            raise TerraError(f"the tour needs named cameras; the {cfg['scene']} scene has none")
        app.add_system(CameraTour())
        app.resources[InputSource] = ScriptedInput(get_script("tour"), script)
    elif script is not None:
        app.resources[InputSource] = ScriptedInput(get_script(script), script)
    return app
