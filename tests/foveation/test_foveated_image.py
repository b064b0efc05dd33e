"""What a foveated frame does against the full-resolution reference (CPU, 96 x 96 per eye): the
fovea matches it and the periphery does not, the inverse pass is a wrapping bilinear lookup of the
log-polar buffer, the inset is the full-resolution render pixel for pixel, no seam along the
angular wrap; and the sharp region follows the gaze (off centre, per eye, a fixation point).

The map's own tests (numpy and Warp twins, lens, MAR) are in test_foveation.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic_scenes import (checker_texture, eye_half, make_scene, pixel_centres, point_light, psnr, quad, renderer,
                             srgb_encode)
from fovray import foveation as F
from fovray.errors import FovrayError
from fovray.render import Foveation
from fovray.scene import Material

W = H = 96
DIAG = math.hypot(W, H)
FOVEA_PX = 0.05 * DIAG  # "within 5 % of the image diagonal of the gaze": 6.8 px here

# ---------------------------------------------------------------------------------------------
# Quality: fovea vs periphery against the full-resolution reference
# ---------------------------------------------------------------------------------------------

# A checkerboard plane 2 m ahead whose texels span ~2.6 display pixels (64 x 64 on 4 x 4 m, f = 83 px):
# detail just above the display's Nyquist limit, so coarse peripheral sampling has something to lose.
@pytest.fixture(scope="module")
def checker():
    v, i, uv = quad((0, 0, -2.0), (2, 0, 0), (0, 2, 0))
    scene = make_scene([(v, i, uv, 0)], [Material("checker", (1, 1, 1, 1), texture=0)],
                       [point_light((0.3, 0.5, 0.0), 3.0)], textures=[checker_texture(64)])
    r = renderer(scene, W, H)
    full = r.render().image.copy()
    return r, full


def disk(centre, radius=FOVEA_PX):
    x, y = pixel_centres(W, H)
    return np.hypot(x - centre[0], y - centre[1]) < radius


def rmse(a, b, mask):
    return float(np.sqrt(np.mean((a[mask].astype(float) - b[mask].astype(float)) ** 2)))


@pytest.mark.parametrize("alpha,inset", [(1.0, False), (2.0, False), (1.0, True)])
def test_fovea_matches_the_reference_and_the_periphery_does_not(checker, alpha, inset):
    r, full = checker
    r.set_foveation(Foveation(ratio=0.25, alpha=alpha, inset=inset))
    f = r.render()
    g = f.gaze_px[0]
    x, y = pixel_centres(W, H)
    rad = np.hypot(x - g[0], y - g[1])
    fovea = np.concatenate([rad < FOVEA_PX] * 2, axis=1)
    periphery = np.concatenate([rad > 0.3 * DIAG] * 2, axis=1)
    p_fovea, p_periphery = psnr(full, f.image, fovea), psnr(full, f.image, periphery)
    # Why 30 dB: within 6.8 px of the gaze the log-polar texels are at most ~0.9 px apart (angular
    # 2 pi r / h = 0.9 px at the fovea's edge; radial r L / (alpha w) s^(1/alpha - 1) <= 0.7 px), finer
    # than the display, and the texture's features span >= 2.6 px, so bilinear reconstruction of the
    # shaded samples departs from point sampling by a few 8-bit levels: 30 dB = 8 levels RMS, a margin
    # of ~3x over the ~39-41 dB measured. Beyond 30 % of the diagonal the spacing is 3-6 px, coarser
    # than the checker: the periphery must lose at least 10 dB relative to the fovea.
    print(f"alpha {alpha}: PSNR fovea {p_fovea:.1f} dB, periphery {p_periphery:.1f} dB, frame {psnr(full, f.image):.1f} dB")
    assert p_fovea >= 30.0, p_fovea
    assert p_periphery < p_fovea - 10.0, (p_fovea, p_periphery)
    # and the foveated image is a real approximation, not noise, everywhere
    assert psnr(full, f.image) > 15.0


def test_inverse_pass_is_a_wrapping_bilinear_lookup_of_the_logpolar_buffer(checker):
    """Reference inverse pass in numpy, from the traced (and blurred) log-polar colour buffer."""
    r, full = checker
    r.set_foveation(Foveation(ratio=0.25, alpha=2.0, blur=1.0, inset=False))
    f = r.render(gaze=(0.4, 0.55))
    w, h = r.plan.cols, r.plan.rows
    col = f.lp_aov("color").astype(np.float64)
    x, y = pixel_centres(W, H)
    for k in (0, 1):
        u, v = F.display_to_buffer(x, y, w, h, f.L[k], r.plan.alpha, f.gaze_px[k])
        tx, ty = np.clip(u - 0.5, 0, w - 1), v - 0.5
        x0, y0 = np.floor(tx).astype(int), np.floor(ty).astype(int)
        fx, fy = (tx - x0)[..., None], (ty - y0)[..., None]
        x1 = np.minimum(x0 + 1, w - 1)
        y0w, y1w = y0 % h, (y0 + 1) % h  # the angle wraps: theta = 0 blends the first and last rows
        c = eye_half(col, k, w)
        want = (c[y0w, x0] * (1 - fx) + c[y0w, x1] * fx) * (1 - fy) + (c[y1w, x0] * (1 - fx) + c[y1w, x1] * fx) * fy
        want8 = np.round(srgb_encode(want) * 255)
        diff = np.abs(eye_half(f.image, k).astype(int) - want8)
        print(f"eye {k}: {np.mean(diff <= 1):.5f} of pixels within 1 level, max {diff.max()}")
        assert diff.max() <= 1, (np.mean(diff <= 1), diff.max())  # float32 vs float64 rounding only


@pytest.mark.parametrize("gaze,map", [(None, "classic"), ((0.3, 0.6), "classic"), (None, "annular"),
                                      (((0.3, 0.5), (0.62, 0.41)), "annular")])
def test_inside_the_inset_the_image_is_the_full_resolution_render(checker, gaze, map):
    """The inverse pass reads the inset, not the buffer, within its radius (the annular map: within
    r0, before the blend band): the reference's pixels exactly. Just outside, the log-polar buffer
    takes over without a step."""
    r, full = checker
    r.set_foveation(Foveation(ratio=0.25, alpha=1.0, blur=1.0, map=map))
    f = r.render(gaze=gaze)
    x, y = pixel_centres(W, H)
    r0s = f.sidecar()["foveation"]["inset"]["r0_px"]
    for k in (0, 1):
        r_in = f.inset[k][0]
        exact = r0s[k] if map == "annular" else r_in
        assert exact is not None and exact > F.INSET_MIN_RADIUS
        rad = np.hypot(x - f.gaze_px[k][0], y - f.gaze_px[k][1])
        a, b = eye_half(f.image, k), eye_half(full, k)
        inside, ring = rad < exact, (rad >= r_in) & (rad < r_in + 3)
        assert inside.sum() > 100
        assert np.array_equal(a[inside], b[inside])
        print(f"eye {k}: inset radius {r_in:.1f} px; PSNR in the 3 px ring outside it {psnr(a, b, ring):.1f} dB")
        # classic: texels there are still ~1 px apart; annular: 1.2-1.6 px (r0 + 3 to r0 + 6, where
        # the innermost column at r0 is 1 px apart; measured 27 dB, the classic map 28 dB at those radii)
        assert psnr(a, b, ring) > (30.0 if map == "classic" else 25.0)


def test_no_seam_along_the_angular_wrap(checker):
    """theta = 0 is the +x axis from the gaze: rows just above and below it, right of the gaze, come
    from the last and the first buffer rows. Their difference and their error against the reference
    must look like those of any other line through the gaze (here theta = pi, left of the gaze)."""
    r, full = checker
    r.set_foveation(Foveation(ratio=0.25, alpha=2.0))
    f = r.render()
    gx, gy = (int(c) for c in f.gaze_px[0])
    assert (gx, gy) == (W // 2, H // 2)
    img, ref = f.image.astype(float), full.astype(float)
    for k in (0, 1):
        a, b = eye_half(img, k), eye_half(ref, k)
        right, left = slice(gx + 3, W - 3), slice(3, gx - 3)
        step_wrap = np.abs(a[gy - 1, right] - a[gy, right]).mean()
        step_wrap_ref = np.abs(b[gy - 1, right] - b[gy, right]).mean()
        step_pi = np.abs(a[gy - 1, left] - a[gy, left]).mean()
        err_wrap = np.abs(a[gy - 1 : gy + 1, right] - b[gy - 1 : gy + 1, right]).mean()
        err_pi = np.abs(a[gy - 1 : gy + 1, left] - b[gy - 1 : gy + 1, left]).mean()
        print(f"eye {k}: step across theta=0 {step_wrap:.2f} (reference {step_wrap_ref:.2f}), across theta=pi "
              f"{step_pi:.2f}; error at theta=0 {err_wrap:.2f}, at pi {err_pi:.2f}")
        assert step_wrap <= step_wrap_ref + 2.0, (step_wrap, step_wrap_ref)
        # Measured 10.3 vs 9.7 and 6.5 vs 5.8 levels. Replaying the inverse pass in numpy with the rows
        # clamped instead of wrapped gives a 19.9 step; with the wrong neighbour row an error of 10.0.
        assert step_wrap <= 1.3 * step_pi + 1.0, (step_wrap, step_pi)
        assert err_wrap <= 1.3 * err_pi + 1.0, (err_wrap, err_pi)


# ---------------------------------------------------------------------------------------------
# Where the sharp region goes: off-centre, per-eye, fixation
# ---------------------------------------------------------------------------------------------


def test_off_centre_gaze_moves_the_sharp_region(checker):
    r, full = checker
    r.set_foveation(Foveation(ratio=0.25, alpha=2.0))
    g = (0.25, 0.3)
    f = r.render(gaze=g)
    assert f.gaze_px == [(0.25 * W, 0.3 * H)] * 2
    centred = r.render().image.copy()
    f = r.render(gaze=g)
    for k in (0, 1):
        near, far = disk((0.25 * W, 0.3 * H)), disk((0.75 * W, 0.7 * H))
        a, b, c = eye_half(f.image, k), eye_half(full, k), eye_half(centred, k)
        print(f"eye {k}: RMSE near gaze {rmse(a, b, near):.2f}, far {rmse(a, b, far):.2f}, "
              f"near with centred gaze {rmse(c, b, near):.2f}")
        assert rmse(a, b, near) < 0.5 * rmse(a, b, far)
        # the same spot is sharper with the gaze on it than with the gaze at the centre
        assert rmse(a, b, near) < 0.5 * rmse(c, b, near)
    assert f.sidecar()["foveation"]["gaze_px"] == [[0.25 * W, 0.3 * H]] * 2


def test_per_eye_gaze_moves_each_eyes_sharp_region(checker):
    r, full = checker
    r.set_foveation(Foveation(ratio=0.25, alpha=2.0))
    f = r.render(gaze=((0.3, 0.5), (0.7, 0.4)))
    gl, gr = (0.3 * W, 0.5 * H), (0.7 * W, 0.4 * H)
    assert f.gaze_px == [gl, gr]
    for k, (own, other) in enumerate(((gl, gr), (gr, gl))):
        a, b = eye_half(f.image, k), eye_half(full, k)
        print(f"eye {k}: RMSE at own gaze {rmse(a, b, disk(own)):.2f}, at the other eye's {rmse(a, b, disk(other)):.2f}")
        assert rmse(a, b, disk(own)) < 0.5 * rmse(a, b, disk(other)), f"eye {k}"
    side = f.sidecar()["foveation"]
    assert side["gaze_px"] == [list(gl), list(gr)]
    assert side["L"] == [pytest.approx(F.log_max_radius(W, H, gl)), pytest.approx(F.log_max_radius(W, H, gr))]


def test_fixation_point_sets_each_eyes_gaze_with_disparity(checker):
    r, full = checker
    r.set_foveation(Foveation(ratio=0.25, alpha=2.0))
    point = np.array([-0.3, 0.25, -2.0])  # on the checker plane
    f = r.render(fixate=point)
    side = f.sidecar()["foveation"]["gaze_px"]
    projected = [f.eyes[k].project(point)[:2] for k in (0, 1)]
    for k in (0, 1):
        assert side[k] == pytest.approx(list(projected[k]), abs=1e-9)
    disparity = side[0][0] - side[1][0]
    assert disparity == pytest.approx(f.eyes[0].focal_px * r.ipd / 2.0, rel=1e-9)
    assert side[0][1] == pytest.approx(side[1][1])
    for k in (0, 1):
        a, b = eye_half(f.image, k), eye_half(full, k)
        g = side[k]
        print(f"eye {k}: RMSE at fixation {rmse(a, b, disk(g)):.2f}, mirrored {rmse(a, b, disk((W - g[0], H - g[1]))):.2f}")
        assert rmse(a, b, disk(g)) < 0.5 * rmse(a, b, disk((W - g[0], H - g[1])))
    with pytest.raises(FovrayError, match="behind"):
        r.render(fixate=(0.0, 0.0, 1.0))
    with pytest.raises(FovrayError, match="off the display"):
        r.render(fixate=(5.0, 0.0, -1.0))
