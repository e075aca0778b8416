"""The fluid passes on known particle arrangements written straight into the particle buffer
(no solver): shape, normals, smoothing per filter, edges, occlusion, absorption, Fresnel."""

import numpy as np
import pytest

from tests.water_scenes import ball, look_at_camera, render, slab

pytestmark = pytest.mark.gl

FILTERS = ("gaussian", "narrow-range", "bilateral")
UNFILTERED = {"water.filter_radius": 0.0}


def interior(mask, k=3):
    """The mask shrunk by k texels (no texel near the blob's rim)."""
    inner = mask.copy()
    for d in range(1, k + 1):
        for s in ((d, 0), (-d, 0), (0, d), (0, -d)):
            inner &= np.roll(mask, s, (0, 1))
    return inner


def roughness(normal):
    """Mean length of the normals' discrete Laplacian inside the blob: 0 on a plane, small
    on a smooth sphere, large where single particles show as bumps."""
    mask, n = normal[..., 3] > 0, normal[..., :3]
    lap = (np.roll(n, 1, 1) + np.roll(n, -1, 1) + np.roll(n, 1, 0) + np.roll(n, -1, 0) - 4 * n)
    return float(np.linalg.norm(lap, axis=-1)[interior(mask)].mean())


@pytest.fixture(scope="module")
def balls(gl_ctx):
    """A ball of 3 m radius of particles 0.5 m apart, seen from 15 m, raw and per filter."""
    pts = ball((0.0, 0.0, 0.0), 3.0, 0.5)
    cam = lambda: look_at_camera((0.0, 0.0, 15.0), (0.0, 0.0, 0.0))  # noqa: E731
    out = {"raw": render(gl_ctx, pts, cam(), UNFILTERED)}
    for f in FILTERS:
        out[f] = render(gl_ctx, pts, cam(), {"water.filter": f})
    return out


@pytest.mark.parametrize("name", ("raw", *FILTERS))
def test_ball_is_a_round_blob_whose_centre_faces_the_camera(balls, name):
    normal = balls[name]["fluid_normal"]
    mask = normal[..., 3] > 0
    ys, xs = np.nonzero(mask)
    cy, cx = ys.mean(), xs.mean()
    assert abs(cx - 47.5) < 1.5 and abs(cy - 35.5) < 1.5, (cx, cy)  # centred on the view
    # round: the rim's distance from the centroid varies little, the area fills that circle
    rim = mask & ~interior(mask, 1)
    ry, rx = np.nonzero(rim)
    dist = np.hypot(ry - cy, rx - cx)
    assert dist.std() / dist.mean() < 0.06, (dist.mean(), dist.std())
    assert mask.sum() > 0.9 * np.pi * dist.mean() ** 2
    # the centre normal points back at the camera (+z in world space here)
    centre = normal[int(round(cy)) - 1:int(round(cy)) + 2, int(round(cx)) - 1:int(round(cx)) + 2]
    n = centre[..., :3].reshape(-1, 3).mean(0)
    assert n[2] / np.linalg.norm(n) > 0.98, n
    # the rim's normals turn sideways (a ball, not a disc)
    rim_z = float(np.abs(normal[rim][..., 2]).mean())
    print(name, "rim normal z", round(rim_z, 3))
    assert rim_z < 0.97


def test_every_filter_lowers_the_normals_roughness(balls):
    raw = roughness(balls["raw"]["fluid_normal"])
    values = {f: roughness(balls[f]["fluid_normal"]) for f in FILTERS}
    print("normal roughness raw", round(raw, 3), {k: round(v, 3) for k, v in values.items()})
    for f, v in values.items():
        assert v < 0.5 * raw, (f, v, raw)


def sheets_row(gl_ctx, settings):
    """Eye depth along the middle row: a near sheet over the left half of a far sheet 3 m
    behind it, seen head-on from 12 m."""
    g = np.arange(-4.0, 4.01, 0.4)
    x, y = (a.ravel() for a in np.meshgrid(g, g[5:-5]))
    near = np.stack([x, y, np.zeros_like(x)], -1)[x <= 0.0]
    far = np.stack([x, y, np.full_like(x, -3.0)], -1)
    pts = np.concatenate([near, far])
    out = render(gl_ctx, pts, look_at_camera((0.0, 0.0, 12.0), (0.0, 0.0, 0.0)), settings)
    return out["fluid_normal"][36, :, 3]


def test_two_sheets_keep_a_crisp_edge_with_narrow_range_and_bilateral(gl_ctx):
    raw = sheets_row(gl_ctx, UNFILTERED)
    near, far = raw[raw > 0].min(), raw[raw > 0].max()
    assert far - near > 2.5  # the arrangement really has the 3 m step
    bleed = {}
    for f in FILTERS:  # texels whose depth the filter moved by more than 10 % of the step
        smooth = sheets_row(gl_ctx, {"water.filter": f})
        both = (raw > 0) & (smooth > 0)
        bleed[f] = int((np.abs(smooth - raw)[both] > 0.1 * (far - near)).sum())
    print("edge bleed (texels moved > 10 % of the step)", bleed)
    assert bleed["gaussian"] >= 6
    assert bleed["narrow-range"] <= 3 and bleed["bilateral"] <= 2


def test_a_blob_behind_a_wall_is_invisible(gl_ctx):
    z, x = np.mgrid[0:41, 0:41].astype(np.float32) * 1.0 - 20.0
    wall_h = np.where((z > 3) & (z < 6), 30.0, -10.0).astype(np.float32)  # a wall at z 3..6
    wall = (wall_h, 1.0, (-20.0, -20.0))
    pts = ball((0.0, 0.0, 0.0), 2.0, 0.5)
    cam = lambda: look_at_camera((0.0, 0.0, 15.0), (0.0, 0.0, 0.0))  # noqa: E731
    hidden = render(gl_ctx, pts, cam(), wall=wall)
    control = render(gl_ctx, pts, cam(), {"water.enabled": False}, wall=wall)
    assert (hidden["fluid_normal"][..., 3] > 0).sum() == 0
    assert hidden["fluid_thickness"].max() == 0
    assert np.array_equal(hidden["ldr"], control["ldr"])
    # without the wall (lowered below the view) the same ball shows
    low = (np.full_like(wall_h, -10.0), 1.0, (-20.0, -20.0))
    seen = render(gl_ctx, pts, cam(), wall=low)
    assert (seen["fluid_normal"][..., 3] > 0).sum() > 200
    half = render(gl_ctx, pts, cam(), {"water.resolution": "half"}, wall=low)
    assert half["fluid_normal"].shape[:2] == (36, 48)
    assert np.abs(half["ldr"] - seen["ldr"]).mean() < 4.0  # the same blob at half resolution


def test_thickness_darkens_monotonically(gl_ctx):
    """Seen from above over sunlit ground: the deeper the water, the less of the bright bed
    comes through (Beer-Lambert), so the image darkens with the thickness."""
    ground = (np.full((33, 33), -9.0, np.float32), 1.0, (-16.0, -16.0))
    lum, thick = [], []
    for layers in (1, 2, 4, 8, 16):
        pts = slab((0.0, 0.0, 0.0), 3.0, 0.5, layers)  # layers go down, away from the camera
        out = render(gl_ctx, pts, look_at_camera((0.0, 14.0, 0.01), (0.0, 0.0, 0.0)),
                     {"water.filter": "bilateral"}, wall=ground, sun=0.5)
        lum.append(float(out["hdr"][30:42, 42:54, :3].mean()))
        thick.append(float(out["fluid_thickness"][30:42, 42:54, 0].mean()))
    print("thickness", [round(t, 2) for t in thick], "hdr luminance", [round(v, 3) for v in lum])
    assert all(a < b for a, b in zip(thick, thick[1:], strict=False))
    assert all(a > b for a, b in zip(lum, lum[1:], strict=False)), lum


def test_grazing_views_reflect_more_than_head_on(gl_ctx):
    pts = slab((0.0, 0.0, 0.0), 8.0, 0.5, 2)
    fresnel = {}
    for name, eye in (("head-on", (0.0, 20.0, 0.01)), ("grazing", (0.0, 4.0, 16.0))):
        out = render(gl_ctx, pts, look_at_camera(eye, (0.0, 0.0, 0.0)),
                     {"water.debug": "fresnel", "water.filter": "bilateral"})
        mask = out["fluid_normal"][..., 3] > 0
        fresnel[name] = float(np.median(out["hdr"][..., 0][mask]))
    print("median Fresnel reflectance", fresnel)
    assert fresnel["head-on"] < 0.05
    assert fresnel["grazing"] > 4 * fresnel["head-on"]
