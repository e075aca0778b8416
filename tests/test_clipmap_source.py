"""Height sources (mirrored repeat), splat textures (tileable) and frustum culling."""

from __future__ import annotations

import numpy as np
from pyglm import glm

from engine.terrain.clipmap import (
    ArrayHeightSource,
    FunctionHeightSource,
    boxes_visible,
    frustum_planes,
    mirror_index,
)
from engine.terrain.clipmap.splat import (
    LAYERS,
    MATERIAL_LAYERS,
    material_uniforms,
    periodic_noise,
    splat_packed,
    splat_textures,
)


def _hills(x, z):
    return 30 * np.sin(x / 9.0) + 10 * np.cos(z / 7.0) + 0.2 * x


def test_mirror_index_reflects_at_both_ends() -> None:
    idx, sign = mirror_index(np.arange(-3, 12), 5)
    assert idx.tolist() == [3, 2, 1, 0, 1, 2, 3, 4, 3, 2, 1, 0, 1, 2, 3]
    assert sign.tolist()[:4] == [-1, -1, -1, 1] and sign.tolist()[8] == -1


def test_array_source_repeats_mirrored_outside_the_world() -> None:
    size = 33
    z, x = np.mgrid[0:size, 0:size].astype(np.float32)
    src = ArrayHeightSource(_hills(x, z).astype(np.float32), spacing=2.0)
    h, n, m = src.sample(-10, 5, 60, 4, 1)
    # grid x = -k mirrors to +k, and the normal's x flips with it
    inner_h, inner_n, _ = src.sample(1, 5, 10, 4, 1)
    assert np.array_equal(h[:, 9::-1], inner_h)
    assert np.allclose(n[:, 9::-1, 0], -inner_n[..., 0]) and np.allclose(n[:, 9::-1, 1:],
                                                                          inner_n[..., 1:])
    # past the far edge (index 32) the world repeats backwards, so no seam in height
    assert h[0, 10 + 32] == src.height[5, 32] and h[0, 10 + 33] == src.height[5, 31]
    assert m.dtype == np.uint8 and m.shape == (4, 60)


def test_strided_samples_are_the_grid_points() -> None:
    z, x = np.mgrid[0:65, 0:65].astype(np.float32)
    src = ArrayHeightSource(_hills(x, z).astype(np.float32))
    h, _, _ = src.sample(8, 4, 5, 6, 4)
    assert np.array_equal(h, src.height[4:28:4, 8:28:4])


def test_function_source_agrees_with_array_source() -> None:
    size, spacing = 65, 1.5
    z, x = np.mgrid[0:size, 0:size] * spacing
    arr = ArrayHeightSource(_hills(x, z).astype(np.float32), spacing=spacing)
    fn = FunctionHeightSource(_hills, size, spacing=spacing)
    ha, na, _ = arr.sample(2, 3, 20, 20, 3)
    hf, nf, _ = fn.sample(2, 3, 20, 20, 3)
    assert np.allclose(ha, hf, atol=1e-4)
    assert np.abs(na - nf).max() < 0.05  # central differences of the grid vs of the function


def test_splat_textures_tile_and_are_seeded() -> None:
    albedo, normal = splat_textures(64, seed=3)
    assert albedo.shape == normal.shape == (len(LAYERS), 64, 64, 4)
    again, _ = splat_textures(64, seed=3)
    assert np.array_equal(albedo, again)
    noise = periodic_noise(np.random.default_rng(0), 64, (1.0, 1.0, 1.0))
    inner = np.abs(np.diff(noise, axis=1)).mean()
    seam = np.abs(noise[:, 0] - noise[:, -1]).mean()  # wrap-around neighbours
    assert seam < 2 * inner
    # the layers differ (grass is green, snow is bright)
    mean = albedo[..., :3].mean(axis=(1, 2))
    assert mean[LAYERS.index("grass")][1] > mean[LAYERS.index("grass")][0]
    assert mean[LAYERS.index("snow")].min() > 200



def test_packed_splat_texel_gives_each_materials_albedo_and_the_normal() -> None:
    """base + range * red of the packed texel is the tinted albedo texel (to rounding); gba
    is the normal map; the layer count is the shaders' constant."""
    from engine.layouts import CLIPMAP_SPLAT_LAYERS

    albedo, normal = splat_textures(64, seed=5)
    packed = splat_packed(64, seed=5)
    assert packed.shape == albedo.shape and len(LAYERS) == CLIPMAP_SPLAT_LAYERS
    assert np.array_equal(packed[..., 1:], normal[..., :3])
    table = material_uniforms()
    red = packed[..., 0:1] / 255.0
    for m, (layer, tint, *_) in enumerate(MATERIAL_LAYERS):
        colour = np.array(table["u_material_base"][m]) + np.array(table["u_material_range"][m]) * red[layer]
        assert np.abs(colour * 255 - albedo[layer, ..., :3] * np.array(tint)).max() < 1.5

def test_frustum_culls_boxes_behind_and_beside_the_camera() -> None:
    view = glm.lookAt(glm.vec3(0, 10, 0), glm.vec3(0, 10, -1), glm.vec3(0, 1, 0))
    proj = glm.perspective(np.radians(60), 16 / 9, 0.5, 1000.0)
    planes = frustum_planes(proj * view)
    lo = np.array([[-5, 0, -50], [-5, 0, 40], [500, 0, -60], [-20, -5, -2000], [-1, 0, -3]])
    hi = lo + np.array([10, 20, 10])
    assert boxes_visible(planes, lo.astype(float), hi.astype(float)).tolist() == \
        [True, False, False, False, True]


def test_view_adapter_serves_a_terrain_view_like_source() -> None:
    from types import SimpleNamespace

    from engine.terrain.clipmap import ViewHeightSource

    z, x = np.mgrid[0:33, 0:33].astype(np.float32)
    arr = ArrayHeightSource(_hills(x, z).astype(np.float32), spacing=2.0)

    class FakeView:  # the world store's TerrainView interface
        size, spacing = 33, 2.0

        def sample_region(self, x0, z0, w, h, step=1):
            hgt, nrm, mat = arr.sample(x0, z0, w, h, step)
            return SimpleNamespace(height=hgt, normal=nrm, material=mat)

    src = ViewHeightSource(FakeView())
    assert src.world_size == 33 and src.spacing == 2.0
    got, want = src.sample(3, 4, 5, 6, 2), arr.sample(3, 4, 5, 6, 2)
    assert all(np.array_equal(a, b) for a, b in zip(got, want, strict=True))


def test_view_adapter_over_the_real_world_store(tmp_path) -> None:
    from engine.terrain.clipmap import ViewHeightSource
    from engine.world import WorldStore, filled_block
    from engine.world.terrain_view import TerrainView

    bs, nb = 16, 4
    size = bs * nb
    z, x = np.mgrid[0:size, 0:size].astype(np.float32)
    arr = ArrayHeightSource(_hills(x, z).astype(np.float32))
    store = WorldStore.create(tmp_path / "w.terra", size=size, block_size=bs, codec="f32",
                              base_height=0.0)
    blocks = []
    for bz in range(nb):
        for bx in range(nb):
            b = filled_block(bx, bz, bs, 0.0)
            win = np.s_[bz * bs:(bz + 1) * bs, bx * bs:(bx + 1) * bs]
            b.height[:], b.normal[:], b.material[:] = arr.height[win], arr.normal[win], \
                arr.material[win]
            blocks.append(b)
    store.write_blocks(blocks)
    with TerrainView(store, k=9, prefetch=False, spacing=1.0) as view:
        view.update((size / 2, 10.0, size / 2))
        assert view.wait_ready()
        src = ViewHeightSource(view)
        assert src.world_size == size
        for window in ((0, 0, 64, 64, 1), (3, 5, 20, 9, 3)):
            got, want = src.sample(*window), arr.sample(*window)
            for a, b in zip(got, want, strict=True):
                assert np.allclose(a, b, atol=1e-3)  # the store packs normals
    store.close()
