"""`fovray view`: the state (keys, knobs, gaze filter, camera) without a window, the core (frames
and the present kernel) on the CPU without a display, and a recorded session's replay. The command
line and the real window under Xvfb are in test_viewer_window.py."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fovray.display.camera import HeadPose
from fovray.errors import FovrayError
from fovray.render import Foveation
from fovray.viewer import (
    BINDINGS,
    IPD_MAX,
    LATENCY_STEPS_MS,
    RATIO_MAX,
    RATIO_MIN,
    GazeFilter,
    GazeTrace,
    ViewerState,
    fit_rect,
    fly,
    keys_help,
    turn,
    write_gaze_trace,
)

W, H = 64, 48


def head():
    return HeadPose(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 1.0, 0.0]))


def state(**kw):
    return ViewerState(W, H, head(), scale=5.0, **kw)


# ---------------------------------------------------------------------------------------------
# keys and knobs
# ---------------------------------------------------------------------------------------------


def test_every_binding_runs_a_state_method_and_is_documented():
    st = state()
    seen = set()
    for b in BINDINGS:
        assert callable(getattr(st, b.method)), b
        combo = (b.key, b.shift, b.ctrl)
        assert combo not in seen, f"{combo} bound twice"
        seen.add(combo)
        assert b.help in keys_help()
    assert st.press("NOT_A_KEY") is None


def test_ratio_keys_step_within_bounds():
    st = state(foveation=Foveation(ratio=0.25))
    f0 = st.foveation
    assert st.press("BRACKETLEFT") == "step_ratio"
    # a new frozen Foveation (what tells the core to apply it), the old one untouched
    assert st.foveation.ratio == pytest.approx(0.2) and f0.ratio == 0.25 and st.foveation is not f0
    for _ in range(40):
        st.press("BRACKETLEFT")
    assert st.foveation.ratio == RATIO_MIN
    for _ in range(40):
        st.press("BRACKETRIGHT")
    assert st.foveation.ratio == RATIO_MAX
    st.foveation.validate()


def test_ratio_key_drops_an_explicit_buffer():
    st = state(foveation=Foveation(buffer=(20, 16)))
    assert st.foveation.buffer == (20, 16)
    st.press("BRACKETRIGHT")
    assert st.foveation.buffer is None


def test_alpha_keys_start_from_the_fitted_alpha_and_clamp():
    st = state()
    st.fitted_alpha = 2.3
    st.press("APOSTROPHE")
    assert st.foveation.alpha == pytest.approx(2.5)
    for _ in range(100):
        st.press("APOSTROPHE")
    assert st.foveation.alpha == 16.0
    for _ in range(100):
        st.press("SEMICOLON")
    assert st.foveation.alpha == 1.0
    st.press("M")
    assert st.foveation.alpha == "mar"
    st.foveation.validate()


def test_ipd_blur_lens_and_foveation_toggle():
    st = state(ipd=0.063)
    st.press("PERIOD")
    assert st.ipd == pytest.approx(0.065)
    for _ in range(400):
        st.press("PERIOD")
    assert st.ipd == IPD_MAX
    for _ in range(400):
        st.press("COMMA")
    assert st.ipd == 0.0
    for _ in range(30):
        st.press("EQUAL")
    assert st.foveation.blur == 8.0
    for _ in range(30):
        st.press("MINUS")
    assert st.foveation.blur == 0.0
    assert [st.press("L") and st.foveation.lens for _ in range(3)] == ["cardboard-v1", "dk1", "none"]
    st.press("SPACE")
    f = st.foveation
    assert f.enabled is False
    f.validate()
    st.press("SPACE")
    assert st.foveation.enabled is True
    assert st.foveation.inset is True and "inset on" in st.knobs_text()
    st.press("N")
    assert st.foveation.inset is False and "inset off" in st.knobs_text()


def test_view_layout_help_hud_screenshot_and_quit_keys():
    st = state()
    st.press("_3")
    assert st.view == "depth"
    st.press("B")
    assert st.view == "normal"
    assert [st.press("TAB") and st.layout for _ in range(3)] == ["left", "right", "stereo"]
    st.press("H")
    st.press("I")
    assert st.show_help and not st.show_hud
    st.press("S", ctrl=True)
    assert st.screenshot_pending and "S" not in st.held  # Ctrl+S saves, it does not fly back
    st.screenshot_pending = False
    st.press("P")
    assert st.screenshot_pending
    st.press("ESCAPE")
    assert st.quit


def test_bad_modes_are_one_line_errors():
    with pytest.raises(FovrayError, match="gaze mode 'blink' is unknown"):
        state(gaze_mode="blink")
    with pytest.raises(FovrayError, match="needs a trace"):
        state(gaze_mode="trace")
    with pytest.raises(FovrayError, match="view 'x' is unknown"):
        state(view="x")


# ---------------------------------------------------------------------------------------------
# gaze: latency, smoothing, modes, traces
# ---------------------------------------------------------------------------------------------


def g(x, y):
    return np.array([[x, y], [x, y]], float)


def test_latency_shows_the_newest_sample_at_least_that_old():
    f = GazeFilter(latency_ms=50)
    assert f.update(0.00, g(0.1, 0.5))[0, 0] == 0.1
    assert f.update(0.03, g(0.2, 0.5))[0, 0] == 0.1  # oldest until one is 50 ms old
    assert f.update(0.06, g(0.3, 0.5))[0, 0] == 0.1  # due 0.01: the sample of t = 0
    assert f.update(0.09, g(0.4, 0.5))[0, 0] == 0.2  # due 0.04: the sample of t = 0.03
    assert f.update(0.20, g(0.5, 0.5))[0, 0] == 0.4  # due 0.15: the sample of t = 0.09
    assert len(f.samples) == 2  # the queue keeps only what it still needs


def test_smoothing_is_exponential_in_time_not_frames():
    tau = 0.1
    f = GazeFilter(smoothing_ms=tau * 1e3)
    f.update(0.0, g(0.0, 0.0))
    v = f.update(0.1, g(1.0, 1.0))
    assert v[0, 0] == pytest.approx(1 - math.exp(-1))
    # ten frames of 10 ms reach the same value as one frame of 100 ms
    f2 = GazeFilter(smoothing_ms=tau * 1e3)
    f2.update(0.0, g(0.0, 0.0))
    for k in range(1, 11):
        v2 = f2.update(0.01 * k, g(1.0, 1.0))
    assert v2[0, 0] == pytest.approx(v[0, 0])


def test_latency_and_smoothing_together_and_off():
    f = GazeFilter(smoothing_ms=100, latency_ms=100)
    f.update(0.0, g(0.0, 0.0))
    f.update(0.05, g(1.0, 1.0))
    assert f.update(0.1, g(1.0, 1.0))[0, 0] == 0.0  # the step is not due yet
    assert f.update(0.25, g(1.0, 1.0))[0, 0] == pytest.approx(1 - math.exp(-1.5))
    off = GazeFilter()
    assert off.update(0.0, g(0.3, 0.7)).tolist() == g(0.3, 0.7).tolist()


def test_latency_and_smoothing_keys_walk_their_steps():
    st = state()
    st.press("V")
    st.press("V")
    assert st.filter.latency_ms == LATENCY_STEPS_MS[2]
    for _ in range(30):
        st.press("C")
    assert st.filter.latency_ms == 0
    st.press("X")
    assert st.filter.smoothing_ms == 10
    st.press("Z")
    assert st.filter.smoothing_ms == 0


def test_mouse_gaze_is_normalised_within_each_eyes_half():
    st = state()
    st.resize(4 * 2 * W, 4 * H)  # integer scale 4, no border
    # a quarter into the right eye, a third down (window y is up)
    st.mouse(4 * (W + W / 4), 4 * H * (1 - 1 / 3))
    assert st.mouse_gaze[0] == pytest.approx([0.25, 1 / 3])
    assert st.mouse_gaze[1] == pytest.approx([0.25, 1 / 3])
    eye, x, y = st.mouse_px
    assert eye == 1 and x == pytest.approx(W / 4) and y == pytest.approx(H / 3)
    st.mouse(-50, 10_000)  # off the window: clamps to the edge
    assert st.mouse_gaze[0].tolist() == [0.0, 0.0] and st.mouse_px is None
    assert st.gaze_at(0.0).tolist() == g(0.0, 0.0).tolist()


def test_mono_layout_maps_the_whole_image_to_one_eye():
    st = state()
    st.resize(4 * 2 * W, 4 * H)
    st.cycle_layout()  # left eye, centred at scale 4
    x0, y0, w, h = st.image_rect()
    assert (w, h) == (4 * W, 4 * H) and x0 == 2 * W
    st.mouse(x0 + w / 2, y0 + h / 2)
    assert st.mouse_px[0] == 0 and st.mouse_gaze[0] == pytest.approx([0.5, 0.5])


def test_fit_rect_keeps_aspect_and_integer_scale():
    assert fit_rect(512, 192, 128, 48) == (0, 0, 512, 192)
    assert fit_rect(600, 300, 128, 48) == (44, 54, 512, 192)  # scale 4, centred
    x, y, w, h = fit_rect(100, 100, 128, 48)  # smaller than the image: fractional
    assert w == 100 and h == round(48 * 100 / 128)


def test_fixed_fixate_and_gaze_mode_cycle():
    from fovray.display.camera import stereo_eyes

    st = state(gaze=(0.2, 0.3), gaze_targets=[("vase", (0.0, 1.0, 0.0))])
    assert st.gaze_mode == "mouse"
    st.press("G")
    assert st.gaze_mode == "fixed" and st.raw_gaze(0).tolist() == g(0.5, 0.5).tolist()  # G pins the centre
    st.press("F", shift=True)  # the scene's gaze target straight ahead
    assert st.gaze_mode == "fixate"
    eyes = stereo_eyes(st.head, st.ipd, 45.0, W, H)
    raw = st.raw_gaze(0.0, eyes)
    assert raw[:, 1] == pytest.approx([0.5, 0.5])
    assert raw[0, 0] > 0.5 > raw[1, 0]  # a near point: each eye looks inwards
    assert raw[0, 0] - 0.5 == pytest.approx(0.5 - raw[1, 0])
    st.picked(None)  # F over the background: the first gaze target
    assert st.gaze_mode == "fixate" and st.fixate_point.tolist() == [0.0, 1.0, 0.0]
    st.picked((1.0, 2.0, 3.0))
    assert st.fixate_point.tolist() == [1.0, 2.0, 3.0]
    assert [st.press("G") and st.gaze_mode for _ in range(3)] == ["mouse", "fixed", "fixate"]


def test_gaze_trace_loads_interpolates_loops_and_round_trips(tmp_path):
    p = tmp_path / "trace.csv"
    p.write_text("time,xl,yl,xr,yr\n# a comment\n0.0,0.1,0.5,0.2,0.5\n1.0,0.3,0.5,0.4,0.5\n2.0,0.1,0.5,0.2,0.5\n")
    tr = GazeTrace.load(p)
    assert tr.duration == 2.0
    assert tr.at(0.5)[0].tolist() == pytest.approx([0.2, 0.5])
    assert tr.at(0.5)[1].tolist() == pytest.approx([0.3, 0.5])
    assert tr.at(2.5) == pytest.approx(tr.at(0.5))  # loops
    st = state(trace=tr, gaze_mode="trace")
    assert st.gaze_at(10.0) == pytest.approx(tr.at(0.0))  # starts where it is entered
    assert st.gaze_at(11.0) == pytest.approx(tr.at(1.0))
    out = tmp_path / "rec.csv"
    write_gaze_trace(out, [(0.0, g(0.1, 0.2)), (0.5, g(0.3, 0.4))])
    back = GazeTrace.load(out)
    assert back.times.tolist() == [0.0, 0.5] and back.at(0.25)[0].tolist() == pytest.approx([0.2, 0.3])


def test_the_viewer_reads_traces_through_the_motion_reader(tmp_path):
    """read_trace's own errors are tested in test_motion; the viewer shows them and takes 't,x,y' too."""
    p = tmp_path / "t.csv"
    p.write_text("0,0.1,0.5,0.2,0.5\nnope,1,1,1,1\n")
    with pytest.raises(FovrayError, match="line 2: 'nope' is not a number"):
        GazeTrace.load(p)
    p.write_text("t,x,y\n0,0.25,0.5\n1,0.75,0.5\n")
    assert GazeTrace.load(p).at(0.5).ravel().tolist() == pytest.approx([0.5, 0.5, 0.5, 0.5])


# ---------------------------------------------------------------------------------------------
# camera
# ---------------------------------------------------------------------------------------------


def test_wasd_flies_at_the_scene_speed_and_r_resets():
    st = state()  # scale 5: 1 unit per second
    st.update(0.0)
    st.press("W")
    st.update(1.0)
    assert st.head.position == pytest.approx([0.0, 1.0, 1.0])
    assert st.head.target == pytest.approx([0.0, 1.0, -1.0])  # the target travels with the head
    st.release("W")
    st.press("LSHIFT")
    st.press("E")
    st.update(1.5)
    assert st.head.position == pytest.approx([0.0, 3.0, 1.0])  # Shift: 4x
    st.release("E")
    st.release("LSHIFT")
    st.press("D")
    st.press("W")
    st.update(2.5)
    assert np.linalg.norm(st.head.position - [0.0, 3.0, 1.0]) == pytest.approx(1.0)  # diagonal: same speed
    st.press("R")
    assert st.head.position.tolist() == [0.0, 1.0, 2.0] and st.head.target.tolist() == [0.0, 1.0, 0.0]


def test_turn_yaws_about_up_pitches_and_stops_short_of_vertical():
    h = turn(head(), 90.0, 0.0)  # yaw left: -z -> -x
    f, _, _ = h.frame()
    assert f == pytest.approx([-1.0, 0.0, 0.0], abs=1e-12)
    assert np.linalg.norm(h.target - h.position) == pytest.approx(2.0)
    up = turn(head(), 0.0, 30.0)
    assert up.frame()[0] == pytest.approx([0.0, 0.5, -math.sqrt(3) / 2])
    top = turn(head(), 0.0, 500.0)
    assert math.degrees(math.asin(top.frame()[0][1])) == pytest.approx(89.0)
    top.frame()  # still a valid pose
    st = state()
    st.drag(10, 0)  # drag right: look right
    assert st.head.frame()[0][0] > 0
    moved = fly(head(), 1.0, 2.0, 3.0)
    assert moved.position == pytest.approx([2.0, 4.0, 1.0])


# ---------------------------------------------------------------------------------------------
# the core on the CPU: frames, views, pick, screenshot (no display)
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def scene(default_scene):
    return default_scene


def make_core(scene, tmp_path, **kw):
    from fovray.render import Renderer
    from fovray.viewer.core import ViewerCore

    r = Renderer(scene, width=W, height=H, device="cpu", notice=None)
    st = ViewerState(W, H, r.head, gaze_targets=[(t.name, t.position) for t in scene.gaze_targets], **kw)
    return ViewerCore(r, st, shots_dir=tmp_path), st


def reference_image(scene, st):
    from fovray.render import Renderer

    r = Renderer(scene, width=W, height=H, device="cpu", notice=None, foveation=st.foveation, ipd=st.ipd)
    return r.render(head=st.head, gaze=(tuple(st.gaze[0]), tuple(st.gaze[1]))).image


@pytest.mark.slow
def test_core_frames_match_renderer_render_after_knob_changes(scene, tmp_path):
    core, st = make_core(scene, tmp_path)
    st.resize(2 * W, H)
    st.mouse(0.3 * W, 0.8 * H)
    for key in ("BRACKETLEFT", "APOSTROPHE", "PERIOD", "L", "MINUS", "N"):
        st.press(key)
    st.update(0.0)
    st.press("A")
    frame = core.step(0.5)
    assert core.presented_image().tolist() == frame.image.tolist()  # 'final' is the display, flipped back
    assert np.array_equal(frame.image, reference_image(scene, st))
    assert frame.gaze_px[0] == pytest.approx((0.3 * W, 0.2 * H))
    assert core.r.ipd == pytest.approx(0.065) and core.r.foveation.lens == "cardboard-v1"
    st.press("SPACE")
    frame = core.step(0.6)
    assert core.buffer_size() == (W, H) and np.array_equal(frame.image, reference_image(scene, st))


def test_core_views_and_pick_and_screenshot(scene, tmp_path):
    core, st = make_core(scene, tmp_path)
    core.step(0.0)
    final = core.presented_image()
    imgs = {}
    for view in ("logpolar", "depth", "normal", "eccentricity"):
        st.set_view(view)
        imgs[view] = core.presented_image()
        assert imgs[view].shape == final.shape and not np.array_equal(imgs[view], final)
    d = imgs["depth"]
    assert np.array_equal(d[..., 0], d[..., 1])  # grey
    ecc = imgs["eccentricity"]
    cy, cx = H // 2, W // 2
    assert ecc[cy, cx, 1] > ecc[cy, cx, 0]  # green at the gaze
    # F at the image centre: the world point there, which both eyes then fixate
    st.resize(2 * W, H)
    st.mouse(W / 2, H / 2)
    st.press("F")
    core.step(0.1)
    assert st.gaze_mode == "fixate" and st.fixate_point is not None
    expect = core.frame.aov("position")[H // 2, W // 2]
    assert np.linalg.norm(st.fixate_point - expect) < 0.05 * np.linalg.norm(scene.bounds[1] - scene.bounds[0])
    st.press("P")
    core.step(0.2)
    names = sorted(p.name for p in core.shots)
    assert names == ["fovray-view-0001.eccentricity.png", "fovray-view-0001.json", "fovray-view-0001.png"]
    side = json.loads((tmp_path / "fovray-view-0001.json").read_text())
    assert side["foveation"]["gaze_px"] == [list(p) for p in core.frame.gaze_px]
    assert "fovray-view-0001" in core.summary() and "gaze fixate" in core.hud_text(60.0)


def test_a_recorded_session_replays_its_head_path_and_gaze(scene, tmp_path):
    """--record-path and --record-gaze share the frames' times: the path and trace they write give
    back, at each recorded time, the head pose and gaze the viewer rendered with."""
    import argparse

    from fovray.motion.gaze import read_trace
    from fovray.motion.paths import load_path
    from fovray.viewer.app import write_recordings

    core, st = make_core(scene, tmp_path)
    st.recording, st.path_recording = [], []
    seen = []
    for k, now in enumerate((10.0, 10.05, 10.1, 10.2)):
        st.mouse((0.2 + 0.1 * k) * W, 0.5 * H)
        st.press("W")
        frame = core.step(now)
        seen.append((now - 10.0, frame.eyes[0].position.copy(), frame.gaze_px))
    args = argparse.Namespace(record_gaze=str(tmp_path / "g.csv"), record_path=str(tmp_path / "p.json"))
    write_recordings(args, st)
    path, trace = load_path(args.record_path, None), read_trace(args.record_gaze)
    r = core.r
    for k, (t, eye_pos, gaze_px) in enumerate(seen):
        assert np.allclose(r.eyes_for(path.at(t))[0].position, eye_pos, atol=1e-9)
        assert np.allclose(np.asarray(trace.at(t)), np.asarray(st.recording[k][1]), atol=1e-6)
        assert np.allclose(np.asarray(trace.at(t))[:, 0] * W, [g[0] for g in gaze_px], atol=1e-3)  # no smoothing
