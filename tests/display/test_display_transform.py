"""The display transform (display/transform.py): each tone mapper's numpy function against its wp_
twin, closed forms (clip is the identity below 1, PBR Neutral below its knee is the identity less its
toe, an EV doubles, the log-average of a constant image is that constant), encode_display in a
kernel against the numpy pipeline and, for clip at EV 0, bit for bit against the renderer's encode,
the device auto exposure against numpy, and the CLI options' one-line errors."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from fovray.display import transform as T
from fovray.display.transform import (DisplaySettings, DisplayTransform, encode_display, parse_display_options,
                                      wp_srgb_encode, wp_tonemap)
from fovray.errors import FovrayError
from fovray.render.device import init_warp

init_warp()
wp.set_module_options({"enable_backward": False})  # this module's test kernels: forward only, as fovray's
DEVICE = "cpu"


@wp.kernel
def tonemap_kernel(c: wp.array(dtype=wp.vec3), tonemapper: int, out: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    out[i] = wp_tonemap(c[i], tonemapper)


@wp.func
def pack_rgba8(c: wp.vec3):
    """The renderer's encode before the display transform (render/inverse.py until it was wired):
    clip at EV 0 must stay it bit for bit, so the frames pinned before still pin."""
    r = wp.uint32(wp_srgb_encode(c[0]) * 255.0 + 0.5)
    g = wp.uint32(wp_srgb_encode(c[1]) * 255.0 + 0.5)
    b = wp.uint32(wp_srgb_encode(c[2]) * 255.0 + 0.5)
    return r | (g << wp.uint32(8)) | (b << wp.uint32(16)) | wp.uint32(0xFF000000)


@wp.kernel
def encode_kernel(c: wp.array(dtype=wp.vec3), xf: DisplayTransform, out: wp.array(dtype=wp.uint32),
                  old: wp.array(dtype=wp.uint32)):
    """The three encode sites will do what this does: one call per pixel, on linear colour."""
    i = wp.tid()
    out[i] = encode_display(c[i], xf)
    old[i] = pack_rgba8(c[i])


def _colours(n=4000, seed=7):
    rng = np.random.default_rng(seed)
    c = np.exp(rng.uniform(np.log(1e-4), np.log(100.0), (n, 3)))  # 13 decades of HDR
    c[:50] = rng.uniform(0.0, 1.0, (50, 3))
    c[50:60] = 0.0
    c[60:70, 0] = -0.5  # negatives (a filter's ringing) render as 0
    grey = np.repeat(np.linspace(0.0, 40.0, 200)[:, None], 3, axis=1)
    return np.concatenate([c, grey]).astype(np.float32)


def _device_tonemap(c, name):
    out = wp.zeros(len(c), dtype=wp.vec3, device=DEVICE)
    wp.launch(tonemap_kernel, dim=len(c), inputs=[wp.array(c, dtype=wp.vec3, device=DEVICE),
                                                   T.TONEMAPPERS.index(name), out], device=DEVICE)
    return out.numpy()


def _unpack(u):
    u = np.asarray(u, np.uint32)
    return np.stack([(u >> s) & 255 for s in (0, 8, 16)], axis=-1), u >> 24


@pytest.mark.parametrize("name", T.TONEMAPPERS)
def test_each_tonemapper_agrees_with_its_wp_twin(name):
    c = _colours()
    want = T.tonemap(c, name)
    got = _device_tonemap(c, name)
    assert np.all(np.isfinite(got)) and got.min() >= 0.0 and got.max() <= 1.0
    np.testing.assert_allclose(got, want, atol=2e-5, rtol=1e-4)


@pytest.mark.parametrize("name", T.TONEMAPPERS)
def test_each_tonemapper_is_monotone_on_greys_and_maps_black_to_black(name):
    g = np.repeat(np.geomspace(1e-3, 1e3, 400)[:, None], 3, axis=1)
    y = T.tonemap(g, name)[:, 0]
    assert np.all(np.diff(y) >= -1e-12)
    assert T.tonemap(np.zeros(3), name).max() < 1e-3


def test_clip_is_the_identity_below_one():
    c = np.random.default_rng(1).uniform(0.0, 1.0, (500, 3))
    np.testing.assert_array_equal(T.tonemap_clip(c), c)
    np.testing.assert_array_equal(T.tonemap_clip(np.array([2.0, -1.0, 0.5])), [1.0, 0.0, 0.5])


def test_pbr_neutral_below_the_knee_is_the_identity_less_its_toe():
    rng = np.random.default_rng(2)
    c = rng.uniform(0.0, 0.7, (500, 3))
    x = c.min(axis=1, keepdims=True)
    offset = np.where(x < 0.08, x - 6.25 * x * x, 0.04)  # KHR_PBR_Neutral's toe
    keep = (c - offset).max(axis=1) < 0.8 - 0.04
    assert keep.sum() > 400
    np.testing.assert_allclose(T.tonemap_pbr_neutral(c)[keep], (c - offset)[keep], atol=1e-15)
    # a colour with a black channel has no toe: below the knee it is unchanged
    for v in ([0.5, 0.2, 0.0], [0.0, 0.75, 0.3], [0.1, 0.0, 0.0]):
        np.testing.assert_array_equal(T.tonemap_pbr_neutral(np.array(v)), v)


def test_pbr_neutral_compresses_above_the_knee_towards_one_without_reaching_it():
    g = np.repeat(np.array([[1.0], [4.0], [13.0], [13.5], [1e4]]), 3, axis=1)
    y = T.tonemap_pbr_neutral(g)[:, 0]
    d = 0.24
    np.testing.assert_allclose(y, 1.0 - d * d / (g[:, 0] - 0.04 + d - 0.76))  # a grey does not desaturate
    assert np.all(y < 1.0)
    assert list(T.srgb_encode8(y)) == [240, 253, 254, 255, 255]  # a grey reaches code 255 at about 13.5


def test_pbr_neutral_keeps_hue_and_desaturates_highlights():
    c = np.array([8.0, 2.0, 1.0])
    y = T.tonemap_pbr_neutral(c)
    assert y[0] > y[1] > y[2] and y.max() < 1.0
    assert y[2] / y[0] > (1.0 - 0.04) / (8.0 - 0.04)  # towards white


def test_aces_is_hills_fit_at_a_known_point():
    # BakingLab ACESFitted(0.18 grey), computed by hand from its matrices and rational fit
    v = T.ACES_INPUT @ np.full(3, 0.18)
    fit = (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081)
    np.testing.assert_allclose(T.tonemap_aces(np.full(3, 0.18)), T.ACES_OUTPUT @ fit)
    assert 0.10 < T.tonemap_aces(np.full(3, 0.18))[0] < 0.11


def test_an_ev_doubles_the_scale():
    assert [DisplaySettings(ev=e).scale for e in (-1.0, 0.0, 1.0, 2.5)] == [0.5, 1.0, 2.0, 2.0 ** 2.5]
    c = np.array([[0.1, 0.2, 0.05]])
    a = DisplaySettings("clip", ev=1.0).apply(c)
    np.testing.assert_array_equal(a, DisplaySettings("clip").apply(2 * c))


def test_log_average_of_a_constant_image_is_that_constant():
    for v in (0.02, 0.18, 3.0, 250.0):
        img = np.full((16, 32, 3), v)
        assert T.log_average_luminance(img) == pytest.approx(v, rel=1e-12)
        assert T.auto_exposure_scale(img) == pytest.approx(0.18 / v, rel=1e-12)
    img = np.full((8, 8, 3), 0.5)
    img[:, :4] = 0.0  # the hidden area: left out, not counted as black
    assert T.log_average_luminance(img) == pytest.approx(0.5)
    assert T.auto_exposure_scale(np.zeros((4, 4, 3))) == 1.0
    two = np.concatenate([np.full((4, 4, 3), 0.1), np.full((4, 4, 3), 0.4)])
    assert T.log_average_luminance(two) == pytest.approx(0.2)  # the geometric mean


def _encode_on_device(c, settings, auto=None):
    xf = T.display_transform(settings, auto, device=DEVICE)
    out = wp.zeros(len(c), dtype=wp.uint32, device=DEVICE)
    old = wp.zeros(len(c), dtype=wp.uint32, device=DEVICE)
    wp.launch(encode_kernel, dim=len(c), inputs=[wp.array(c, dtype=wp.vec3, device=DEVICE), xf, out, old],
              device=DEVICE)
    return out.numpy(), old.numpy()


@pytest.mark.parametrize("name", T.TONEMAPPERS)
@pytest.mark.parametrize("ev", [0.0, -1.5, 2.0])
def test_encode_display_agrees_with_the_numpy_pipeline(name, ev):
    c = _colours(1500)
    s = DisplaySettings(name, ev)
    got, _ = _encode_on_device(c, s)
    rgb, alpha = _unpack(got)
    assert np.all(alpha == 255)
    diff = np.abs(rgb.astype(int) - s.apply(c).astype(int))
    assert diff.max() <= 1 and (diff > 0).mean() < 0.01  # float32 against float64, at a rounding edge


def test_encode_display_with_clip_at_ev_0_is_the_renderers_encode_bit_for_bit():
    c = _colours()
    got, old = _encode_on_device(c, DisplaySettings("clip"))
    np.testing.assert_array_equal(got, old)


def _layer(img, skipped=None):
    """(colour, material) on the device; material -2 (no ray traced) where `skipped`."""
    mat = np.zeros(img.shape[:2], np.int32)
    if skipped is not None:
        mat[skipped] = -2
    return wp.array(img, dtype=wp.vec3, device=DEVICE), wp.array(mat, dtype=wp.int32, device=DEVICE)


def test_device_auto_exposure_matches_numpy_and_feeds_encode_display():
    rng = np.random.default_rng(3)
    img = (np.exp(rng.normal(-2.0, 1.5, (37, 53, 3))) * (rng.uniform(size=(37, 53, 1)) > 0.1)).astype(np.float32)
    auto = T.AutoExposure(DEVICE)
    assert auto.scale.numpy()[0] == 1.0  # EV 0 before any measurement
    auto.measure(_layer(img))
    assert auto.scale.numpy()[0] == pytest.approx(T.auto_exposure_scale(img), rel=1e-4)
    first = auto.scale.numpy()[0]
    auto.measure(_layer(img))
    assert auto.scale.numpy()[0] == first  # a fixed summation order: the same scale every run
    s = DisplaySettings("pbr-neutral", ev=0.5, auto=True)
    flat = img.reshape(-1, 3)
    got, _ = _encode_on_device(flat, s, auto)
    diff = np.abs(_unpack(got)[0].astype(int) - s.apply(flat).astype(int))
    assert diff.max() <= 1
    const = np.full((9, 11, 3), 0.72, np.float32)
    auto.measure(_layer(const))
    assert auto.scale.numpy()[0] == pytest.approx(0.25, rel=1e-5)  # key 0.18 over 0.72
    # two buffers (the log-polar and the inset colour) measure as one image
    auto.measure(_layer(img), _layer(const))
    both = np.concatenate([img.reshape(-1, 3), const.reshape(-1, 3)])
    assert auto.scale.numpy()[0] == pytest.approx(T.auto_exposure_scale(both), rel=1e-4)


def test_auto_exposure_leaves_out_texels_where_no_ray_was_traced():
    """Untraced texels hold the background colour but show nothing: they must not meter."""
    lit = np.full((8, 10, 3), 0.72, np.float32)
    lit[:, :6] = 0.02  # background colour in the texels no ray was traced for
    auto = T.AutoExposure(DEVICE)
    skipped = np.zeros((8, 10), bool)
    skipped[:, :6] = True
    auto.measure(_layer(lit, skipped))
    assert auto.scale.numpy()[0] == pytest.approx(0.25, rel=1e-5)


def test_cli_options_parse_and_refuse_in_one_line():
    assert parse_display_options() == DisplaySettings(T.DEFAULT_TONEMAP)
    assert parse_display_options("aces", "1.5") == DisplaySettings("aces", 1.5)
    assert parse_display_options("clip", "auto") == DisplaySettings("clip", 0.0, True)
    assert parse_display_options(None, "auto-1") == DisplaySettings(T.DEFAULT_TONEMAP, -1.0, True)
    assert parse_display_options("agx", -2) == DisplaySettings("agx", -2.0)
    for tm, ev, words in (("filmic", None, "tone mapper 'filmic' is not usable: allowed clip, pbr-neutral"),
                          ("pbr_neutral", None, "did you mean pbr-neutral"),
                          (None, "bright", "exposure 'bright' is not usable: allowed a number of EV"),
                          (None, "nan", "exposure 'nan'"), (None, "21", "-20..20"), (None, "auto2", r"auto\+EV"),
                          (None, float("inf"), "exposure inf")):
        with pytest.raises(FovrayError, match=words) as e:
            parse_display_options(tm, ev)
        assert "\n" not in str(e.value)
    with pytest.raises(FovrayError, match="exposure key"):
        DisplaySettings(key=0.0)


def test_settings_describe_themselves_for_the_sidecar():
    assert DisplaySettings("aces", 1.0).to_json()["exposure"] == 1.0
    j = DisplaySettings(auto=True, ev=-0.5).to_json()
    assert j["exposure"] == "auto" and j["exposure_compensation_ev"] == -0.5 and j["key"] == 0.18
