"""Foveation: the log-polar map (numpy and Warp twins), the lens warp, the foveated G-buffer and
its ray counts, bad settings and the MAR model (CPU, 96 x 96 per eye). What the foveated image
does against the full-resolution reference is in test_foveated_image.py.

Conventions under test (DESIGN.md): r = exp(L (u / w) ** (1 / alpha)), theta = 2 pi v / h from the
gaze's +x axis towards +y (down); L = ln(largest gaze-to-corner distance); ratio = w h / (W H).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import warp as wp

from analytic_scenes import (
    eye_half,
    grey,
    make_scene,
    pixel_centres,
    point_light,
    quad,
    ray_plane,
    renderer,
)
from fovray import foveation as F
from fovray.errors import FovrayError
from fovray.render import Foveation

W = H = 96
DIAG = math.hypot(W, H)
FOVEA_PX = 0.05 * DIAG  # "within 5 % of the image diagonal of the gaze": 6.8 px here

wp.set_module_options({"enable_backward": False})


# ---------------------------------------------------------------------------------------------
# The map itself (numpy)
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [1.0, 2.0, 4.0])
@pytest.mark.parametrize("gaze", [(48.0, 48.0), (20.0, 70.5), (0.0, 0.0)])
def test_display_buffer_display_round_trip(alpha, gaze):
    rng = np.random.default_rng(1)
    w, h = F.buffer_size(W, H, 0.25)
    L = F.log_max_radius(W, H, gaze)
    x, y = rng.uniform(0, W, 2000), rng.uniform(0, H, 2000)
    keep = np.hypot(x - gaze[0], y - gaze[1]) > 1.0  # radii under a pixel clamp to u = 0 by design
    x, y = x[keep], y[keep]
    u, v = F.display_to_buffer(x, y, w, h, L, alpha, gaze)
    assert np.all((u >= 0) & (u <= w + 1e-9)) and np.all((v >= 0) & (v < h))
    x2, y2 = F.buffer_to_display(u, v, w, h, L, alpha, gaze)
    np.testing.assert_allclose(x2, x, atol=1e-9)
    np.testing.assert_allclose(y2, y, atol=1e-9)
    # and the other way round, over the whole buffer
    u, v = rng.uniform(0, w, 2000), rng.uniform(0, h, 2000)
    u2, v2 = F.display_to_buffer(*F.buffer_to_display(u, v, w, h, L, alpha, gaze), w, h, L, alpha, gaze)
    np.testing.assert_allclose(u2, u, atol=1e-9)
    np.testing.assert_allclose(np.mod(v2 - v + h / 2, h) - h / 2, 0.0, atol=1e-9)  # v is an angle


def test_buffer_covers_the_display_exactly():
    # the outer edge u = w reaches the farthest corner; ln r below 0 clamps to the centre
    for gaze in [(48.0, 48.0), (10.0, 80.0)]:
        L = F.log_max_radius(W, H, gaze)
        far = max(math.hypot(cx - gaze[0], cy - gaze[1]) for cx in (0, W) for cy in (0, H))
        assert L == pytest.approx(math.log(far))
        x, y = F.buffer_to_display(48.0, 0.0, 48, 48, L, 2.0, gaze)
        assert math.hypot(x - gaze[0], y - gaze[1]) == pytest.approx(far)
        u, _ = F.display_to_buffer(gaze[0] + 0.5, gaze[1], 48, 48, L, 2.0, gaze)
        assert u == 0.0


def test_alpha_one_is_the_classic_log_polar_map():
    w, h, gaze = 40, 36, (30.0, 50.0)
    L = F.log_max_radius(W, H, gaze)
    r = np.array([1.5, 3.0, 10.0, 40.0, 80.0])
    th = np.array([0.1, 1.0, 2.5, 4.0, 6.0])
    u, v = F.display_to_buffer(gaze[0] + r * np.cos(th), gaze[1] + r * np.sin(th), w, h, L, 1.0, gaze)
    np.testing.assert_allclose(u, w * np.log(r) / L, rtol=1e-12)
    np.testing.assert_allclose(v, h * th / (2 * np.pi), rtol=1e-12)
    # theta = 0 is the +x axis from the gaze, theta = pi/2 points down (+y)
    x, y = F.buffer_to_display(np.array([20.0, 20.0]), np.array([0.0, h / 4]), w, h, L, 1.0, gaze)
    rr = math.exp(L * 20.0 / w)
    np.testing.assert_allclose([x[0] - gaze[0], y[0] - gaze[1]], [rr, 0.0], atol=1e-9)
    np.testing.assert_allclose([x[1] - gaze[0], y[1] - gaze[1]], [0.0, rr], atol=1e-9)


def test_larger_alpha_puts_fewer_texels_in_the_fovea():
    w, h, gaze = 48, 48, (48.0, 48.0)
    L = F.log_max_radius(W, H, gaze)
    u = np.arange(w) + 0.5  # texel centres along one ray; every row (angle) is the same
    counts = []
    for alpha in (1.0, 2.0, 4.0, 8.0):
        x, y = F.buffer_to_display(u, 0.0, w, h, L, alpha, gaze)
        r = np.hypot(x - gaze[0], y - gaze[1])
        n = int(np.sum(r < FOVEA_PX)) * h
        # closed form: the columns with u < w (ln R / L) ** alpha
        assert n == h * int(np.ceil(w * (math.log(FOVEA_PX) / L) ** alpha - 0.5))
        counts.append(n)
        # the map still reaches the display's far corner and starts at the gaze
        assert r[-1] < math.exp(L) and r[0] >= 1.0
    assert counts[0] > counts[1] > counts[2] > counts[3], counts


# ---------------------------------------------------------------------------------------------
# numpy vs Warp twins
# ---------------------------------------------------------------------------------------------


@wp.kernel
def _twins_kernel(
    uv: wp.array(dtype=wp.vec2),
    xy: wp.array(dtype=wp.vec2),
    w: float,
    h: float,
    L: float,
    alpha: float,
    gaze: wp.vec2,
    lens: wp.vec3,  # norm, k1, k2 (lens centre at the 96 x 96 eye's centre)
    to_display: wp.array(dtype=wp.vec2),
    to_buffer: wp.array(dtype=wp.vec2),
    lens_src: wp.array(dtype=wp.vec2),
):
    i = wp.tid()
    b = uv[i]
    p = xy[i]
    to_display[i] = F.wp_annulus_to_display(b[0], b[1], w, h, L, 0.0, 1.0 / alpha, gaze)  # log r0 = 0: classic
    to_buffer[i] = F.wp_display_to_annulus(p[0], p[1], w, h, L, 0.0, alpha, gaze)
    lens_src[i] = F.wp_lens_source(p[0], p[1], 48.0, 48.0, lens[0], lens[1], lens[2])


@pytest.mark.parametrize("alpha,gaze,lens", [(1.0, (48.0, 48.0), "cardboard-v1"), (3.0, (12.5, 80.0), "dk1")])
def test_numpy_and_warp_twins_agree(alpha, gaze, lens):
    rng = np.random.default_rng(7)
    n, w, h = 4000, 45, 50
    L = F.log_max_radius(W, H, gaze)
    uv = np.stack([rng.uniform(0, w, n), rng.uniform(0, h, n)], axis=1).astype(np.float32)
    xy = np.stack([rng.uniform(0, W, n), rng.uniform(0, H, n)], axis=1)
    xy[:50] = np.array(gaze) + rng.uniform(-0.7, 0.7, (50, 2))  # under a pixel from the gaze: u = 0
    xy = xy.astype(np.float32)
    k1, k2 = F.lens_coefficients(lens)
    outs = [wp.zeros(n, dtype=wp.vec2, device="cpu") for _ in range(3)]
    wp.launch(_twins_kernel, dim=n, device="cpu",
              inputs=[wp.array(uv, dtype=wp.vec2, device="cpu"), wp.array(xy, dtype=wp.vec2, device="cpu"),
                      float(w), float(h), L, alpha, wp.vec2(*gaze), wp.vec3(48.0, k1, k2)],
              outputs=outs)
    to_display, to_buffer, lens_src = (o.numpy().astype(np.float64) for o in outs)
    uv, xy = uv.astype(np.float64), xy.astype(np.float64)
    # float32 against float64: radii up to ~70 px, so ~1e-4 px; the bounds leave 10x margin
    xd, yd = F.buffer_to_display(uv[:, 0], uv[:, 1], w, h, L, alpha, gaze)
    np.testing.assert_allclose(to_display, np.stack([xd, yd], 1), atol=1e-3)
    ub, vb = F.display_to_buffer(xy[:, 0], xy[:, 1], w, h, L, alpha, gaze)
    dv = np.mod(to_buffer[:, 1] - vb + h / 2, h) - h / 2  # angles next to the wrap may land either side
    np.testing.assert_allclose(to_buffer[:, 0], ub, atol=1e-3)
    np.testing.assert_allclose(dv, 0.0, atol=1e-3)
    assert np.all((to_buffer[:, 1] >= 0) & (to_buffer[:, 1] <= h))
    assert np.all(to_buffer[:50, 0] == 0.0) and np.all(ub[:50] == 0.0)
    xs, ys = F.lens_source(xy[:, 0], xy[:, 1], 48.0, 48.0, 48.0, k1, k2)
    np.testing.assert_allclose(lens_src, np.stack([xs, ys], 1), atol=1e-3)


# ---------------------------------------------------------------------------------------------
# Lens
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("lens", ["cardboard-v1", "dk1", (0.3, 0.05)])
def test_lens_mapping_and_inverse_agree(lens):
    k1, k2 = F.lens_coefficients(lens)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, W, 3000), rng.uniform(0, H, 3000)
    cx = cy = norm = 48.0
    xs, ys = F.lens_source(x, y, cx, cy, norm, k1, k2)
    # barrel: every panel pixel shows a point farther from the lens centre (or the centre itself)
    assert np.all(np.hypot(xs - cx, ys - cy) >= np.hypot(x - cx, y - cy) - 1e-12)
    xp, yp = F.lens_panel(xs, ys, cx, cy, norm, k1, k2)
    np.testing.assert_allclose(xp, x, atol=1e-9)
    np.testing.assert_allclose(yp, y, atol=1e-9)
    xs2, ys2 = F.lens_source(*F.lens_panel(x, y, cx, cy, norm, k1, k2), cx, cy, norm, k1, k2)
    np.testing.assert_allclose(xs2, x, atol=1e-9)
    np.testing.assert_allclose(ys2, y, atol=1e-9)
    # the centre is fixed; r_src = r (1 + k1 r^2 + k2 r^4) on the normalised radius
    assert F.lens_source(cx, cy, cx, cy, norm, k1, k2) == (cx, cy)
    xe, _ = F.lens_source(cx + 0.5 * norm, cy, cx, cy, norm, k1, k2)
    assert (xe - cx) / norm == pytest.approx(0.5 * (1 + k1 * 0.25 + k2 * 0.0625))


def lit_plane_scene():
    v, i, uv = quad((0, 0, -2.0), (20, 0, 0), (0, 20, 0))
    return make_scene([(v, i, uv, 0)], [grey()], [point_light((0, 0, 0), 4.0)])


@pytest.mark.parametrize("enabled", [True, False])
def test_lens_preset_blacks_out_the_corners(enabled):
    r = renderer(lit_plane_scene(), W, H, foveation=Foveation(enabled=enabled, lens="cardboard-v1", ratio=0.25,
                                                              alpha=2.0), ambient=0.3)
    img = r.render().image.astype(int)
    k1, k2 = F.lens_coefficients("cardboard-v1")
    x, y = pixel_centres(W, H)
    xs, ys = F.lens_source(x, y, W / 2, H / 2, W / 2, k1, k2)
    outside = (xs < 0) | (xs > W) | (ys < 0) | (ys > H)
    # about one pixel either side of the field's edge may go either way in float32
    edge = np.minimum.reduce([np.abs(xs), np.abs(xs - W), np.abs(ys), np.abs(ys - H)]) < 1.0
    for k in (0, 1):
        black = np.all(eye_half(img, k) == 0, axis=-1)
        for cy_, cx_ in ((0, 0), (0, W - 1), (H - 1, 0), (H - 1, W - 1)):
            assert black[cy_, cx_], f"eye {k} corner {(cx_, cy_)} is not black"
        assert not black[H // 2, W // 2]
        assert np.array_equal(black[~edge], outside[~edge])
        assert outside.sum() > 0.05 * W * H  # the corners are a real part of the panel


# ---------------------------------------------------------------------------------------------
# The foveated G-buffer and ray counts
# ---------------------------------------------------------------------------------------------

PLANE_POINT = np.array([0.1, -0.2, -2.5])
PLANE_NORMAL = np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0])


def tilted_plane_scene():
    ex = np.cross([0.0, 1.0, 0.0], PLANE_NORMAL)
    ex /= np.linalg.norm(ex)
    ey = np.cross(PLANE_NORMAL, ex)
    v, i, uv = quad(PLANE_POINT, 60 * ex, 60 * ey)
    return make_scene([(v, i, uv, 0)], [grey()], [point_light((0, 0.5, 0), 4.0)])


@pytest.mark.parametrize("gaze,alpha", [(None, 1.0), ((0.3, 0.65), 2.5)])
def test_logpolar_gbuffer_positions_are_hits_of_the_mapped_rays(gaze, alpha):
    r = renderer(tilted_plane_scene(), W, H, foveation=Foveation(ratio=0.25, alpha=alpha, inset=False))
    f = r.render(gaze=gaze)
    w, h = r.plan.cols, r.plan.rows
    pos, mat = f.lp_aov("position"), f.lp_aov("material")[..., 0]
    assert pos.shape == (h, 2 * w, 3) and mat.shape == (h, 2 * w)
    v, u = np.mgrid[0:h, 0:w] + 0.5
    for k, eye in enumerate(f.eyes):
        x, y = F.buffer_to_display(u, v, w, h, f.L[k], alpha, f.gaze_px[k])
        traced = eye_half(mat, k, w) != -2
        on_display = (x >= 0) & (x <= W) & (y >= 0) & (y <= H)
        assert np.all(traced[on_display]), "every texel that lands on the display must be traced"
        assert np.all(~on_display[~traced]), "a skipped texel must land off the display"
        d = eye.ray_direction(x, y)
        t = ray_plane(eye.position, d, PLANE_POINT, PLANE_NORMAL)
        want = eye.position + t[..., None] * d
        np.testing.assert_allclose(eye_half(pos, k, w)[traced], want[traced], atol=2e-4)
        np.testing.assert_allclose(eye_half(f.lp_aov("depth"), k, w)[..., 0][traced], t[traced], rtol=2e-5)
    # rays traced = texels not skipped
    assert f.rays["primary"] == int(np.sum(mat != -2))


def inset_pixels_traced(f, k, W=W, H=H):
    """Display pixels the inset of eye k traces: centres on the display within radius + margin."""
    x, y = pixel_centres(W, H)
    r_in = f.inset[k][0]
    return (np.hypot(x - f.gaze_px[k][0], y - f.gaze_px[k][1]) < r_in + F.INSET_MARGIN) if r_in > 0 else np.zeros_like(x, bool)


@pytest.mark.parametrize("gaze,alpha", [(None, 1.0), ((0.3, 0.65), 1.5)])
def test_inset_replaces_the_texels_denser_than_the_display(gaze, alpha):
    """With the inset, texels from column inset_c0 on are traced as before; those before it hold the
    hit of the ray through the centre of the display pixel their point falls in; rays = traced
    texels + inset pixels, fewer than without the inset."""
    buf = F.buffer_size(W, H, 0.25)  # the same buffer with and without the inset
    r = renderer(tilted_plane_scene(), W, H, foveation=Foveation(buffer=buf, alpha=alpha, map="classic"))
    f = r.render(gaze=gaze)
    w, h = r.plan.cols, r.plan.rows
    pos, mat = f.lp_aov("position"), f.lp_aov("material")[..., 0]
    v, u = np.mgrid[0:h, 0:w] + 0.5
    traced_texels = 0
    for k, eye in enumerate(f.eyes):
        r_in, c0 = f.inset[k]
        L = f.L[k]
        # the inset radius is where texels stop being at most one pixel apart both ways
        radial, angular = F.texel_spacing(np.arange(w) + 0.5, w, h, L, alpha)
        radii = np.exp(L * ((np.arange(w) + 0.5) / w) ** (1 / alpha))
        assert r_in > F.INSET_MIN_RADIUS and c0 > 0
        last = np.nonzero(radii <= r_in + 1e-9)[0][-1]
        assert max(radial[last], angular[last]) <= 1.0 < max(radial[last + 1], angular[last + 1])
        x, y = F.buffer_to_display(u, v, w, h, L, alpha, f.gaze_px[k])
        m = eye_half(mat, k, w)
        on = (x >= 0) & (x <= W) & (y >= 0) & (y <= H)
        outer, inner = on & (u >= c0), on & (u < c0)
        assert np.all(m[outer] != -2) and np.all(m[inner] != -2) and inner.sum() > 0.05 * w * h
        traced_texels += int(np.sum(m[u >= c0] != -2))
        d = eye.ray_direction(x, y)  # traced texels: the mapped rays
        t = ray_plane(eye.position, d, PLANE_POINT, PLANE_NORMAL)
        np.testing.assert_allclose(eye_half(pos, k, w)[outer], (eye.position + t[..., None] * d)[outer], atol=2e-4)
        d = eye.ray_direction(np.floor(x) + 0.5, np.floor(y) + 0.5)  # filled texels: their pixel's ray
        t = ray_plane(eye.position, d, PLANE_POINT, PLANE_NORMAL)
        np.testing.assert_allclose(eye_half(pos, k, w)[inner], (eye.position + t[..., None] * d)[inner], atol=2e-4)
    inset_rays = sum(int(inset_pixels_traced(f, k).sum()) for k in (0, 1))
    assert f.rays["primary"] == traced_texels + inset_rays
    # the next frame neither traces nor shades the texels under the inset, although their G-buffer
    # now holds hits (completed for lp_aov above): one shadow ray per traced hit, all lit here
    side = f.sidecar()["foveation"]["inset"]
    assert side["enabled"] and side["radius_px"] == [f.inset[0][0], f.inset[1][0]]
    primary = f.rays["primary"]
    again = r.render(gaze=gaze).rays
    assert again["primary"] == primary and again["shadow"] == primary
    r.set_foveation(Foveation(buffer=buf, alpha=alpha, inset=False))
    without = r.render(gaze=gaze).rays["primary"]
    print(f"alpha {alpha}: rays {primary} with the inset, {without} without")
    assert primary < (0.8 if alpha == 1.0 else 0.95) * without  # 96 px: more at headset sizes
    # where the inset would not save rays (alpha 4 here: the buffer's centre is sparse), there is none
    r.set_foveation(Foveation(buffer=buf, alpha=4.0, map="classic"))
    assert r.render(gaze=gaze).inset == [(0.0, 0)] * 2


@pytest.mark.parametrize("ratio", [0.25, 0.3, 0.5])
def test_primary_rays_equal_the_buffer_size(ratio):
    r = renderer(lit_plane_scene(), W, H, foveation=Foveation(buffer=F.buffer_size(W, H, ratio), alpha=2.0, inset=False))
    f = r.render()
    w, h = r.plan.cols, r.plan.rows
    assert abs(w - W * math.sqrt(ratio)) <= 0.5 and abs(h - H * math.sqrt(ratio)) <= 0.5
    assert abs(w * h - ratio * W * H) <= 0.5 * (w + h) + 0.25  # rounding w and h each by <= 1/2
    skipped = int(np.sum(f.lp_aov("material") == -2))
    # gaze at the centre: the buffer's disk just reaches the corners, so (nearly) everything is traced
    assert f.rays["primary"] == 2 * w * h - skipped <= 2 * w * h
    assert skipped < 0.2 * 2 * w * h
    # every hit faces the light at the eye: one shadow ray per traced texel
    assert f.rays["shadow"] == f.rays["primary"]
    side = f.sidecar()
    assert side["rays"] == f.rays
    assert side["foveation"]["buffer"] == [w, h]
    assert side["foveation"]["ratio"] == pytest.approx(w * h / (W * H))
    # gaze near a corner: most of the disk lies off the display and is not traced
    f = r.render(gaze=(0.05, 0.1))
    skipped = int(np.sum(f.lp_aov("material") == -2))
    assert skipped > 0.25 * 2 * w * h
    assert f.rays["primary"] == 2 * w * h - skipped
    # the reference traces exactly one ray per display pixel
    r.set_foveation(Foveation(enabled=False))
    assert r.render().rays["primary"] == 2 * W * H


# ---------------------------------------------------------------------------------------------
# Bad settings
# ---------------------------------------------------------------------------------------------


def one_line_naming(exc, token):
    msg = str(exc.value)
    assert "\n" not in msg and msg.strip() == msg and msg
    assert token in msg, (token, msg)


@pytest.mark.parametrize("ratio,token", [(0, "0"), (1.5, "1.5"), (float("nan"), "nan"), (-0.2, "-0.2"), ("0.5", "'0.5'")])
def test_bad_ratio(ratio, token):
    with pytest.raises(FovrayError) as e:
        Foveation(ratio=ratio).validate()
    one_line_naming(e, token)
    assert "ratio" in str(e.value)
    with pytest.raises(FovrayError):
        F.buffer_size(W, H, ratio)


@pytest.mark.parametrize("alpha,token", [(0.5, "0.5"), (0.0, "0.0"), (float("inf"), "inf"), (100.0, "100")])
def test_bad_alpha(alpha, token):
    with pytest.raises(FovrayError) as e:
        Foveation(alpha=alpha).validate()
    one_line_naming(e, token)
    assert "alpha" in str(e.value)


@pytest.mark.parametrize("lens,token", [("fisheye", "fisheye"), ((-0.1, 0.0), "-0.1"), ((0.2, float("nan")), "nan")])
def test_bad_lens(lens, token):
    with pytest.raises(FovrayError) as e:
        Foveation(lens=lens).validate()
    one_line_naming(e, token)


@pytest.mark.parametrize("gaze,token", [((1.5, 0.5), "1.5"), ((0.5, -0.1), "-0.1"), ((float("nan"), 0.5), "nan"),
                                        (((0.5, 0.5), (0.2, 2.0)), "2"), ((0.1, 0.2, 0.3), "0.3")])
def test_bad_gaze(gaze, token):
    r = renderer(lit_plane_scene(), 16, 16, foveation=Foveation(ratio=0.25, alpha=2.0))
    with pytest.raises(FovrayError) as e:
        r.render(gaze=gaze)
    one_line_naming(e, token)
    assert "gaze" in str(e.value)
    with pytest.raises(FovrayError) as e:
        F.check_gaze((20.0, 3.0), 16, 16)
    one_line_naming(e, "20")


def test_bad_settings_are_rejected_before_any_device_work():
    with pytest.raises(FovrayError) as e:
        renderer(lit_plane_scene(), 16, 16, foveation=Foveation(ratio=2.0))
    one_line_naming(e, "2.0")


@pytest.mark.parametrize("kw,token", [({"max_registers": 7}, "7"), ({"max_registers": 64.5}, "64.5"),
                                      ({"bvh_leaf": 0}, "0"), ({"block_dim": 100}, "100"),
                                      ({"path_max_registers": 300}, "path_max_registers 300")])
def test_bad_kernel_settings(kw, token):
    with pytest.raises(FovrayError) as e:
        renderer(lit_plane_scene(), 16, 16, **kw)
    one_line_naming(e, token)


# ---------------------------------------------------------------------------------------------
# Acuity (MAR)
# ---------------------------------------------------------------------------------------------

QUEST3 = (2064, 2208, 96.0)


def test_mar_fit_for_a_quest3_like_display():
    w, h, vfov = QUEST3
    fit = F.fit_alpha_to_acuity(w, h, vfov, 0.25, (w / 2, h / 2))
    assert fit.alpha > 1.0
    assert fit.min_ratio < 0.25
    # at the requested ratio, above the smallest one, the fitted map meets the model
    assert fit.violation <= 1.0
    # the fit's alpha really is the best of its neighbours at ratio 1
    best = F.sampling_violation(w, h, vfov, 1.0, fit.alpha, (w / 2, h / 2))
    assert best <= F.sampling_violation(w, h, vfov, 1.0, 1.0, (w / 2, h / 2))
    assert fit.min_ratio == pytest.approx(min(1.0, best**2))
    # MAR itself: omega(e) = 0.022 e + 1/48 degrees
    assert F.mar_deg(10.0) == pytest.approx(0.22 + 1 / 48)


def test_sampling_violation_decreases_as_ratio_grows():
    w, h, vfov = QUEST3
    g = (w / 2, h / 2)
    v = [F.sampling_violation(w, h, vfov, ratio, 3.0, g) for ratio in (0.02, 0.05, 0.1, 0.25, 0.5, 1.0)]
    assert all(a > b for a, b in zip(v, v[1:])), v
    # spacing scales as 1 / sqrt(ratio) where the MAR (not the pixel) bounds it
    assert v[0] / v[2] == pytest.approx(math.sqrt(0.1 / 0.02), rel=0.15)


def test_the_lens_panel_map_is_its_numpy_twin_and_inverts_the_source_map():
    import warp as wp

    from fovray.foveation import lens_panel, lens_source, wp_lens_panel

    @wp.kernel
    def panel(xs: wp.array(dtype=float), ys: wp.array(dtype=float), k1: float, k2: float, out: wp.array(dtype=wp.vec2)):
        i = wp.tid()
        out[i] = wp_lens_panel(xs[i], ys[i], 50.0, 40.0, 50.0, k1, k2)

    g = np.stack(np.meshgrid(np.linspace(-50, 150, 41), np.linspace(-60, 140, 37)), -1).reshape(-1, 2)
    for k1, k2 in ((0.22, 0.24), (0.441, 0.156), (2.0, 2.0)):
        out = wp.zeros(len(g), dtype=wp.vec2, device="cpu")
        wp.launch(panel, dim=len(g), device="cpu", inputs=[wp.array(g[:, 0].astype(np.float32), device="cpu"),
                                                            wp.array(g[:, 1].astype(np.float32), device="cpu"), k1, k2, out])
        px, py = lens_panel(g[:, 0], g[:, 1], 50.0, 40.0, 50.0, k1, k2)
        np.testing.assert_allclose(out.numpy(), np.stack([px, py], -1), atol=2e-3)
        sx, sy = lens_source(px, py, 50.0, 40.0, 50.0, k1, k2)  # and it is the source map's inverse
        np.testing.assert_allclose(np.stack([sx, sy], -1), g, atol=1e-6)
