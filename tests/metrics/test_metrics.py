"""fovray.metrics on small CPU images (<= 128 x 128).

FLIP and FovVideoVDP tests skip when flip-evaluator / pyfvvdp are not installed. The pyfvvdp ones
(section "FovVideoVDP" below) run PyTorch on the CPU: 64 x 64 images keep each call ~20 ms, plus
~2 s for the first `import torch`.
"""

import math
import sys

import numpy as np
import pytest

from fovray import metrics as M
from fovray.errors import FovrayError

H, W = 64, 64
FOV = (40.0, 40.0)
GAZE = (W / 2, H / 2)


def _reference(h=H, w=W):
    """Smooth shading plus a few hard edges and a texture: linear RGB in [0, 1]."""
    y, x = np.mgrid[0:h, 0:w] / max(h, w)
    base = 0.5 + 0.25 * np.sin(2 * np.pi * 3 * x) * np.cos(2 * np.pi * 2 * y)
    edges = ((x > 0.3) & (x < 0.6) & (y > 0.2) & (y < 0.7)) * 0.3
    tex = 0.1 * np.sin(2 * np.pi * 11 * (x + y))
    img = np.stack([base + edges, base * 0.8 + tex, 0.6 - 0.3 * y + edges * 0.5], axis=2)
    return np.clip(img, 0, 1).astype(np.float32)


def _noisy(img, sigma, seed=0):
    rng = np.random.default_rng(seed)
    return np.clip(img + rng.normal(0, sigma, img.shape), 0, 1).astype(np.float32)


def _blurred(img, r=3):
    """Box blur (2r + 1) wide, edges replicated."""
    p = np.pad(img, ((r, r), (r, r), (0, 0)), mode="edge")
    out = np.zeros_like(img)
    for dy in range(2 * r + 1):
        for dx in range(2 * r + 1):
            out += p[dy : dy + img.shape[0], dx : dx + img.shape[1]]
    return (out / (2 * r + 1) ** 2).astype(np.float32)


@pytest.fixture(scope="module")
def images():
    ref = _reference()
    return {"ref": ref, "light": _noisy(ref, 0.01), "heavy": _noisy(ref, 0.1, seed=1), "blur": _blurred(ref)}


# ---------------------------------------------------------------- PSNR / SSIM


def test_identical_psnr_inf_ssim_one(images):
    ref = images["ref"]
    assert M.psnr(ref, ref) == math.inf
    assert M.ssim(ref, ref) == pytest.approx(1.0, abs=1e-12)
    mask = M.fovea_mask(ref.shape, GAZE, FOV)
    assert M.psnr(ref, ref.copy(), mask) == math.inf
    assert M.ssim(ref, ref.copy(), mask) == pytest.approx(1.0, abs=1e-12)


def test_psnr_constant_offset_is_analytic():
    # PSNR is on sRGB-encoded values: build two images whose encodings differ by exactly d.
    enc = np.full((16, 24, 3), 0.4)
    d = 0.05

    def decode(v):
        return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)

    a, b = decode(enc), decode(enc + d)
    assert M.psnr(a, b) == pytest.approx(-20 * math.log10(d), abs=1e-6)
    # the same through a mask, and with the offset in half the image only
    mask = np.zeros((16, 24), bool)
    mask[:, :12] = True
    b_half = a.copy()
    b_half[:, :12] = b[:, :12]
    assert M.psnr(a, b_half, mask) == pytest.approx(-20 * math.log10(d), abs=1e-6)
    assert M.psnr(a, b_half) == pytest.approx(-10 * math.log10(d * d / 2), abs=1e-6)


def test_linear_to_srgb_known_values():
    v = M.linear_to_srgb(np.array([0.0, 0.0031308, 0.18, 1.0, 2.0, -1.0]))
    np.testing.assert_allclose(v, [0.0, 0.04045, 0.46135, 1.0, 1.0, 0.0], atol=1e-4)


def test_ssim_on_constant_images_uses_the_luminance_term():
    a = np.full((20, 20, 3), 0.2)
    b = np.full((20, 20, 3), 0.3)
    x, y = M._luma(M.linear_to_srgb(a))[0, 0], M._luma(M.linear_to_srgb(b))[0, 0]
    c1 = 0.01**2
    assert M.ssim(a, b) == pytest.approx((2 * x * y + c1) / (x * x + y * y + c1), rel=1e-9)


@pytest.mark.parametrize("bad", ["heavy", "blur"])
def test_degraded_scores_worse_psnr_ssim(images, bad):
    ref, light, worse = images["ref"], images["light"], images[bad]
    mask = M.fovea_mask(ref.shape, GAZE, FOV, 10)
    assert M.psnr(ref, worse) < M.psnr(ref, light)
    assert M.psnr(ref, worse, mask) < M.psnr(ref, light, mask)
    assert M.ssim(ref, worse) < M.ssim(ref, light) < 1.0
    assert M.ssim(ref, worse, mask) < M.ssim(ref, light, mask)


def test_ssim_map_shape_and_symmetry(images):
    s = M.ssim_map(images["ref"], images["heavy"])
    assert s.shape == (H, W)
    np.testing.assert_allclose(s, M.ssim_map(images["heavy"], images["ref"]), atol=1e-12)
    assert M.ssim(np.zeros((1, 1, 3)), np.zeros((1, 1, 3))) == pytest.approx(1.0)


# ---------------------------------------------------------------- geometry


def test_eccentricity_zero_at_gaze_and_monotonic():
    shape = (51, 81)
    gaze = (20.5, 30.5)  # centre of pixel (row 30, column 20)
    e = M.eccentricity_deg(shape, gaze, 90.0, 60.0)
    assert e.shape == shape
    assert e[30, 20] == pytest.approx(0.0, abs=1e-9)
    assert e.min() == e[30, 20]
    # strictly growing away from the gaze along the row and the column through it
    assert np.all(np.diff(e[30, 20:]) > 0) and np.all(np.diff(e[30, :21]) < 0)
    assert np.all(np.diff(e[30:, 20]) > 0) and np.all(np.diff(e[:31, 20]) < 0)
    # and along a diagonal
    diag = np.array([e[30 + k, 20 + k] for k in range(21)])
    assert np.all(np.diff(diag) > 0)


def test_eccentricity_pinhole_values():
    # 90 deg square display, gaze at the centre: focal length = W / 2 pixels.
    n = 100
    e = M.eccentricity_deg((n, n), (n / 2, n / 2), 90.0, 90.0)
    f = n / 2
    dx = np.arange(n) + 0.5 - n / 2
    # along the row through the gaze (odd size: a row of pixel centres passes through it) the
    # angle is atan(|dx| / f)
    m = 101
    e_odd = M.eccentricity_deg((m, m), (m / 2, m / 2), 90.0, 90.0)
    dx_odd = np.arange(m) + 0.5 - m / 2
    np.testing.assert_allclose(e_odd[50], np.degrees(np.arctan(np.abs(dx_odd) / (m / 2))), atol=1e-9)
    # corner pixel: ray (dx, dy, f) against (0, 0, f)
    c = np.degrees(np.arccos(f / math.sqrt(2 * dx[0] ** 2 + f * f)))
    assert e[0, 0] == pytest.approx(c, abs=1e-9)
    # a gaze off-centre is not the planar distance: the angle between two off-axis rays
    e2 = M.eccentricity_deg((m, m), (0.5, m / 2), 90.0, 90.0)
    t0, t1 = (0.5 - m / 2) / (m / 2), (m - 0.5 - m / 2) / (m / 2)
    assert e2[50, m - 1] == pytest.approx(np.degrees(np.arctan(t1) - np.arctan(t0)), abs=1e-9)


def test_fovea_mask_radius_for_known_fov():
    # 90 deg over 128 px: focal length 64 px; 5 deg at the centre is 64 tan 5 = 5.6 px.
    n = 128
    gaze = (64.5, 64.5)  # centre of pixel (64, 64)
    m = M.fovea_mask((n, n, 3), gaze, (90.0, 90.0), radius_deg=5)
    assert m.dtype == np.bool_ and m.shape == (n, n)
    row = np.flatnonzero(m[64])
    assert row.min() == 64 - 5 and row.max() == 64 + 5  # 5 px = 4.47 deg, 6 px = 5.36 deg
    col = np.flatnonzero(m[:, 64])
    assert col.min() == 64 - 5 and col.max() == 64 + 5
    r_px = 64 * math.tan(math.radians(5))
    assert m.sum() == pytest.approx(math.pi * r_px**2, rel=0.1)
    # near the edge of a wide display pixels subtend less angle: the same 5 deg covers more pixels
    edge = M.fovea_mask((n, n), (10.5, 64.5), (90.0, 90.0), radius_deg=5)
    assert edge.sum() > 1.3 * m.sum()


def test_pixels_per_degree():
    assert M.pixels_per_degree(1440, 90.0) == pytest.approx(720 * math.pi / 180)
    # the centre pixel subtends 1 / ppd degrees
    w, fov = 2000, 100.0
    f = w / 2 / math.tan(math.radians(fov / 2))
    pix_deg = 2 * math.degrees(math.atan(0.5 / f))
    assert M.pixels_per_degree(w, fov) == pytest.approx(1 / pix_deg, rel=1e-6)


def test_error_vs_eccentricity(images):
    ref, heavy = images["ref"], images["heavy"]
    ecc = M.eccentricity_deg(ref.shape, GAZE, *FOV)
    centres, rmse = M.error_vs_eccentricity(ref, heavy, ecc, bins=5)
    assert centres.shape == rmse.shape == (5,)
    assert np.all(np.diff(centres) > 0) and np.all(rmse > 0)
    # with one bin covering everything the RMSE agrees with PSNR
    _, one = M.error_vs_eccentricity(ref, heavy, ecc, bins=[0.0, ecc.max()])
    assert -20 * math.log10(one[0]) == pytest.approx(M.psnr(ref, heavy), abs=1e-9)
    # error only in the periphery shows up only in the outer bins; an empty bin is NaN
    test = ref.copy()
    test[ecc > 10] = _noisy(ref, 0.1)[ecc > 10]
    c, r = M.error_vs_eccentricity(ref, test, ecc, bins=[0, 5, 10, 20, 30, 100])
    assert r[0] == 0 and r[1] == 0 and r[2] > 0 and r[3] > 0 and math.isnan(r[4])


# ---------------------------------------------------------------- validation


def test_shape_mismatch_and_nan_are_one_line_errors(images):
    ref = images["ref"]
    cases = [
        lambda: M.psnr(ref, ref[:-1]),
        lambda: M.ssim(ref, ref[..., :2]),
        lambda: M.psnr(ref[..., 0], ref[..., 0]),
        lambda: M.psnr((ref * 255).astype(np.uint8), ref),
        lambda: M.psnr(ref, np.where(np.arange(W) == 3, np.nan, 0.5)[None, :, None] * np.ones_like(ref)),
        lambda: M.ssim(ref, np.full_like(ref, np.inf)),
        lambda: M.psnr(ref, ref, np.ones((H, W), np.float32)),
        lambda: M.psnr(ref, ref, np.zeros((H, W), bool)),
        lambda: M.psnr(ref, ref, np.ones((H, W + 1), bool)),
        lambda: M.eccentricity_deg((H, W), (np.nan, 3), 90, 90),
        lambda: M.eccentricity_deg((H, W), (1, 2, 3), 90, 90),
        lambda: M.eccentricity_deg((H, W), GAZE, 180, 90),
        lambda: M.fovea_mask((H, W), GAZE, 90),
        lambda: M.fovea_mask((H, W), GAZE, FOV, radius_deg=-1),
        lambda: M.pixels_per_degree(0, 90),
        lambda: M.error_vs_eccentricity(ref, ref, np.zeros((3, 3)), 4),
        lambda: M.error_vs_eccentricity(ref, ref, np.zeros((H, W)), [3, 1]),
        lambda: M.error_vs_eccentricity(ref, ref, np.zeros((H, W)), 2.5),
        lambda: M.compare(ref, ref, GAZE, FOV, metrics=("psnr", "lpips")),
        lambda: M.compare(ref, ref, (-500, -500), FOV, metrics=("psnr",)),
        lambda: M.flip(ref, ref, ppd=0),
        lambda: M.fvvdp_jod(ref, ref, GAZE, fov_deg=0),
    ]
    for case in cases:
        with pytest.raises(FovrayError) as err:
            case()
        assert "\n" not in str(err.value) and str(err.value)


def test_nan_message_names_the_image(images):
    bad = images["ref"].copy()
    bad[3, 4, 1] = np.nan
    with pytest.raises(FovrayError, match=r"test has 1 NaN"):
        M.psnr(images["ref"], bad)


def test_values_outside_unit_range_are_clipped(images):
    ref = images["ref"].copy()
    ref[:8] = 1.0
    ref[8:16] = 0.0
    over = ref.copy()
    over[:8] = 3.0
    under = ref.copy()
    under[8:16] = -0.5
    assert M.psnr(ref, over) == math.inf and M.psnr(ref, under) == math.inf
    assert M.psnr(np.full((4, 4, 3), 1.0), np.full((4, 4, 3), 3.0)) == math.inf


# ---------------------------------------------------------------- missing optional packages


def test_missing_flip_evaluator(monkeypatch, images):
    monkeypatch.setitem(sys.modules, "flip_evaluator", None)
    with pytest.raises(FovrayError) as err:
        M.flip(images["ref"], images["ref"], 30.0)
    assert str(err.value) == (
        "metric 'flip' needs the optional package flip-evaluator: pip install 'fovray[metrics]'"
    )


def test_missing_pyfvvdp(monkeypatch, images):
    monkeypatch.setitem(sys.modules, "pyfvvdp", None)
    with pytest.raises(FovrayError, match=r"^metric 'jod' needs the optional package pyfvvdp") as err:
        M.fvvdp_jod(images["ref"], images["ref"], GAZE, fov_deg=FOV)
    assert "\n" not in str(err.value)


def test_missing_torch_reads_as_missing_pyfvvdp(monkeypatch, images):
    monkeypatch.setitem(sys.modules, "torch", None)
    monkeypatch.setitem(sys.modules, "pyfvvdp", None)
    with pytest.raises(FovrayError, match=r"pyfvvdp"):
        M.fvvdp_jod(images["ref"], images["ref"], GAZE)


def test_compare_reports_missing_packages(monkeypatch, images):
    monkeypatch.setitem(sys.modules, "flip_evaluator", None)
    monkeypatch.setitem(sys.modules, "pyfvvdp", None)
    out = M.compare(images["ref"], images["light"], GAZE, FOV)
    assert set(out) == {"psnr_fovea", "psnr", "ssim_fovea", "ssim", "flip", "jod", "missing"}
    assert out["flip"] is None and out["jod"] is None
    assert len(out["missing"]) == 2
    assert out["missing"][0].startswith("metric 'flip' needs") and out["missing"][1].startswith("metric 'jod' needs")
    assert out["psnr"] == pytest.approx(M.psnr(images["ref"], images["light"]))
    mask = M.fovea_mask(images["ref"].shape, GAZE, FOV, 5)
    assert out["psnr_fovea"] == pytest.approx(M.psnr(images["ref"], images["light"], mask))
    assert out["ssim_fovea"] == pytest.approx(M.ssim(images["ref"], images["light"], mask))
    assert out["ssim"] == pytest.approx(M.ssim(images["ref"], images["light"]))


def test_compare_only_requested(images):
    out = M.compare(images["ref"], images["ref"], GAZE, FOV, metrics=("psnr",))
    assert out["psnr"] == math.inf and out["psnr_fovea"] == math.inf
    assert out["ssim"] is None and out["flip"] is None and out["jod"] is None and out["missing"] == []


# ---------------------------------------------------------------- FLIP (flip-evaluator)


def test_flip_identical_is_zero(images):
    pytest.importorskip("flip_evaluator")
    assert M.flip(images["ref"], images["ref"], ppd=M.pixels_per_degree(W, FOV[0])) == 0.0


@pytest.mark.parametrize("bad", ["heavy", "blur"])
def test_flip_degraded_scores_worse(images, bad):
    pytest.importorskip("flip_evaluator")
    ppd = M.pixels_per_degree(W, FOV[0])
    light = M.flip(images["ref"], images["light"], ppd)
    worse = M.flip(images["ref"], images[bad], ppd)
    assert 0.0 < light < worse <= 1.0


def test_flip_depends_on_ppd(images):
    pytest.importorskip("flip_evaluator")
    # at more pixels per degree the eye resolves less of the per-pixel noise
    assert M.flip(images["ref"], images["heavy"], 60.0) < M.flip(images["ref"], images["heavy"], 5.0)


# ---------------------------------------------------------------- FovVideoVDP (pyfvvdp, PyTorch on CPU)


@pytest.fixture(scope="module")
def cpu():
    pytest.importorskip("pyfvvdp")
    torch = pytest.importorskip("torch")
    return torch.device("cpu")


def test_jod_identical_is_ten(images, cpu):
    assert M.fvvdp_jod(images["ref"], images["ref"], GAZE, fov_deg=FOV, device=cpu) == pytest.approx(10.0, abs=1e-3)


@pytest.mark.parametrize("bad", ["heavy", "blur"])
def test_jod_degraded_scores_worse(images, cpu, bad):
    light = M.fvvdp_jod(images["ref"], images["light"], GAZE, fov_deg=FOV, device=cpu)
    worse = M.fvvdp_jod(images["ref"], images[bad], GAZE, fov_deg=FOV, device=cpu)
    assert worse < light < 10.0


def test_jod_follows_the_gaze(images, cpu):
    # errors in the top-right corner matter more when the gaze is on them (foveated=True, gaze x/y order)
    ref = images["ref"]
    test = ref.copy()
    test[:16, -16:] = _noisy(ref, 0.15, seed=3)[:16, -16:]
    fov = (60.0, 60.0)
    on = M.fvvdp_jod(ref, test, (W - 8, 8), fov_deg=fov, device=cpu)
    transposed = M.fvvdp_jod(ref, test, (8, W - 8), fov_deg=fov, device=cpu)
    assert on < transposed


def test_jod_geometry_and_display_options(images, cpu):
    import pyfvvdp

    ref, heavy = images["ref"], images["heavy"]
    by_fov = M.fvvdp_jod(ref, heavy, GAZE, fov_deg=FOV[0], device=cpu)
    geometry = pyfvvdp.fvvdp_display_geometry((W, H), fov_horizontal=FOV[0])
    assert M.fvvdp_jod(ref, heavy, GAZE, geometry=geometry, device=cpu) == pytest.approx(by_fov, abs=1e-4)
    with pytest.raises(FovrayError):
        M.fvvdp_jod(ref, heavy, GAZE, fov_deg=FOV, geometry=geometry)
    with pytest.raises(FovrayError, match="no_such_display"):
        M.fvvdp_jod(ref, heavy, GAZE, display="no_such_display", fov_deg=FOV, device=cpu)


def test_compare_all_metrics(images, cpu):
    pytest.importorskip("flip_evaluator")
    same = M.compare(images["ref"], images["ref"], GAZE, FOV)
    assert same["missing"] == []
    assert same["psnr"] == same["psnr_fovea"] == math.inf
    assert same["ssim"] == pytest.approx(1.0) and same["flip"] == 0.0 and same["jod"] == pytest.approx(10.0, abs=1e-3)
    light = M.compare(images["ref"], images["light"], GAZE, FOV)
    heavy = M.compare(images["ref"], images["heavy"], GAZE, FOV)
    for k in ("psnr_fovea", "psnr", "ssim_fovea", "ssim", "jod"):
        assert heavy[k] < light[k], k
    assert heavy["flip"] > light["flip"]
