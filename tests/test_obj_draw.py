"""Instanced vegetation drawing through the frame graph: dissolve rule, culling, shadow depth."""

from __future__ import annotations

from types import SimpleNamespace

import esper
import numpy as np
import pytest
from PIL import Image

from engine.components import Camera
from engine.frame_data import FrameData, frame_data
from engine.gpu.framegraph import FrameGraph
from engine.gpu.graph_runtime import GraphRuntime
from engine.gpu.resources import Stage, Target
from engine.settings import Settings
from engine.shadow_cascades import Cascade
from systems.gbuffer import GBUFFER
from systems.scatter import VegetationBatch
from systems.vegetation import VegetationSystem
from systems.vegetation.instanced import VEGETATION_MATERIAL, gather_instances

pytestmark = pytest.mark.gl
SIZE = (64, 64)


def card_model(folder, name, d):
    """A 2 m square card facing +z; its texture is transparent on the left half."""
    m = folder / name
    m.mkdir(parents=True)
    img = np.zeros((16, 16, 4), np.uint8)
    img[..., :3] = (200, 40, 40)
    img[:, 8:, 3] = 255  # right half opaque, left half alpha 0
    Image.fromarray(img).save(m / "card.png")
    (m / f"{name}.mtl").write_text(f"newmtl card\nKd 1 1 1\nd {d}\nmap_Kd card.png\n"
                                   "map_d card.png\n")
    (m / f"{name}.obj").write_text(
        f"mtllib {name}.mtl\nv -1 0 0\nv 1 0 0\nv 1 2 0\nv -1 2 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nusemtl card\n"
        "f 1/1/1 2/2/1 3/3/1 4/4/1\n")


def render(gl_ctx, tmp_path, instances, d=0.5, cull=100.0, shadow=False):
    """Draw `instances` [(model, x, y, z)] of the card through a small frame graph."""
    esper.switch_world(f"veg-draw-{tmp_path.name}-{d}-{cull}-{shadow}")
    esper.clear_database()
    card_model(tmp_path, "alpha", d)
    card_model(tmp_path, "solid", 1.0)
    names = ("alpha", "solid")
    graph = FrameGraph()
    graph.add_pass("gbuffer", lambda ctx: None, stage=Stage.GEOMETRY, writes=GBUFFER)
    graph.add_pass("shadow", lambda ctx: None, stage=Stage.SHADOW,
                   writes=(Target("shadow_map", "depth24", SIZE, clear=1.0, filter="nearest"),))
    app = SimpleNamespace(gl=gl_ctx, graph=graph, resources={}, settings=Settings())
    veg = VegetationSystem(names, folder=tmp_path, cull={"alpha": cull, "solid": cull})
    veg.declare(app)
    cam = Camera(position=(0.0, 1.0, 4.0), yaw=0.0, pitch=0.0, near=0.1, far=200.0)
    frame = frame_data(cam, None, SIZE, 0.0)
    # one cascade over the whole target that draws from the camera here
    frame.cascades = [Cascade(0, 0.0, 100.0, frame.view_proj, (0, 0, *SIZE), 0.01,
                              frame.camera_pos, 1000.0, redraw=True)]
    app.resources[FrameData] = frame
    graph.output = "shadow_map" if shadow else "albedo"
    for model, x, y, z in instances:
        esper.create_entity(VegetationBatch((0, 0), 0, np.array([model], np.uint16),
                                            np.array([[x, y, z]], np.float32),
                                            np.zeros(1, np.float32), np.ones(1, np.float32)))
    compiled = graph.compile(SIZE, int(gl_ctx.info["GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS"]))
    runtime = GraphRuntime(gl_ctx, graph, compiled)
    veg.prepare(gl_ctx)
    veg.run(app, 0.0)
    runtime.execute(frame=frame)
    out = {}
    for name in ("shadow_map",) if shadow else ("albedo", "material"):
        tex = runtime.texture(name)
        if name == "shadow_map":
            out[name] = np.frombuffer(tex.read(), np.float32).reshape(SIZE[1], SIZE[0])
        else:
            out[name] = np.frombuffer(tex.read(), np.uint8).reshape(SIZE[1], SIZE[0], 4)
    out["drawn"] = veg.drawn
    out["units"] = compiled.units
    runtime.release()
    veg.teardown(app)
    return out


def test_dissolve_rule_discards_transparent_half(gl_ctx, tmp_path):
    out = render(gl_ctx, tmp_path, [(0, 0.0, 0.0, 0.0)], d=0.5)
    a = out["albedo"]
    covered = a[..., 3] > 0
    cols = np.flatnonzero(covered.any(axis=0))
    assert cols.size > 5
    centre = SIZE[0] // 2
    # only the right half of the card (x > 0 -> right of the image centre) is drawn
    assert cols.min() >= centre - 1
    assert (a[covered][:, 0] > 150).all()  # red texel colour
    assert (out["material"][covered][:, 2] == VEGETATION_MATERIAL).all()
    assert out["units"]["gbuffer.vegetation"] == {"vegetation.textures": 0,
                                                  "vegetation.impostor_albedo": 1,
                                                  "vegetation.impostor_normal": 2}


def test_d_equal_one_draws_the_whole_card(gl_ctx, tmp_path):
    out = render(gl_ctx, tmp_path, [(1, 0.0, 0.0, 0.0)])
    cols = np.flatnonzero((out["albedo"][..., 3] > 0).any(axis=0))
    assert cols.min() < SIZE[0] // 2 - 5 < SIZE[0] // 2 + 5 < cols.max()


def test_distance_culling(gl_ctx, tmp_path):
    near = render(gl_ctx, tmp_path / "n", [(1, 0.0, 0.0, -20.0)], cull=30.0)
    far = render(gl_ctx, tmp_path / "f", [(1, 0.0, 0.0, -40.0)], cull=30.0)
    assert near["drawn"] == 1 and (near["albedo"][..., 3] > 0).any()
    assert far["drawn"] == 0 and not (far["albedo"][..., 3] > 0).any()


def test_shadow_pass_uses_same_geometry_and_alpha_test(gl_ctx, tmp_path):
    out = render(gl_ctx, tmp_path, [(0, 0.0, 0.0, 0.0)], shadow=True)
    depth = out["shadow_map"]
    hit = depth < 1.0
    cols = np.flatnonzero(hit.any(axis=0))
    assert cols.size > 5 and cols.min() >= SIZE[0] // 2 - 1


def test_gather_instances_groups_by_model_and_culls():
    b = SimpleNamespace(model=np.array([1, 0, 1, 0], np.uint16),
                        position=np.array([[0, 0, 0], [1, 0, 0], [50, 0, 0], [2, 0, 0]],
                                          np.float32),
                        yaw=np.arange(4, dtype=np.float32), scale=np.ones(4, np.float32))
    out = gather_instances([b], 2, np.zeros(3), np.array([10.0, 100.0]))
    assert out[0][:, 3].tolist() == [1.0, 3.0]
    assert out[1][:, 3].tolist() == [0.0, 2.0]
    out = gather_instances([b], 2, np.zeros(3), np.array([10.0, 10.0]))
    assert len(out[1]) == 1


def test_demo_frame_contains_vegetation(gl_ctx):
    from game.headless import render_frames
    from game.scene import build_app

    app = build_app(0, gl=gl_ctx, size=(160, 90), script="flyover", use_entry_points=False)
    try:
        render_frames(app, 1, 10)
        veg = app.system("vegetation")
        mat = np.frombuffer(app.runtime.texture("material").read(), np.uint8).reshape(90, 160, 4)
        assert veg.drawn > 100
        assert (mat[..., 2] == VEGETATION_MATERIAL).sum() > 20
        assert "gbuffer.vegetation" in [p.name for p in app.compiled.passes]
        # the shadow pass casts the same instances and samples the plant textures
        assert "vegetation.textures" in app.compiled.units["shadow.vegetation"]
    finally:
        app.close()


def test_instance_cache_repacks_only_when_batches_change():
    from systems.vegetation.instanced import InstanceCache

    def batch(x, model):
        return SimpleNamespace(model=np.array([model], np.uint16), chunk=(x,),
                               position=np.array([[x, 0, 0]], np.float32),
                               yaw=np.zeros(1, np.float32), scale=np.ones(1, np.float32))

    a, b = batch(1.0, 0), batch(2.0, 1)
    cache = InstanceCache(2)
    cache.update([a, b])
    packed = cache.packed
    cache.update([a, b])
    assert cache.packed is packed  # unchanged batches: no repacking
    cache.update([a])
    vis = cache.visible(np.zeros(3), np.array([10.0, 10.0]))
    assert len(vis[0]) == 1 and len(vis[1]) == 0


def test_far_plants_become_impostor_cards(gl_ctx, tmp_path):
    """Beyond the impostor distance a plant is drawn as its two cards: the same place, the
    same colour, a similar silhouette."""
    import dataclasses

    def drawn(impostor_distance):
        orig = VegetationSystem.declare

        def declare(self, app):
            orig(self, app)
            self.settings = dataclasses.replace(self.settings, impostor_distance=impostor_distance)

        VegetationSystem.declare = declare
        try:
            return render(gl_ctx, tmp_path / f"i{impostor_distance}", [(1, 0.0, 0.0, -4.0)])
        finally:
            VegetationSystem.declare = orig

    mesh, card = drawn(0.0), drawn(5.0)
    m, c = mesh["albedo"][..., 3] > 0, card["albedo"][..., 3] > 0
    assert m.sum() > 20 and c.sum() > 20
    overlap = (m & c).sum() / (m | c).sum()
    assert overlap > 0.7, overlap
    assert abs(float(card["albedo"][c][:, 0].mean()) - float(mesh["albedo"][m][:, 0].mean())) < 20


def test_plant_gallery_renders(tmp_path):
    from game.plant_preview import render_gallery

    img = np.asarray(Image.open(render_gallery(tmp_path / "g.png", (180, 60))))
    sky = np.array([0.62, 0.74, 0.86]) * 255
    assert (np.abs(img[..., :3] - sky).max(axis=-1) > 30).mean() > 0.02  # plants were drawn
