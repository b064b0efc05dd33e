"""Renderer behaviour on analytic scenes (CPU, full-resolution Cartesian path, <= 96 x 96 per eye).

Every expectation is computed in closed form from the scene: ray-plane distances through
Eye.ray_direction, the shadow a box throws from a point light (its projected silhouette), the
stereo disparity f * IPD / z, bilinear texel lookups, Lambert's law with 1 / d^2 falloff.
"""

from __future__ import annotations

import numpy as np
import pytest

from analytic_scenes import (
    HEAD,
    bilinear_repeat,
    box,
    convex_hull,
    grey,
    make_scene,
    pixel_centres,
    point_light,
    quad,
    ray_plane,
    renderer,
    signed_distance_inside,
    srgb_encode,
)
from fovray.render import Foveation
from fovray.scene import CameraSpec, Light, Material

W = H = 64


def eye_half(a, eye, width=W):
    """The `eye` (0 left, 1 right) half of a side-by-side (H, 2W, ...) image."""
    return a[:, eye * width : (eye + 1) * width]


def rays_of(eye, width=W, height=H):
    x, y = pixel_centres(width, height)
    return eye.ray_direction(x, y)


# ---------------------------------------------------------------------------------------------
# Depth, positions, normals, misses
# ---------------------------------------------------------------------------------------------

# A tilted plane 3 m in front of the head, large enough to fill both eyes' views.
PLANE_POINT = np.array([0.2, -0.1, -3.0])
PLANE_NORMAL = np.array([0.0, 0.35, 1.0]) / np.linalg.norm([0.0, 0.35, 1.0])


def tilted_plane_scene():
    ex = 20.0 * np.array([1.0, 0.0, 0.0])
    ey = 20.0 * np.cross(PLANE_NORMAL, [1.0, 0.0, 0.0])
    v, i, uv = quad(PLANE_POINT, ex, ey)
    return make_scene([(v, i, uv, 0)], [grey()], [point_light((0, 1, 0), 4.0)])


@pytest.fixture(scope="module")
def plane_frame():
    r = renderer(tilted_plane_scene(), W, H)
    f = r.render()
    return r, f, {n: f.aov(n) for n in ("depth", "position", "normal", "material")}


def test_plane_depth_is_ray_plane_distance(plane_frame):
    r, f, aov = plane_frame
    assert aov["depth"].shape == (H, 2 * W, 1)
    for k, eye in enumerate(f.eyes):
        d = rays_of(eye)
        t = ray_plane(eye.position, d, PLANE_POINT, PLANE_NORMAL)
        got = eye_half(aov["depth"], k)[..., 0]
        assert np.all(np.isfinite(got))
        # float32 ray tracing at 3-4 m: a few 1e-6 relative
        np.testing.assert_allclose(got, t, rtol=2e-5)


def test_plane_positions_lie_on_the_rays(plane_frame):
    r, f, aov = plane_frame
    for k, eye in enumerate(f.eyes):
        d = rays_of(eye)
        t = ray_plane(eye.position, d, PLANE_POINT, PLANE_NORMAL)
        np.testing.assert_allclose(eye_half(aov["position"], k), eye.position + t[..., None] * d, atol=1e-4)


def test_depth_is_distance_from_eye_to_position(plane_frame):
    r, f, aov = plane_frame
    for k, eye in enumerate(f.eyes):
        p = eye_half(aov["position"], k)
        dist = np.linalg.norm(p - eye.position, axis=-1)
        np.testing.assert_allclose(eye_half(aov["depth"], k)[..., 0], dist, rtol=1e-5)


def test_eyes_are_ipd_apart_along_right(plane_frame):
    r, f, _ = plane_frame
    left, right = f.eyes
    np.testing.assert_allclose(right.position - left.position, r.ipd * left.right, atol=1e-12)
    np.testing.assert_allclose(0.5 * (left.position + right.position), HEAD.position, atol=1e-12)
    np.testing.assert_allclose(left.forward, [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(left.right, [1, 0, 0], atol=1e-12)


def test_normals_face_the_camera_front_back_and_flipped_vertex_normals():
    # Front-facing quad on the left, a back-facing (clockwise seen from the eye) triangle on the
    # right, and a quad whose vertex normals point away from the eye at the bottom.
    front = quad((-0.6, 0.3, -2.0), (0.4, 0, 0), (0, 0.4, 0))
    back_v = np.array([[0.2, 0.0, -2.5], [0.4, 0.8, -2.5], [1.0, 0.0, -2.5]])  # cross(...) = -Z: faces away
    assert np.cross(back_v[1] - back_v[0], back_v[2] - back_v[0])[2] < 0
    away = quad((0.0, -0.6, -2.2), (0.8, 0, 0), (0, 0.25, 0))
    parts = [front[:3] + (0,), (back_v, [[0, 1, 2]], np.zeros((3, 2)), 1), away[:3] + (2,)]
    normals = np.concatenate([np.tile([0, 0, 1.0], (4, 1)), np.tile([0, 0, 1.0], (3, 1)), np.tile([0, 0, -1.0], (4, 1))])
    scene = make_scene(parts, [grey("a"), grey("b"), grey("c")], [point_light((0, 0, 0), 1.0)], normals=normals)
    r = renderer(scene, W, H)
    f = r.render()
    n, mat = f.aov("normal"), f.aov("material")[..., 0]
    for k, eye in enumerate(f.eyes):
        d = rays_of(eye)
        nk, mk = eye_half(n, k), eye_half(mat, k)
        for m in (0, 1, 2):
            assert np.count_nonzero(mk == m) > 20, f"material {m} not visible in eye {k}"
        hit = mk >= 0
        cos = np.sum(nk * d, axis=-1)
        assert np.all(cos[hit] < 0), "a normal faces away from its ray"
        np.testing.assert_allclose(np.linalg.norm(nk[hit], axis=-1), 1.0, atol=1e-5)
        # all three surfaces lie in z = const planes: the ray-facing normal is +Z exactly
        np.testing.assert_allclose(nk[hit], np.broadcast_to([0, 0, 1.0], nk[hit].shape), atol=1e-5)


def test_misses_have_inf_depth_nan_position_and_match_the_geometry():
    # a 1 x 1 m quad 2 m ahead: the rest of the view misses
    c, half = np.array([0.1, -0.05, -2.0]), 0.5
    v, i, uv = quad(c, (half, 0, 0), (0, half, 0))
    r = renderer(make_scene([(v, i, uv, 0)], [grey()], [point_light((0, 0, 0), 1.0)]), W, H)
    f = r.render()
    depth, pos, mat = f.aov("depth")[..., 0], f.aov("position"), f.aov("material")[..., 0]
    for k, eye in enumerate(f.eyes):
        d = rays_of(eye)
        t = ray_plane(eye.position, d, c, (0, 0, 1))
        p = eye.position + t[..., None] * d
        # distance of the analytic hit inside the square's edges (negative outside), in metres
        inside = half - np.max(np.abs(p[..., :2] - c[:2]), axis=-1)
        px = 1.0 / eye.focal_px * 2.0  # about one pixel's footprint at 2 m
        sure_hit, sure_miss = inside > px, inside < -px
        assert sure_hit.sum() > 100 and sure_miss.sum() > 1000
        dk, pk, mk = eye_half(depth, k), eye_half(pos, k), eye_half(mat, k)
        assert np.all(np.isinf(dk[sure_miss])) and np.all(dk[sure_miss] > 0)
        assert np.all(np.isnan(pk[sure_miss]))
        assert np.all(mk[sure_miss] == -1)
        assert np.all(mk[sure_hit] == 0)
        np.testing.assert_allclose(dk[sure_hit], t[sure_hit], rtol=2e-5)
        # misses and hits agree across AOVs everywhere, not only away from the edge
        miss = mk < 0
        assert np.array_equal(np.isinf(dk), miss)
        assert np.array_equal(np.isnan(pk).all(axis=-1), miss)
    # misses show the background colour
    bg = np.round(srgb_encode(np.array(r.background)) * 255)
    assert np.all(np.abs(f.image[mat < 0].astype(int) - bg) <= 1)


# ---------------------------------------------------------------------------------------------
# Shading: Lambert with 1/d^2 and hard shadows
# ---------------------------------------------------------------------------------------------


def shadow_box_scene():
    """A box hangs between a point light and a floor (y = 0); the camera looks down at the floor."""
    light = np.array([0.3, 3.0, -2.6])
    lo, hi = np.array([-0.25, 1.0, -3.25]), np.array([0.25, 1.3, -2.75])
    floor = quad((0.0, 0.0, -3.0), (4.0, 0, 0), (0, 0, -4.0))  # cross(+X, -Z) = +Y: faces up
    bv, bi, buv = box(lo, hi)
    albedo, power = 0.7, 6.0
    cam = CameraSpec(position=(0.0, 2.2, 0.0), target=(0.0, 0.0, -3.0), up=(0.0, 1.0, 0.0), vfov_deg=50.0)
    scene = make_scene([(floor[0], floor[1], floor[2], 0), (bv, bi, buv, 1)],
                       [grey("floor", albedo), grey("box", 0.5)], [point_light(light, power)], camera=cam)
    return scene, light, (lo, hi), albedo, power


def test_box_shadow_falls_where_the_silhouette_projects():
    """A box hangs between a point light and the floor (y = 0); the camera looks down at the floor.

    The shadow is the convex hull of the box's corners projected from the light onto the floor.
    Every floor pixel's colour must equal albedo * (ambient + [lit] * I * cos / d^2) with lit
    decided by that hull alone, up to sRGB 8-bit rounding, except within a pixel of the outline.
    """
    scene, light, (lo, hi), albedo, power = shadow_box_scene()
    ambient = 0.05
    r = renderer(scene, W, H, ambient=ambient)
    f = r.render()
    lin = f.image.astype(np.int64)
    mat, pos = f.aov("material")[..., 0], f.aov("position")

    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    s = light[1] / (light[1] - corners[:, 1])
    shadow_xz = light[[0, 2]] + s[:, None] * (corners[:, [0, 2]] - light[[0, 2]])
    hull = convex_hull(shadow_xz)

    floor_px = mat == 0
    p = pos[floor_px].astype(np.float64)
    np.testing.assert_allclose(p[:, 1], 0.0, atol=1e-4)
    inside = signed_distance_inside(hull, p[:, 0], p[:, 2])
    footprint = 2.5 * np.linalg.norm(p - r.head.position, axis=1) / f.eyes[0].focal_px  # ~2 px on the floor
    in_shadow, lit = inside > footprint, inside < -footprint
    assert in_shadow.sum() > 40, "the shadow should cover a good number of pixels in both eyes"
    assert lit.sum() > 1000

    to_l = light - p
    d2 = np.sum(to_l**2, axis=1)
    cos = to_l[:, 1] / np.sqrt(d2)  # floor normal +Y
    expect_lit = albedo * (ambient + power * cos / d2)
    expect_dark = np.full(len(p), albedo * ambient)
    got = lin[floor_px]
    enc = lambda x: np.round(srgb_encode(x) * 255).astype(np.int64)[:, None]  # noqa: E731
    assert np.all(np.abs(got[in_shadow] - enc(expect_dark[in_shadow])) <= 1), "shadowed pixels must be ambient only"
    assert np.all(np.abs(got[lit] - enc(expect_lit[lit])) <= 1), "lit pixels must follow Lambert with 1/d^2"
    # the shadow is really dark next to its lit surroundings
    assert np.max(expect_dark) < 0.5 * np.min(expect_lit[lit])
    # each eye sees the shadow (the rig is symmetric about the box only roughly)
    cols = np.nonzero(floor_px)[1]
    assert np.any(in_shadow & (cols < W)) and np.any(in_shadow & (cols >= W))
    # one primary ray per pixel; one shadow ray per hit whose ray-facing normal faces the light
    assert f.rays["primary"] == 2 * W * H
    n = f.aov("normal")
    hit = mat >= 0
    faces_light = np.sum(n[hit] * (light - pos[hit]), axis=-1) > 0
    assert f.rays["shadow"] == int(faces_light.sum())
    print(f"shadowed px {in_shadow.sum()}, lit px {lit.sum()}, shadow rays {f.rays['shadow']}")


@pytest.mark.parametrize("fov", [Foveation(enabled=False), Foveation(ratio=0.25, alpha=1.0, blur=0.0)],
                         ids=["full", "logpolar-inset"])
def test_shading_fused_into_the_trace_launch_gives_the_same_frame(fov):
    """Renderer(fused=True) shades in the trace launch: the same G-buffer, colours, image and ray
    counts as the two passes, at full resolution and foveated (buffer + inset)."""
    scene = shadow_box_scene()[0]
    # (max_registers is a CUDA register cap: on the CPU it only picks another compiled variant)
    two, one = (renderer(scene, W, H, foveation=fov, fused=f, max_registers=64 if f else 80).render(gaze=(0.4, 0.55))
                for f in (False, True))
    assert one.rays == two.rays and one.rays["shadow"] > 0
    np.testing.assert_array_equal(one.image, two.image)
    for name in ("depth", "normal", "material"):
        np.testing.assert_array_equal(one.aov(name), two.aov(name))
    if fov.enabled:
        np.testing.assert_array_equal(one.lp_aov("color"), two.lp_aov("color"))
        assert one.inset[0][0] > 0, "the setting should have an inset"
    assert set(one.timings_ms) == set()  # not profiled
    assert "gbuffer+shade" in one.renderer.render(profile=True).timings_ms


def test_directional_light_lambert_and_no_falloff():
    # a plane facing +Z lit by a directional light at 60 degrees: every pixel has the same colour
    v, i, uv = quad((0, 0, -2.0), (10, 0, 0), (0, 10, 0))
    d = np.array([0.0, -np.sin(np.radians(60)), -np.cos(np.radians(60))])  # travels down and away
    scene = make_scene([(v, i, uv, 0)], [Material("m", (0.6, 0.4, 0.2, 1.0))],
                       [Light("directional", (1.0, 1.0, 1.0), direction=tuple(d))])
    r = renderer(scene, 32, 32, ambient=0.1)
    img = r.render().image
    expect = np.array([0.6, 0.4, 0.2]) * (0.1 + np.cos(np.radians(60)))
    assert np.all(np.abs(img.astype(int) - np.round(srgb_encode(expect) * 255)) <= 1)


# ---------------------------------------------------------------------------------------------
# Stereo
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ipd,z", [(0.063, 1.0), (0.063, 0.5), (0.2, 2.0)])
def test_disparity_is_focal_times_ipd_over_depth(ipd, z):
    """A small marker quad at depth z in front of a far wall: its horizontal position differs
    between the eyes by f * IPD / z pixels (parallel axes), the left eye seeing it further right."""
    Wd = Hd = 96
    size = 0.08 * z  # ~ the same size in pixels at every depth
    marker = quad((0.05 * z, 0.02 * z, -z), (size / 2, 0, 0), (0, size / 2, 0))
    wall = quad((0, 0, -20.0), (30, 0, 0), (0, 30, 0))
    scene = make_scene([(wall[0], wall[1], wall[2], 0), (marker[0], marker[1], marker[2], 1)],
                       [grey("wall"), Material("marker", (1, 0, 0, 1))], [point_light((0, 0, 0), 10.0)])
    r = renderer(scene, Wd, Hd, ipd=ipd)
    f = r.render()
    mat = f.aov("material")[..., 0]
    centres = []
    for k in (0, 1):
        ys, xs = np.nonzero(eye_half(mat, k, Wd) == 1)
        assert len(xs) > 20
        centres.append((xs.mean() + 0.5, ys.mean() + 0.5))
        # each eye sees the marker where its own pinhole projects the marker's centre
        px, py, _ = f.eyes[k].project(np.array([0.05 * z, 0.02 * z, -z]))
        assert abs(centres[-1][0] - px) < 0.5 and abs(centres[-1][1] - py) < 0.5
    disparity = centres[0][0] - centres[1][0]
    expected = f.eyes[0].focal_px * ipd / z
    assert disparity > 0
    print(f"disparity {disparity:.3f} px, f*IPD/z {expected:.3f} px")
    assert abs(disparity - expected) < 1.0, (disparity, expected)
    assert abs(centres[0][1] - centres[1][1]) < 0.25  # no vertical disparity
    # the far wall's disparity is f * IPD / 20: well under a pixel for the default IPD
    dl, dr = eye_half(f.aov("depth"), 0, Wd), eye_half(f.aov("depth"), 1, Wd)
    assert np.isfinite(dl).all() and np.isfinite(dr).all()


# ---------------------------------------------------------------------------------------------
# Textures
# ---------------------------------------------------------------------------------------------

TEX2 = np.array(
    [
        [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]],  # top row: red, green
        [[0.0, 0.0, 1.0, 1.0], [1.0, 1.0, 0.0, 1.0]],  # bottom row: blue, yellow
    ],
    np.float32,
)


@pytest.fixture(scope="module")
def textured_frame():
    # a 1 x 1 m quad 1.2 m ahead, upright: glTF uv (0, 0) at its top-left corner
    c = np.array([0.0, 0.0, -1.2])
    v, i, uv = quad(c, (0.5, 0, 0), (0, 0.5, 0))
    factor = (1.0, 0.5, 1.0, 1.0)
    scene = make_scene([(v, i, uv, 0)], [Material("tex", factor, texture=0)], [point_light((0, 0, 0), 1.0)],
                       textures=[TEX2])
    r = renderer(scene, 96, 96)
    f = r.render()
    return f, c, np.array(factor[:3]), f.aov("albedo"), f.aov("material")[..., 0]


def test_texture_quadrants_have_their_texel_colours(textured_frame):
    f, c, factor, albedo, mat = textured_frame
    expected = {(-0.25, 0.25): TEX2[0, 0], (0.25, 0.25): TEX2[0, 1], (-0.25, -0.25): TEX2[1, 0], (0.25, -0.25): TEX2[1, 1]}
    for k, eye in enumerate(f.eyes):
        for (dx, dy), texel in expected.items():
            x, y, _ = eye.project(c + (dx, dy, 0))
            got = eye_half(albedo, k, 96)[int(y), int(x)]
            # the nearest pixel centre is within 0.7 px of the texel centre: ~1.5 % of a texel's
            # width at this size, so the bilinear blend moves the colour by less than 0.03
            np.testing.assert_allclose(got, texel[:3] * factor, atol=0.03, err_msg=f"eye {k} quadrant {(dx, dy)}")


def test_texture_is_bilinear_at_every_pixel(textured_frame):
    f, c, factor, albedo, mat = textured_frame
    for k, eye in enumerate(f.eyes):
        d = rays_of(eye, 96, 96)
        t = ray_plane(eye.position, d, c, (0, 0, 1))
        p = eye.position + t[..., None] * d
        u, v = p[..., 0] - c[0] + 0.5, 0.5 - (p[..., 1] - c[1])  # glTF: v grows downwards
        inside = (u > 0.01) & (u < 0.99) & (v > 0.01) & (v < 0.99)
        mk = eye_half(mat, k, 96)
        assert np.all(mk[inside] == 0)
        want = bilinear_repeat(TEX2, u, v)[..., :3] * factor
        np.testing.assert_allclose(eye_half(albedo, k, 96)[inside], want[inside], atol=2e-3)


def test_aovs_follow_the_lens_warp_of_the_image():
    """With a barrel lens the display-layout AOVs line up with the image: black pixels are misses,
    and every other pixel's depth is the plane depth of the undistorted point it shows."""
    from fovray.foveation import LENS_PRESETS, lens_source

    r = renderer(tilted_plane_scene(), W, H, foveation=Foveation(enabled=False, lens="cardboard-v1"))
    f = r.render()
    depth, material = f.aov("depth")[..., 0], f.aov("material")[..., 0]
    black = (f.image == 0).all(axis=-1)
    assert black.any() and ((material < 0) == black).all()
    eye = f.eyes[0]
    k1, k2 = LENS_PRESETS["cardboard-v1"]
    y, x = np.mgrid[0:H, 0:W] + 0.5
    xs, ys = lens_source(x, y, W / 2, H / 2, W / 2, k1, k2)
    d = eye.ray_direction(np.floor(xs) + 0.5, np.floor(ys) + 0.5)  # the nearest rendered pixel's ray
    t = ((PLANE_POINT - eye.position) @ PLANE_NORMAL) / (d @ PLANE_NORMAL)
    inside = ~black[:, :W]
    np.testing.assert_allclose(depth[:, :W][inside], t[inside], rtol=1e-4)
