"""Temporal anti-aliasing and supersampling: jitter sequences, reprojection (still, rotating,
translating heads), disocclusion, saccade resets, and the supersampled ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic_scenes import checker_texture, grey, make_scene, quad, renderer
from fovray.display.camera import HeadPose
from fovray.errors import FovrayError
from fovray.display.pinhole import Intrinsics, project
from fovray.render import Foveation
from fovray.render.taa import TaaSettings, jitter_sequence, stratified_jitter
from fovray.scene import Light, Material

NO_JITTER = TaaSettings(jitter=False, gamma=1e6)  # no clip either: history shows through


def _wall_scene(with_box=False, cells=16, repeat=6.0, textured=True):
    tex = checker_texture(cells)
    v, i, uv = quad((0.0, 0.0, -4.0), (3.0, 0, 0), (0, 3.0, 0))
    parts = [(v, i, uv * repeat, 0)]
    mats = [Material("checker", (1, 1, 1, 1), texture=0) if textured else grey("wall", 0.3)]
    if with_box:
        bv, bi, buv = quad((0.0, 0.0, -2.0), (0.25, 0, 0), (0, 0.25, 0))
        parts.append((bv, bi, buv, 1))
        mats.append(grey("white", 1.0))
    return make_scene(parts, mats, [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))],
                      textures=[tex])


def _head(x=0.0, yaw_deg=0.0):
    a = math.radians(yaw_deg)
    p = np.array([x, 0.0, 0.0])
    return HeadPose(p, p + np.array([math.sin(a), 0.0, -math.cos(a)]), np.array([0.0, 1.0, 0.0]))


def test_jitter_sequences_are_deterministic_and_stay_within_a_texel():
    a, b = jitter_sequence(16), jitter_sequence(16)
    assert np.array_equal(a, b) and a.shape == (16, 2)
    assert np.all(a >= -0.5) and np.all(a < 0.5) and len(np.unique(a, axis=0)) == 16
    s = stratified_jitter(16, seed=3)
    assert np.array_equal(s, stratified_jitter(16, seed=3)) and np.all(np.abs(s) <= 0.5)
    cells = {(int((x + 0.5) * 4), int((y + 0.5) * 4)) for x, y in s}
    assert len(cells) == 16  # one sample in each cell of the 4 x 4 grid


def test_the_reprojection_of_a_pure_rotation_is_the_analytic_warp():
    k = Intrinsics.symmetric(60.0, 64, 48)
    f = k.fy
    d = math.radians(3.0)
    x = np.linspace(4.5, 59.5, 12)
    ang = np.arctan((x - k.cx) / f)
    # a point seen at pixel x by an eye looking down -z, seen again after the eye turns d to the right
    pts = np.stack([np.tan(ang) * 5.0, np.zeros_like(x), -np.full_like(x, 5.0)], axis=1)
    fwd = np.array([math.sin(d), 0.0, -math.cos(d)])
    right = np.array([math.cos(d), 0.0, math.sin(d)])
    px, _, _ = project(pts, k, np.zeros(3), fwd, right, np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(px, k.cx + f * np.tan(ang - d), atol=1e-9)
    # and the kernel's: a turning head with TAA shows the turned frame, not the last one
    s = _wall_scene(cells=4, repeat=1.0)  # cells ~20 px wide: resampling blurs only their edges
    r = renderer(s, 64, 48, ipd=0.0, taa=True, taa_settings=NO_JITTER)
    plain = renderer(s, 64, 48, ipd=0.0)
    r.render(head=_head(yaw_deg=0.0))
    turned = r.render(head=_head(yaw_deg=3.0)).image.astype(float)
    want = plain.render(head=_head(yaw_deg=3.0)).image.astype(float)
    still = plain.render(head=_head(yaw_deg=0.0)).image.astype(float)
    inner = np.s_[6:-6, 6:58]  # away from the edge the turn brings in
    err = np.abs(turned - want)[inner].mean()
    assert err < 0.25 * np.abs(still - want)[inner].mean() and err < 6.0


def test_a_still_camera_reprojects_to_itself():
    s = _wall_scene()
    r = renderer(s, 48, 32, taa=True, taa_settings=NO_JITTER)
    ref = renderer(s, 48, 32).render().image.astype(int)
    for _ in range(4):
        img = r.render().image.astype(int)
    assert np.abs(img - ref).max() <= 1


def test_a_disoccluded_background_takes_no_history_from_the_object_that_covered_it():
    s = _wall_scene(with_box=True, textured=False)  # any wall history is right: only the box's would show
    r = renderer(s, 64, 48, ipd=0.0, taa=True, taa_settings=NO_JITTER)
    plain = renderer(s, 64, 48, ipd=0.0)
    box_then = plain.render(head=_head(0.0)).aov("material")[..., 0] == 1
    r.render(head=_head(0.0))
    moved = r.render(head=_head(0.35)).image.astype(int)
    now = plain.render(head=_head(0.35))
    wall_now = now.aov("material")[..., 0] == 0
    revealed = box_then & wall_now  # the box covered these pixels; now they show the wall
    assert revealed.sum() > 20
    assert np.abs(moved[revealed] - now.image.astype(int)[revealed]).max() <= 1


def test_a_saccade_resets_the_history():
    s = _wall_scene()
    # display-space TAA alone: the log-polar buffer's accumulation reprojects a saccade instead
    # (tests/render/test_accumulate.py)
    r = renderer(s, 48, 32, foveation=Foveation(), taa=True,
                 taa_settings=TaaSettings(jitter=False, gamma=1e6, accumulate=False))
    plain = renderer(s, 48, 32, foveation=Foveation())
    r.render(gaze=(0.3, 0.5))
    r.render(gaze=(0.3, 0.5))
    jumped = r.render(gaze=(0.8, 0.4)).image
    # no history: this frame alone, as without TAA, but through TAA's half-float buffers (a level at most)
    diff = np.abs(jumped.astype(int) - plain.render(gaze=(0.8, 0.4)).image.astype(int))
    assert diff.max() <= 1 and np.mean(diff == 0) > 0.99


def test_each_frame_says_what_taa_did():
    s = _wall_scene()
    r = renderer(s, 48, 32, foveation=Foveation(), taa=True)
    frames = [r.render(gaze=g).taa for g in ((0.3, 0.5), (0.3, 0.5), (0.8, 0.4), (0.8, 0.4))]
    assert [f["history"] for f in frames] == [False, True, False, True]  # the third is a saccade
    np.testing.assert_allclose([f["jitter"] for f in frames], jitter_sequence(16)[:4])
    assert all(f["motion_fade"] < 1e-9 for f in frames)  # a still head: the image does not move
    assert renderer(s, 48, 32).render().taa is None


def _err(a, b):
    return np.abs(a.astype(float) - b.astype(float)).mean()


def test_taa_and_supersampling_converge_to_the_antialiased_image():
    s = _wall_scene()
    kw = {"texture_lod": False}  # the checker aliases as geometry would: only more samples help
    gt = renderer(s, 48, 32, spp=64, **kw).render()
    one = renderer(s, 48, 32, **kw).render().image
    ss = renderer(s, 48, 32, spp=16, **kw).render()
    assert ss.aov("color").shape == (32, 96, 3)
    assert _err(ss.image, gt.image) < 0.5 * _err(one, gt.image)
    r = renderer(s, 48, 32, taa=True, taa_settings=TaaSettings(), **kw)
    for _ in range(24):
        img = r.render().image
    assert _err(img, gt.image) < 0.6 * _err(one, gt.image)


def test_a_supersampled_frame_counts_the_rays_of_every_sample():
    """spp 4 traces every pixel four times: the sidecar's rays are all of them, not the last sample's."""
    s = _wall_scene()
    one = renderer(s, 24, 16).render().rays
    four = renderer(s, 24, 16, spp=4).render().rays
    assert one["primary"] == 2 * 24 * 16 and four["primary"] == 4 * one["primary"]
    # one shadow ray per lit hit: jittered samples hit the wall's edge or miss it a little differently
    assert 3.6 * one["shadow"] <= four["shadow"] <= 4.4 * one["shadow"] and one["shadow"] > 0


@pytest.mark.parametrize("kw", [{"taa": "yes"}, {"spp": 0}, {"spp": 2.5}, {"taa": True, "spp": 4}])
def test_bad_sampling_settings_are_refused(kw):
    with pytest.raises(FovrayError, match="is not usable"):
        renderer(_wall_scene(), 16, 16, **kw)


def test_a_profiled_supersampled_frame_times_all_its_samples():
    r = renderer(_wall_scene(), 16, 12, spp=4)
    t = r.render(profile=True).timings_ms
    assert set(t) >= {"gbuffer+shade", "inverse", "supersample", "frame"}
    assert t["frame"] == sum(v for k, v in t.items() if k != "frame")


@pytest.mark.parametrize("kw", [{"current_fovea": 0.0}, {"current_periphery": 1.5}, {"motion_px": -1.0},
                                {"gamma": float("nan")}, {"saccade_deg": "2"}, {"jitter": 1},
                                {"jitter": "yes"}, {"jitter": None}, {"buffer_jitter": 1.5},
                                {"buffer_jitter_px": -0.5}, {"buffer_jitter_px": float("nan")}])
def test_bad_taa_settings_are_refused_naming_the_field(kw):
    with pytest.raises(FovrayError, match=f"TaaSettings.{next(iter(kw))} .* is not usable: allowed"):
        TaaSettings(**kw)


def _texel_depth(r, head):
    return r.render(head=head).aov("depth")[..., 0]


def test_jitter_fades_at_the_edge_when_the_image_moves_and_stays_when_still():
    """Where the image moves at the display's edge TAA keeps no history there, so the samples
    there are not jittered (jitter nothing averages is flicker); near the gaze, and everywhere
    on a still view, they are."""
    s = _wall_scene(textured=False)
    plain = renderer(s, 48, 32, foveation=Foveation(enabled=False))
    turning = renderer(s, 48, 32, foveation=Foveation(enabled=False), taa=True)
    still = renderer(s, 48, 32, foveation=Foveation(enabled=False), taa=True)
    for k in range(3):  # 4 deg a frame: many pixels at the edge
        moving = _texel_depth(turning, _head(yaw_deg=4.0 * k))
        resting = _texel_depth(still, _head())
    ref_moving, ref_still = _texel_depth(plain, _head(yaw_deg=8.0)), _texel_depth(plain, _head())
    y, x = np.mgrid[0:32, 0:96] + 0.5
    r = np.hypot(x % 48 - 24.0, y - 16.0)  # from each eye's gaze, the display's centre
    edge, centre = r > 25.0, r < 6.0  # beyond half the width (+ a jitter), and near the gaze
    assert edge.sum() >= 40
    np.testing.assert_allclose(moving[edge], ref_moving[edge], rtol=1e-5)  # unjittered at the edge
    assert not np.allclose(moving[centre], ref_moving[centre], rtol=1e-6)  # jittered near the gaze
    assert not np.allclose(resting[edge], ref_still[edge], rtol=1e-6)  # jittered everywhere when still


def test_a_clip_does_not_depend_on_the_frames_before_it():
    """The jitter phase and the supersampling seeds restart with the history, so a sweep's row is
    the same clip whether it runs first or after other settings."""
    s = _wall_scene(cells=8, repeat=1.0)  # cells a few pixels wide: jitter changes the image
    heads = [_head(yaw_deg=0.4 * i) for i in range(3)]

    def clip(r):
        return [r.render(head=h).image for h in heads]

    for kw in ({"taa": True}, {"spp": 4}):
        fresh = clip(renderer(s, 40, 32, **kw))
        used = renderer(s, 40, 32, **kw)
        for i in range(5):  # an odd number of other frames first: a phase that leaks shows
            used.render(head=_head(yaw_deg=-1.0 * i))
        used.reset_history()
        again = clip(used)
        for a, b in zip(fresh, again):
            assert np.array_equal(a, b), kw
        # and without the reset the history (and so the clip) differs: the test can fail
        assert not np.array_equal(clip(used)[0], fresh[0])


def test_the_edge_motion_measures_rotation_not_translation():
    from fovray.render.taa import edge_motion_px

    r = renderer(_wall_scene(), 64, 48, ipd=0.0)
    still = r.eyes_for(_head())
    gaze = [(32.0, 24.0)] * 2
    assert edge_motion_px(still, still, gaze, 64, 48) == pytest.approx(0.0, abs=1e-6)
    # a step sideways barely moves points at the far distance it measures (parallax ~ 1e-4)
    moved = edge_motion_px(r.eyes_for(_head(x=0.1)), still, gaze, 64, 48)
    assert moved < 1e-2
    # a yaw of d moves the gaze's own pixel by f tan(d) and every point farther out by more
    d = math.radians(1.0)
    f = still[0].k.fx
    moved = edge_motion_px(r.eyes_for(_head(yaw_deg=1.0)), still, gaze, 64, 48)
    assert f * math.tan(d) < moved < 2.0 * f * math.tan(d)


def test_taa_finds_each_pixels_surface_through_the_lens_once():
    """With the barrel pre-distortion TAA's surface point is the one the pixel shows: its history
    depth equals the depth AOV (nearest texel, through the lens once), not the texel under the
    lens mapping applied twice."""
    s = _wall_scene(with_box=True)
    r = renderer(s, 48, 32, taa=True, foveation=Foveation(ratio=0.5, lens="dk1"),
                 taa_settings=TaaSettings(jitter=False))
    f = r.render()
    written = r.graph.output("taa_depth").numpy().astype(np.float64)
    depth = f.aov("depth")[..., 0].astype(np.float64)
    hit = np.isfinite(depth) & (depth > 0) & np.isfinite(written)
    assert hit.mean() > 0.3
    np.testing.assert_allclose(written[hit], depth[hit], rtol=2e-3)
    assert hit.mean() > 0.3
    np.testing.assert_allclose(written[hit], depth[hit], rtol=2e-3)


def test_taa_keeps_the_hidden_area_black_in_motion():
    """No history reaches the headset's hidden area (nothing is traced there; it is black), and a
    visible pixel's history takes nothing from it."""
    from fovray.render import Renderer

    r = Renderer(_wall_scene(with_box=True), preset="quest3", width=48, device="cpu", notice=None, taa=True,
                 taa_settings=TaaSettings())
    hidden = r.hidden_mask
    assert hidden.any()
    for i in range(5):
        yaw = math.radians(1.5 * i)
        img = r.render(head=HeadPose(np.zeros(3), np.array([math.sin(yaw), 0.0, -math.cos(yaw)]),
                                     np.array([0.0, 1.0, 0.0]))).image
        assert not img[hidden].any(), f"frame {i}: {np.count_nonzero(img[hidden].max(-1))} hidden pixels lit"
        # its history depth matches no surface (NaN), the visible pixels' do
        depth = r.graph.output("taa_depth").numpy().astype(np.float32)
        assert np.isnan(depth[hidden]).all() and not np.isnan(depth[~hidden]).any()


def test_where_the_image_moves_at_the_edge_taa_shows_this_frame_alone():
    """Beyond half the display's width from the gaze, where the image moved more than motion_px,
    this frame's weight is 1: the pixel is this frame's, whatever the history holds (the kernel
    then skips the history), and the same as without TAA (the jitter is gone there too)."""
    s = _wall_scene(cells=8, repeat=2.0)  # cells a few pixels wide: history and jitter show
    plain = renderer(s, 48, 32, foveation=Foveation(enabled=False))
    want = plain.render(head=_head(yaw_deg=8.0)).image.astype(int)
    y, x = np.mgrid[0:32, 0:96] + 0.5
    edge = np.hypot(x % 48 - 24.0, y - 16.0) > 25.0
    assert edge.sum() >= 40
    for settings, faded in ((TaaSettings(), True), (TaaSettings(motion_px=0.0), False)):
        turning = renderer(s, 48, 32, foveation=Foveation(enabled=False), taa=True, taa_settings=settings)
        for k in range(3):  # 4 deg a frame
            img = turning.render(head=_head(yaw_deg=4.0 * k)).image.astype(int)
        err = np.abs(img[edge] - want[edge]).max()
        if faded:
            assert err <= 1  # half-float history buffers: a level at most
        else:
            assert err > 1  # without the fade the history shows there: the test can fail
