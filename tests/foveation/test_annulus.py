"""The annular log-polar map (issue 12): the map and its Warp twin, the r0 rule, continuity across
r0, the ray budget, the periphery's texel shape, and the reconstruction filters (CPU, small).

Map under test (DESIGN.md, l0 = ln r0): u = w ((ln r - l0) / (L - l0)) ** alpha; l0 = 0 is KFR's map.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import warp as wp

from analytic_scenes import CLIP, make_scene, pixel_centres, point_light, quad, grey, ray_plane, renderer, srgb_encode
from fovray import foveation as F
from fovray.errors import FovrayError
from fovray.render import Foveation, Renderer
from fovray.render.inverse import sample_bilinear, sample_filtered
from fovray.render.plan import FoveationPlan
from fovray.scene import default_scene

W, H = 96, 72

wp.set_module_options({"enable_backward": False})


def eye_half(a, eye, width=W):
    return a[:, eye * width : (eye + 1) * width]


# ---------------------------------------------------------------------------------------------
# The map (numpy) and its Warp twin
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [1.0, 1.5, 3.0])
@pytest.mark.parametrize("gaze", [(48.0, 36.0), (10.0, 60.5)])
def test_annular_map_round_trip_and_monotone(alpha, gaze):
    rng = np.random.default_rng(2)
    w, h, r0 = 30, 70, 7.5
    l0, L = math.log(r0), F.log_max_radius(W, H, gaze)
    x, y = rng.uniform(0, W, 3000), rng.uniform(0, H, 3000)
    rad = np.hypot(x - gaze[0], y - gaze[1])
    u, v = F.display_to_buffer(x, y, w, h, L, alpha, gaze, l0)
    assert np.all(u[rad <= r0] == 0.0), "inside r0 the annulus has no texels: u clamps to 0"
    out = rad > r0
    assert np.all((u[out] > 0) & (u[out] <= w + 1e-9)) and np.all((v >= 0) & (v < h))
    x2, y2 = F.buffer_to_display(u[out], v[out], w, h, L, alpha, gaze, l0)
    np.testing.assert_allclose(np.stack([x2, y2]), np.stack([x[out], y[out]]), atol=1e-9)
    uu, vv = rng.uniform(0, w, 2000), rng.uniform(0, h, 2000)
    u2, v2 = F.display_to_buffer(*F.buffer_to_display(uu, vv, w, h, L, alpha, gaze, l0), w, h, L, alpha, gaze, l0)
    np.testing.assert_allclose(u2, uu, atol=1e-9)
    np.testing.assert_allclose(np.mod(v2 - vv + h / 2, h) - h / 2, 0.0, atol=1e-9)
    # r strictly increasing in u, from r0 at u = 0 to the farthest corner at u = w
    us = np.linspace(0.0, w, 501)
    xr, yr = F.buffer_to_display(us, 0.0, w, h, L, alpha, gaze, l0)
    r = np.hypot(xr - gaze[0], yr - gaze[1])
    assert np.all(np.diff(r) > 0)
    assert r[0] == pytest.approx(r0) and r[-1] == pytest.approx(math.exp(L))
    # the closed form, and l0 = 0 is the classic map
    np.testing.assert_allclose(u[out], w * ((np.log(rad[out]) - l0) / (L - l0)) ** alpha, rtol=1e-12)
    uc, _ = F.display_to_buffer(x, y, w, h, L, alpha, gaze)
    np.testing.assert_array_equal(uc, F.display_to_buffer(x, y, w, h, L, alpha, gaze, 0.0)[0])


@wp.kernel
def _annulus_twins(uv: wp.array(dtype=wp.vec2), xy: wp.array(dtype=wp.vec2), w: float, h: float, L: float,
                   l0: float, alpha: float, gaze: wp.vec2, to_display: wp.array(dtype=wp.vec2),
                   to_buffer: wp.array(dtype=wp.vec2), spacing: wp.array(dtype=wp.vec2)):
    i = wp.tid()
    to_display[i] = F.wp_annulus_to_display(uv[i][0], uv[i][1], w, h, L, l0, 1.0 / alpha, gaze)
    to_buffer[i] = F.wp_display_to_annulus(xy[i][0], xy[i][1], w, h, L, l0, alpha, gaze)
    spacing[i] = F.wp_annulus_spacing(uv[i][0], w, h, L, l0, 1.0 / alpha)


@pytest.mark.parametrize("alpha,gaze,r0", [(1.0, (48.0, 36.0), 9.0), (2.5, (12.5, 60.0), 4.0), (1.5, (40.0, 30.0), 1.0)])
def test_annular_numpy_and_warp_twins_agree(alpha, gaze, r0):
    rng = np.random.default_rng(5)
    n, w, h = 3000, 25, 64
    L, l0 = F.log_max_radius(W, H, gaze), math.log(r0)
    uv = np.stack([rng.uniform(0.05, w, n), rng.uniform(0, h, n)], 1).astype(np.float32)
    xy = np.stack([rng.uniform(0, W, n), rng.uniform(0, H, n)], 1).astype(np.float32)
    outs = [wp.zeros(n, dtype=wp.vec2, device="cpu") for _ in range(3)]
    wp.launch(_annulus_twins, dim=n, device="cpu",
              inputs=[wp.array(uv, dtype=wp.vec2, device="cpu"), wp.array(xy, dtype=wp.vec2, device="cpu"),
                      float(w), float(h), L, l0, alpha, wp.vec2(*gaze)], outputs=outs)
    to_display, to_buffer, spacing = (o.numpy().astype(np.float64) for o in outs)
    uv, xy = uv.astype(np.float64), xy.astype(np.float64)
    np.testing.assert_allclose(to_display, np.stack(F.buffer_to_display(uv[:, 0], uv[:, 1], w, h, L, alpha, gaze, l0), 1),
                               atol=1e-3)
    ub, vb = F.display_to_buffer(xy[:, 0], xy[:, 1], w, h, L, alpha, gaze, l0)
    np.testing.assert_allclose(to_buffer[:, 0], ub, atol=1e-3)
    np.testing.assert_allclose(np.mod(to_buffer[:, 1] - vb + h / 2, h) - h / 2, 0.0, atol=1e-3)
    np.testing.assert_allclose(spacing, np.stack(F.texel_spacing(uv[:, 0], w, h, L, alpha, l0), 1), rtol=1e-3)


# ---------------------------------------------------------------------------------------------
# r0: the innermost column as dense as the display
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("w,h,alpha", [(18, 64, 1.0), (252, 956, 1.0), (120, 300, 1.5), (60, 40, 1.0)])
def test_r0_makes_the_innermost_column_one_pixel_apart(w, h, alpha):
    L = math.log(800.0)
    r0 = F.annulus_radius(w, h, L, alpha)
    assert r0 > F.INSET_MIN_RADIUS
    spacing = max(F.texel_spacing(0.5, w, h, L, alpha, math.log(r0)))
    assert spacing == pytest.approx(1.0, abs=1e-6)
    assert max(F.texel_spacing(0.5, w, h, L, alpha, math.log(r0 * 1.01))) > 1.0  # the largest such r0
    if alpha == 1.0 and h / w == pytest.approx(F.isotropic_aspect(L, math.log(r0), 1.0), rel=0.05):
        # a conformal buffer: radial and angular spacing are equal, r0 ~ h / (2 pi)
        assert r0 == pytest.approx(h / (2 * math.pi) / (1 + 0.5 / w * (L - math.log(r0))), rel=0.03)


def test_no_annulus_when_even_the_smallest_is_too_coarse():
    assert F.annulus_radius(4, 6, math.log(800.0), 1.0) == 0.0
    plan = FoveationPlan.make(Foveation(buffer=(4, 6)), 96, 72, 60.0)
    assert not plan.annular and plan.inset_side == 0 and plan.layout_for(math.log(60.0)) == (0.0, 0.0, 0)


# ---------------------------------------------------------------------------------------------
# Continuity across r0 (the default frame)
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def living():
    scene = default_scene()
    r = Renderer(scene, width=W, height=H, device="cpu", notice=None, foveation=Foveation(enabled=False), display=CLIP)
    full = r.render(gaze=(0.45, 0.55)).image.astype(float)
    r.set_foveation(Foveation())
    return r, full


def test_no_seam_between_the_inset_and_the_annulus(living):
    r, full = living
    with r.settings(foveation=Foveation(inset=False)):
        kfr_img = r.render(gaze=(0.45, 0.55)).image.astype(float)
    f = r.render(gaze=(0.45, 0.55))
    img = f.image.astype(float)
    side = f.sidecar()["foveation"]["inset"]
    x, y = pixel_centres(W, H)
    for k in (0, 1):
        r0, r_in = side["r0_px"][k], f.inset[k][0]
        assert r0 > F.INSET_MIN_RADIUS and r_in == pytest.approx(r0 + F.OVERLAP_PX)
        rad = np.hypot(x - f.gaze_px[k][0], y - f.gaze_px[k][1])
        a, b = eye_half(img, k), eye_half(full, k)
        err = lambda lo, hi: float(np.abs(a - b)[(rad >= lo) & (rad < hi)].mean())  # noqa: E731
        assert err(0.0, r0) == 0.0  # inside r0: the inset, the full-resolution frame itself
        kfr = eye_half(kfr_img, k)
        err_kfr = lambda lo, hi: float(np.abs(kfr - b)[(rad >= lo) & (rad < hi)].mean())  # noqa: E731
        band, after = err(r0, r_in), err(r_in, r_in + 2)
        print(f"eye {k}: r0 {r0:.1f} px; mean error in the band {band:.2f} (KFR map {err_kfr(r0, r_in):.2f}), "
              f"after it {after:.2f} (KFR {err_kfr(r_in, r_in + 2):.2f}) levels")
        # the band moves from the inset's error (0) to the buffer's: no worse there than KFR's map
        # (the error at these radii is the scene's: an edge crosses them)
        assert band <= err_kfr(r0, r_in) + 2.0 and after <= err_kfr(r_in, r_in + 2) + 2.0
        # a seam would be a step in the image across the band's edges that the reference does not have
        for edge in (r0, r_in):
            inner, outer = (rad >= edge - 1.5) & (rad < edge), (rad >= edge) & (rad < edge + 1.5)
            step = abs(a[inner].mean() - a[outer].mean()) - abs(b[inner].mean() - b[outer].mean())
            assert step < 4.0, (edge, step)
        # the numpy map at r0: u = 0 there, and u = 0 maps back to r0
        L, l0 = f.L[k], math.log(r0)
        g = f.gaze_px[k]
        u, _ = F.display_to_buffer(g[0] + r0, g[1], r.plan.cols, r.plan.rows, L, r.plan.alpha, g, l0)
        assert u == pytest.approx(0.0, abs=1e-9)
        xb, yb = F.buffer_to_display(0.0, 0.0, r.plan.cols, r.plan.rows, L, r.plan.alpha, g, l0)
        assert math.hypot(xb - g[0], yb - g[1]) == pytest.approx(r0)


def test_lp_aov_of_the_annulus_holds_the_mapped_rays_hits():
    """The log-polar buffer of the annular map is as traced: column 0 starts at r0, no texel lies
    under the inset, nothing is filled (no fill pass)."""
    p0, n = np.array([0.1, -0.2, -2.5]), np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0])
    ex = np.cross([0.0, 1.0, 0.0], n)
    ex /= np.linalg.norm(ex)
    v, i, uv = quad(p0, 60 * ex, 60 * np.cross(n, ex))
    r = renderer(make_scene([(v, i, uv, 0)], [grey()], [point_light((0, 0.5, 0), 4.0)]), W, H,
                 foveation=Foveation(alpha=1.0))
    f = r.render(gaze=(0.4, 0.6))
    assert "fill" not in r.pass_names and r.plan.annular and r.plan.fill_cols == 0
    w, h = r.plan.cols, r.plan.rows
    pos, mat = f.lp_aov("position"), f.lp_aov("material")[..., 0]
    vv, uu = np.mgrid[0:h, 0:w] + 0.5
    for k, eye in enumerate(f.eyes):
        l0 = math.log(f.sidecar()["foveation"]["inset"]["r0_px"][k])
        x, y = F.buffer_to_display(uu, vv, w, h, f.L[k], 1.0, f.gaze_px[k], l0)
        on = (x >= 0) & (x <= W) & (y >= 0) & (y <= H)
        traced = eye_half(mat, k, w) != -2
        assert np.all(traced[on]) and np.all(traced[:, 0])  # column 0 at r0 is on the display
        d = eye.ray_direction(x, y)
        t = ray_plane(eye.position, d, p0, n)
        np.testing.assert_allclose(eye_half(pos, k, w)[traced], (eye.position + t[..., None] * d)[traced], atol=2e-4)


# ---------------------------------------------------------------------------------------------
# The ray budget and the texel shape
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fov", [Foveation(ratio=0.25, alpha=1.0), Foveation(ratio=0.1, alpha=1.0),
                                 Foveation(ratio=0.4, alpha=1.0, shape="display"),
                                 Foveation(ratio=0.25, alpha=2.0, inset=False),
                                 Foveation(ratio=0.3, alpha=1.0, map="classic")])
def test_rays_traced_equal_the_budget(living, fov):
    r, _ = living
    with r.settings(foveation=fov):
        f = r.render(gaze=(0.5, 0.5))
        w, h = r.plan.cols, r.plan.rows
        budget = 2 * fov.ratio * W * H
        print(f"{fov.ratio} {fov.shape} {fov.map} inset {fov.inset}: buffer {w} x {h}, rays {f.rays['primary']} "
              f"for a budget of {budget:.0f}")
        assert abs(f.rays["primary"] - budget) <= 2 * w  # within a row (of each eye)
        assert abs(f.rays["primary"] - 2 * r.plan.planned_rays) <= 8  # the planner counts what the kernels do
        side = f.sidecar()["foveation"]
        assert side["budget"] == fov.ratio and side["requested_ratio"] == fov.ratio
        assert side["rays_per_display_pixel"] == pytest.approx(f.rays["primary"] / (2 * W * H))
        # any other gaze traces fewer: the inset is cut by the display's edge, more texels fall off it
        assert r.render(gaze=(0.1, 0.2)).rays["primary"] < f.rays["primary"]


def test_an_explicit_buffer_is_kept_and_reported():
    plan = FoveationPlan.make(Foveation(buffer=(40, 50), alpha=1.0), W, H, 60.0)
    assert (plan.cols, plan.rows, plan.budget) == (40, 50, None)


QUEST3_HALF = (1032, 1104, 96.0)


@pytest.mark.parametrize("alpha", [1.0, 1.5])
def test_the_shaped_buffer_has_square_texels_over_the_periphery(alpha):
    Wq, Hq, vfov = QUEST3_HALF
    L = F.log_max_radius(Wq, Hq, (Wq / 2, Hq / 2))
    iso = FoveationPlan.make(Foveation(ratio=0.25, alpha=alpha), Wq, Hq, vfov)
    disp = FoveationPlan.make(Foveation(ratio=0.25, alpha=alpha, shape="display"), Wq, Hq, vfov)
    aspects = {}
    for name, p in (("isotropic", iso), ("display", disp)):
        l0 = p.log_r0_for(L)
        u = np.arange(p.cols) + 0.5
        r = np.exp(l0 + (L - l0) * (u / p.cols) ** (1 / alpha))
        periphery = r > Hq / 2 * math.tan(math.radians(20)) / math.tan(math.radians(vfov / 2))  # beyond 20 deg
        aspects[name] = F.texel_aspect(u, p.cols, p.rows, L, alpha, l0)[periphery]
        print(f"alpha {alpha} {name}: {p.cols} x {p.rows}, r0 {math.exp(l0):.0f} px, texel aspect beyond 20 deg "
              f"{aspects[name].min():.2f}..{aspects[name].max():.2f}")
    iso, disp = np.abs(np.log(aspects["isotropic"])), np.abs(np.log(aspects["display"]))
    assert np.all(aspects["display"] > 1.8)  # KFR's shape: periphery texels about twice as long in angle
    assert iso.max() < 0.6 * disp.min()  # alpha 1.5: 1.10..1.40 against 1.91..2.47
    if alpha == 1.0:  # conformal: square everywhere (otherwise the aspect drifts with s^(1 - 1/alpha))
        assert iso.max() < math.log(1.05)


def test_the_mar_fit_keeps_the_annulus_and_meets_the_model_on_a_headset():
    Wq, Hq, vfov = QUEST3_HALF
    p = FoveationPlan.make(Foveation(ratio=0.25), Wq, Hq, vfov)
    assert p.annular and p.mar_fit is not None and p.mar_fit.violation <= 1.0
    assert p.alpha == 1.0  # alpha > 1 would stretch the columns at r0 (and shrink it)
    small = FoveationPlan.make(Foveation(ratio=0.25), W, H, 60.0)  # far from meeting it: still annular
    assert small.annular


@pytest.mark.parametrize("kw,token", [({"map": "polar"}, "polar"), ({"shape": "square"}, "square"),
                                      ({"filter": "lanczos"}, "lanczos"), ({"filter": None}, "None")])
def test_bad_map_shape_or_filter(kw, token):
    with pytest.raises(FovrayError) as e:
        Foveation(**kw).validate()
    msg = str(e.value)
    assert "\n" not in msg and token in msg and "allowed" in msg


# ---------------------------------------------------------------------------------------------
# Reconstruction filters
# ---------------------------------------------------------------------------------------------


@wp.kernel
def _sample(src: wp.array2d(dtype=wp.vec3), pts: wp.array(dtype=wp.vec2), kind: int, cols: int, rows: int,
            out: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    p = pts[i]
    if kind < 0:
        out[i] = sample_bilinear(src, 1, cols, rows, p[0], p[1], 1)
    else:
        out[i] = sample_filtered(src, 1, cols, rows, p[0], p[1], kind)


def warp_sample(img, pts, kind):
    """Sample eye 1 of a two-eye buffer [zeros | img] with the inverse pass's own functions."""
    rows, cols = img.shape[:2]
    both = np.concatenate([np.zeros_like(img), img], axis=1).astype(np.float32)
    out = wp.zeros(len(pts), dtype=wp.vec3, device="cpu")
    wp.launch(_sample, dim=len(pts), device="cpu",
              inputs=[wp.array(both, dtype=wp.vec3, device="cpu"), wp.array(pts.astype(np.float32), dtype=wp.vec2,
                                                                             device="cpu"), kind, cols, rows, out])
    return out.numpy().astype(np.float64)


@pytest.mark.parametrize("kind", [F.FILTER_BILINEAR, F.FILTER_CATMULL_ROM, F.FILTER_GAUSSIAN])
def test_filters_reproduce_constants_and_ramps_and_wrap_in_angle(kind):
    rng = np.random.default_rng(11)
    rows, cols = 16, 20
    f = rng.uniform(0, 1, 500)
    wts = F.filter_weights(kind, f)
    np.testing.assert_allclose(wts.sum(-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(wts @ F.TAP_OFFSETS, f, atol=1e-12)  # first moment: linear precision
    # interior points (4 x 4 taps inside the columns), any row (they wrap)
    pts = np.stack([rng.uniform(1.0, cols - 3.0, 400), rng.uniform(-0.5, rows - 0.5, 400)], 1)
    const = np.full((rows, cols, 3), 0.37)
    ramp = np.broadcast_to((0.1 + 0.04 * np.arange(cols))[None, :, None] * np.array([1.0, 0.5, 2.0]), (rows, cols, 3))
    for img, want in ((const, np.full((400, 3), 0.37)),
                      (ramp, (0.1 + 0.04 * pts[:, :1]) * np.array([1.0, 0.5, 2.0]))):
        np.testing.assert_allclose(F.sample_filtered(img, pts[:, 0], pts[:, 1], kind), want, atol=1e-12)
        np.testing.assert_allclose(warp_sample(img, pts, kind), want, atol=2e-6)
    # theta = 0: a row pattern periodic in v; between the last and the first row (ty in (-1, 0)) the
    # filter blends across the wrap, and the Warp twin agrees with the numpy reference everywhere
    vpat = np.cos(2 * np.pi * (np.arange(rows)) / rows)
    img = np.broadcast_to(vpat[:, None, None], (rows, cols, 3)) + 0.0 * ramp
    near_wrap = np.stack([rng.uniform(0, cols - 1, 200), rng.uniform(-0.5, 0.0, 200)], 1)
    got = F.sample_filtered(img, near_wrap[:, 0], near_wrap[:, 1], kind)[:, 0]
    shifted = F.sample_filtered(np.roll(img, rows // 2, axis=0), near_wrap[:, 0], near_wrap[:, 1] + rows // 2, kind)[:, 0]
    np.testing.assert_allclose(got, shifted, atol=1e-12)  # the same as away from the wrap
    assert np.all(got > 0.9)  # cos near 0 on both sides: the last and first rows, not a clamped edge
    noise = rng.uniform(0, 1, (rows, cols, 3))
    everywhere = np.stack([rng.uniform(-1, cols + 1, 500), rng.uniform(-0.5, rows - 0.5, 500)], 1)
    want = F.sample_filtered(noise, everywhere[:, 0], everywhere[:, 1], kind)
    np.testing.assert_allclose(warp_sample(noise, everywhere, kind), np.maximum(want, 0.0), atol=2e-5)
    if kind == F.FILTER_BILINEAR:  # the inverse pass's bilinear tap is the same filter
        np.testing.assert_allclose(warp_sample(noise, everywhere, -1), want, atol=2e-5)


@pytest.mark.parametrize("filt", ["bilinear", "catmull-rom", "gaussian"])
def test_inverse_pass_reconstructs_with_the_chosen_filter(living, filt):
    """Outside the inset the display is the numpy filter applied to the traced (blurred) buffer."""
    r, _ = living
    with r.settings(foveation=Foveation(alpha=1.0, filter=filt)):
        f = r.render(gaze=(0.4, 0.55))
        p = r.plan
        col = f.lp_aov("color").astype(np.float64)
        side = f.sidecar()["foveation"]
        assert side["filter"] == filt and side["map"] == "annular"
        x, y = pixel_centres(W, H)
        for k in (0, 1):
            g = f.gaze_px[k]
            l0 = math.log(side["inset"]["r0_px"][k])
            u, v = F.display_to_buffer(x, y, p.cols, p.rows, f.L[k], p.alpha, g, l0)
            want = F.sample_filtered(eye_half(col, k, p.cols), u - 0.5, v - 0.5, F.filter_id(filt))
            want8 = np.round(srgb_encode(np.maximum(want, 0.0)) * 255)
            outside = np.hypot(x - g[0], y - g[1]) >= f.inset[k][0]
            diff = np.abs(eye_half(f.image, k).astype(int) - want8)[outside]
            assert diff.max() <= 1, diff.max()  # float32 vs float64 rounding only


@pytest.mark.parametrize("filt", ["bilinear", "catmull-rom", "gaussian"])
def test_every_tap_of_the_filter_is_a_traced_texel(filt):
    """Texels off the display are not traced; those a filter's taps reach from a display pixel are
    (two texel spacings for bilinear, three for the 4 x 4 filters), so no background leaks in.
    (With two spacings for Catmull-Rom, 104 taps at 192 x 144 landed on untraced texels.)"""
    W, H = 192, 144
    r = Renderer(default_scene(), width=W, height=H, device="cpu", notice=None, display=CLIP)
    x, y = pixel_centres(W, H)
    offsets = range(0, 2) if filt == "bilinear" else range(-1, 3)
    with r.settings(foveation=Foveation(alpha=1.0, filter=filt, ratio=0.15)):
        for gaze in ((0.5, 0.5), (0.05, 0.1), (0.9, 0.95)):
            f = r.render(gaze=gaze)
            p = r.plan
            mat = f.lp_aov("material")[..., 0]
            if gaze != (0.5, 0.5):
                assert np.any(mat == -2)  # some texels are skipped: the check has something to find
            for k in (0, 1):
                g = f.gaze_px[k]
                l0 = math.log(f.sidecar()["foveation"]["inset"]["r0_px"][k])
                u, v = F.display_to_buffer(x, y, p.cols, p.rows, f.L[k], p.alpha, g, l0)
                outside = np.hypot(x - g[0], y - g[1]) >= f.inset[k][0]
                x0, y0 = np.floor(np.clip(u - 0.5, 0, p.cols - 1)).astype(int), np.floor(v - 0.5).astype(int)
                m = mat[:, k * p.cols : (k + 1) * p.cols]
                for oy in offsets:
                    for ox in offsets:
                        tap = m[(y0 + oy) % p.rows, np.clip(x0 + ox, 0, p.cols - 1)]
                        assert not np.any((tap == -2) & outside), (gaze, k, ox, oy)


def test_the_innermost_columns_scalar_spacing_is_texel_spacings():
    """annulus_radius's root search asks innermost_spacing (scalar floats, for a moving gaze's host
    time) what texel_spacing (the numpy twin) says of column u = 0.5."""
    from fovray.foveation.inset import innermost_spacing
    from fovray.foveation.logpolar import texel_spacing

    rng = np.random.default_rng(7)
    for _ in range(500):
        w, h = int(rng.integers(8, 4000)), int(rng.integers(8, 8000))
        L, alpha = float(rng.uniform(2.0, 9.0)), float(rng.uniform(1.0, 4.0))
        l0 = float(rng.uniform(0.0, L - 0.5))
        want = float(max(texel_spacing(0.5, w, h, L, alpha, l0)))
        assert innermost_spacing(w, h, L, alpha, l0) == pytest.approx(want, rel=1e-12)
