"""Head paths and gaze traces (fovray.motion): interpolation, built-ins, files in and out, the
viewer's recording format, and the synthetic saccade generator. Pure numpy, no rendering."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from fovray import viewer
from fovray.display.camera import HeadPose
from fovray.errors import FovrayError
from fovray.motion import (BUILTIN_PATHS, Fixation, GazeTrace, HeadPath, Key, angular_speed_deg_s, builtin_path,
                           load_path, read_path, read_trace, saccade_trace)
from fovray.motion.paths import frame_matrix, matrix_from_quat, quat_from_matrix, slerp

BASE = HeadPose(np.array([0.5, 1.6, 3.0]), np.array([0.2, 1.1, -1.0]), np.array([0.0, 1.0, 0.0]))


def _angle(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.degrees(math.acos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def _keys():
    return [Key(0.0, np.array([0.0, 1.6, 3.0]), np.array([0.0, 1.5, 0.0]), np.array([0.0, 1.0, 0.0])),
            Key(0.7, np.array([0.4, 1.7, 2.5]), np.array([1.5, 1.2, 0.0]), np.array([0.1, 1.0, 0.0])),
            Key(1.1, np.array([1.0, 1.6, 2.2]), np.array([2.0, 1.0, 1.0]), np.array([0.0, 1.0, 0.2])),
            Key(2.5, np.array([1.2, 1.5, 1.0]), np.array([-1.0, 1.4, -2.0]), np.array([0.0, 1.0, 0.0]))]


def _same_pose(a: HeadPose, b: HeadPose, tol=1e-9):
    np.testing.assert_allclose(a.position, b.position, atol=tol)
    np.testing.assert_allclose(a.target, b.target, atol=tol)
    for x, y in zip(a.frame(), b.frame()):  # same look frame (up may differ by its forward component)
        np.testing.assert_allclose(x, y, atol=tol)


def test_path_passes_through_its_keys_and_holds_outside():
    keys = _keys()
    path = HeadPath(keys)
    for k in keys:
        _same_pose(path.at(k.t), HeadPose(k.position, k.target, k.up))
    _same_pose(path.at(-3.0), path.at(0.0))
    _same_pose(path.at(99.0), path.at(2.5))
    assert path.duration == 2.5


def test_path_velocity_is_continuous_across_keys():
    path = HeadPath(_keys())
    h = 1e-6
    for t in (0.7, 1.1):
        before = (path.at(t).position - path.at(t - h).position) / h
        after = (path.at(t + h).position - path.at(t).position) / h
        np.testing.assert_allclose(before, after, atol=1e-4)
    # between keys the position leaves the chord (a spline, not a polyline)
    mid = path.at(0.9).position
    chord = 0.5 * (_keys()[1].position + _keys()[2].position)
    assert np.linalg.norm(mid - chord) > 1e-4


def test_two_keys_move_uniformly():
    a, b = np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0])
    path = HeadPath([Key(0.0, a, a + [0, 0, -1], np.array([0, 1.0, 0])), Key(2.0, b, b + [0, 0, -1], np.array([0, 1.0, 0]))])
    np.testing.assert_allclose(path.at(0.5).position, [0.5, 0, 0], atol=1e-12)


def test_slerp_midpoint_of_a_90_degree_yaw_is_45():
    up = np.array([0.0, 1.0, 0.0])
    p = np.zeros(3)
    path = HeadPath([Key(0.0, p, np.array([0.0, 0.0, -2.0]), up), Key(1.0, p, np.array([-2.0, 0.0, 0.0]), up)])
    mid = path.at(0.5)
    f, u, _ = mid.frame()
    assert _angle(f, [0, 0, -1]) == pytest.approx(45.0, abs=1e-9)
    assert _angle(f, [-1, 0, 0]) == pytest.approx(45.0, abs=1e-9)
    np.testing.assert_allclose(u, up, atol=1e-12)  # a pure yaw keeps the head level
    assert np.linalg.norm(mid.target - mid.position) == pytest.approx(2.0)
    assert _angle(path.at(0.25).frame()[0], [0, 0, -1]) == pytest.approx(22.5, abs=1e-9)  # constant rate


def test_quaternion_round_trip_and_short_arc():
    rng = np.random.default_rng(1)
    for _ in range(20):
        f, u = rng.normal(size=3), rng.normal(size=3)
        m = frame_matrix(f, u)
        np.testing.assert_allclose(matrix_from_quat(quat_from_matrix(m)), m, atol=1e-12)
        q = quat_from_matrix(m)
        np.testing.assert_allclose(slerp(q, -q, 0.5) @ q, 1.0, atol=1e-12)  # q and -q: no turn at all


@pytest.mark.parametrize("name", BUILTIN_PATHS)
def test_builtin_paths_start_at_the_base_pose(name):
    p = builtin_path(name, BASE, scene_diag=8.0)
    _same_pose(p.at(0.0), BASE)
    assert p.duration == 2.0


def test_pan_reaches_plus_minus_15_degrees_about_the_head_up():
    p = builtin_path("pan", BASE)
    f0, u0, r0 = BASE.frame()
    yaw = []
    for t in np.linspace(0, 2, 241):
        h = p.at(t)
        f, u, _ = h.frame()
        np.testing.assert_allclose(h.position, BASE.position)
        assert abs(f @ u0) < 1e-9  # stays in the plane perpendicular to the head's up
        yaw.append(math.degrees(math.atan2(-(f @ r0), f @ f0)))
    assert max(yaw) == pytest.approx(15.0, abs=1e-6) and min(yaw) == pytest.approx(-15.0, abs=1e-6)
    assert abs(yaw[0]) < 1e-9 and abs(yaw[-1]) < 1e-6


def test_orbit_keeps_the_target_and_its_distance():
    p = builtin_path("orbit", BASE)
    d0 = np.linalg.norm(BASE.target - BASE.position)
    for t in (0.3, 1.0, 2.0):
        h = p.at(t)
        np.testing.assert_allclose(h.target, BASE.target, atol=1e-9)
        assert np.linalg.norm(h.position - BASE.target) == pytest.approx(d0, rel=1e-9)
    off0, off1 = BASE.position - BASE.target, p.at(2.0).position - BASE.target
    horiz = lambda v: v - v[1] * np.array([0, 1.0, 0])  # noqa: E731
    assert _angle(horiz(off0), horiz(off1)) == pytest.approx(30.0, abs=1e-6)


def test_walk_moves_forward_at_walking_speed_and_scales_down_small_scenes():
    p = builtin_path("walk", BASE, scene_diag=20.0)
    f, _, _ = BASE.frame()
    ground = f - f[1] * np.array([0, 1.0, 0])
    ground /= np.linalg.norm(ground)
    step = p.at(2.0).position - BASE.position  # a whole number of bobs: back at head height
    np.testing.assert_allclose(step, 2.4 * ground, atol=1e-9)
    assert abs(p.at(0.125).position[1] - BASE.position[1]) == pytest.approx(0.02, abs=1e-9)
    small = builtin_path("walk", BASE, scene_diag=1.0)
    np.testing.assert_allclose(small.at(2.0).position - BASE.position, 0.24 * ground, atol=1e-9)


def test_json_path_round_trips(tmp_path):
    path = HeadPath(_keys())
    f = tmp_path / "p.json"
    path.save(f)
    back = read_path(f)
    for t in np.linspace(-0.5, 3.0, 29):
        _same_pose(back.at(t), path.at(t), tol=1e-12)
    # the bare list is accepted too
    g = tmp_path / "bare.json"
    g.write_text(json.dumps(path.to_json()["keys"]))
    _same_pose(read_path(g).at(1.3), path.at(1.3), tol=1e-12)
    assert load_path(str(f), None).duration == 2.5


GOOD_KEY = '{"t": 0, "position": [0, 0, 0], "target": [0, 0, -1], "up": [0, 1, 0]}'


@pytest.mark.parametrize("second, expect", [
    ('{"t": 0, "position": [0, 0, 0], "target": [0, 0, -1], "up": [0, 1, 0]}', "key 1 (line 3): t 0 does not increase"),
    ('{"t": 1, "position": [0, 0, 0], "target": [0, 0, -1], "up": [0, 0, 2]}', "key 1 (line 3): up [0, 0, 2] is parallel"),
    ('{"t": 1, "position": [0, 0, 0], "target": [0, 0, -1]}', "key 1 (line 3): missing up"),
    ('{"t": 1, "position": [0, 0], "target": [0, 0, -1], "up": [0, 1, 0]}', "key 1 (line 3): position [0, 0] is not usable"),
    ('{"t": NaN, "position": [0, 0, 0], "target": [0, 0, -1], "up": [0, 1, 0]}', "key 1 (line 3): t nan is not usable"),
    ('{"t": 1, "position": [0, 0, 1e999], "target": [0, 0, -1], "up": [0, 1, 0]}', "key 1 (line 3): position"),
    ('{"t": 1, "position": [0, 0, -1], "target": [0, 0, -1], "up": [0, 1, 0]}', "key 1 (line 3): target [0, 0, -1] equals"),
    ('{"t": 1 "position": [0, 0, 0]}', "line 3 column 10: not JSON"),
    ('{"t": 1' + "0" * 400 + ', "position": [0, 0, 0], "target": [0, 0, -1], "up": [0, 1, 0]}', "key 1 (line 3): t 1000"),
    ('{"t": 1, "position": [0, 0, true], "target": [0, 0, -1], "up": [0, 1, 0]}', "key 1 (line 3): position [0, 0, true]"),
])
def test_bad_path_files_give_one_line_naming_the_key_and_line(tmp_path, second, expect):
    f = tmp_path / "bad.json"
    f.write_text('{"keys": [\n ' + GOOD_KEY + ',\n ' + second + '\n]}\n')
    with pytest.raises(FovrayError) as e:
        read_path(f)
    msg = str(e.value)
    assert "\n" not in msg and str(f) in msg and expect in msg, msg


def test_recorded_poses_replay_exactly_at_their_times(tmp_path):
    rows = [(0.011 * i, viewer.turn(viewer.fly(BASE, 0.01 * i, 0.0, 0.0), 0.5 * i, 0.1 * i)) for i in range(30)]
    f = tmp_path / "rec.json"
    HeadPath.from_poses(rows).save(f)
    back = read_path(f)
    for t, h in rows:
        _same_pose(back.at(t), h, tol=1e-9)


def test_head_path_api_checks_its_keys():
    good = _keys()
    bad = [good[0], Key(1.0, good[1].position, good[1].target, np.array([np.nan, 1.0, 0.0]))]
    with pytest.raises(FovrayError, match=r"key 1: up \[NaN, 1.0, 0.0\] is not usable"):
        HeadPath(bad)
    with pytest.raises(FovrayError, match="key 1: t 0.0 does not increase"):
        HeadPath([good[0], good[0]])
    with pytest.raises(FovrayError, match="has no keys"):
        HeadPath([])
    with pytest.raises(FovrayError, match="time nan"):
        HeadPath(good).at(float("nan"))


def test_bad_path_specs(tmp_path):
    with pytest.raises(FovrayError, match="neither a built-in nor a file"):
        load_path("spin", BASE)
    with pytest.raises(FovrayError, match="not a regular file"):
        load_path(str(tmp_path), BASE)
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    with pytest.raises(FovrayError, match="not a regular file"):  # must not block on the FIFO
        read_path(fifo)
    b = tmp_path / "bin.json"
    b.write_bytes(b'{"keys": [\n\x00\x01]}')
    with pytest.raises(FovrayError, match="line 2: a NUL byte"):
        read_path(b)
    e = tmp_path / "empty.json"
    e.write_text('{"keys": []}')
    with pytest.raises(FovrayError, match="at least one key"):
        read_path(e)
    huge = tmp_path / "huge.json"
    huge.write_text('[{"t": ' + "9" * 5000 + "}]")
    with pytest.raises(FovrayError, match="not usable JSON"):
        read_path(huge)
    with pytest.raises(FovrayError, match="scene has none"):
        load_path("pan", None)


# ---- gaze ---------------------------------------------------------------------------------------


def test_viewer_recording_round_trips(tmp_path):
    rng = np.random.default_rng(4)
    rows = [(0.011 * i, rng.uniform(0, 1, size=(2, 2))) for i in range(50)]
    f = tmp_path / "rec.csv"
    viewer.write_gaze_trace(f, rows)
    tr = read_trace(f)
    np.testing.assert_allclose(tr.times, [t for t, _ in rows], atol=1e-6)
    np.testing.assert_allclose(tr.gaze, np.array([g for _, g in rows]), atol=1e-6)
    # and what we write, the viewer reads back
    g = tmp_path / "mine.csv"
    tr.save(g)
    v = viewer.GazeTrace.load(g)
    np.testing.assert_allclose(v.gaze, tr.gaze, atol=1e-6)


def test_trace_interpolates_linearly_and_accepts_three_columns(tmp_path):
    f = tmp_path / "g.csv"
    f.write_text("# a comment\nt,x,y\n0.0,0.2,0.4\n1.0,0.6,0.8\n")
    tr = read_trace(f)
    (xl, yl), (xr, yr) = tr.at(0.25)
    assert (xl, yl) == pytest.approx((0.3, 0.5)) and (xr, yr) == pytest.approx((0.3, 0.5))
    assert tr.at(-1.0) == ((0.2, 0.4), (0.2, 0.4)) and tr.at(5.0)[1] == pytest.approx((0.6, 0.8))
    h = tmp_path / "nohead.csv"
    h.write_text("0,0.1,0.2,0.3,0.4\n0.5,0.5,0.6,0.7,0.8\n")
    assert read_trace(h).at(0.25)[1] == pytest.approx((0.5, 0.6))
    assert read_trace(h).render_kwargs(0.0) == {"gaze": ((0.1, 0.2), (0.3, 0.4))}


@pytest.mark.parametrize("body, expect", [
    ("t,x,y\n0,0.5,0.5\n0.1,0.5\n", "line 3: 2 columns"),
    ("t,x,y\n0,0.5,0.5\n0.1,0.5,0.5,0.5,0.5\n", "line 3: 5 columns, earlier rows have 3"),
    ("t,x,y\n0,0.5,0.5\n0.1,abc,0.5\n", "line 3: 'abc' is not a number"),
    ("t,x,y\n0,0.5,0.5\n0.1,nan,0.5\n", "line 3: 'nan' is not finite"),
    ("t,x,y\n0,0.5,0.5\n0.1,1.5,0.5\n", "line 3: gaze 1.5 is off the display"),
    ("t,x,y\n0,0.5,0.5\n0,0.4,0.5\n", "line 3: time 0 s does not increase"),
    ("t,x,y\n", "has no samples"),
])
def test_bad_traces_give_one_line_naming_the_line(tmp_path, body, expect):
    f = tmp_path / "bad.csv"
    f.write_text(body)
    with pytest.raises(FovrayError) as e:
        read_trace(f)
    msg = str(e.value)
    assert "\n" not in msg and str(f) in msg and expect in msg, msg


def test_binary_trace_is_refused_naming_the_line(tmp_path):
    f = tmp_path / "bin.csv"
    f.write_bytes(b"t,x,y\n0,0.5,0.5\n\x89PNG\xff\xfe\n")
    with pytest.raises(FovrayError, match=r"line 3: byte 0x89 is not UTF-8"):
        read_trace(f)


def test_fixation_source_returns_the_point():
    fx = Fixation([1.0, 2.0, 3.0])
    assert fx.render_kwargs(0.7) == {"fixate": (1.0, 2.0, 3.0)}
    with pytest.raises(FovrayError):
        Fixation([1.0, float("nan"), 0.0])
    from fovray.scene import load_scene

    scene = load_scene(None)  # the built-in room and its gaze targets
    vase = Fixation.on_target(scene, "red_vase_top")
    assert vase.render_kwargs(0.0)["fixate"] == pytest.approx(scene.gaze_target("red_vase_top").position)
    with pytest.raises(FovrayError, match="unknown gaze target"):
        Fixation.on_target(scene, "sofa")


# ---- saccades -----------------------------------------------------------------------------------

EYE = dict(vfov_deg=90.0, width=64, height=48)


def test_saccades_are_deterministic_per_seed():
    a, b = saccade_trace(7, 2.0, **EYE), saccade_trace(7, 2.0, **EYE)
    np.testing.assert_array_equal(a.gaze, b.gaze)
    assert not np.array_equal(a.gaze, saccade_trace(8, 2.0, **EYE).gaze)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_saccade_timing_and_speed(seed):
    tr = saccade_trace(seed, 3.0, **EYE)
    fix = [e for e in tr.events if e["kind"] == "fixation"]
    sac = [e for e in tr.events if e["kind"] == "saccade"]
    assert len(sac) >= 5
    for e in fix:
        if not e["truncated"]:
            assert 0.2 <= e["t1"] - e["t0"] <= 0.4
    for e in sac:
        assert 2.0 - 1e-9 <= e["amplitude_deg"] <= 12.0 + 1e-9 or e["amplitude_deg"] < 2.0  # fallback jumps may be short
    # measured from the samples themselves, through the eye's projection
    speed = angular_speed_deg_s(tr, **EYE)
    assert speed.max() <= 300.0 + 1e-6
    assert speed.max() > 150.0  # there are real saccades in it
    # during fixations the eye only drifts
    t = tr.times[:-1]
    for e in fix:
        inside = (t >= e["t0"] + 1e-3) & (t < e["t1"] - 1e-3)
        assert speed[inside].max(initial=0.0) <= 0.3 + 1e-6
    assert tr.gaze.min() >= 0.0 and tr.gaze.max() <= 1.0


def test_saccade_trace_writes_and_reads_back(tmp_path):
    tr = saccade_trace(5, 1.0, **EYE)
    f = tmp_path / "s.csv"
    tr.save(f)
    back = read_trace(f)
    np.testing.assert_allclose(back.gaze, tr.gaze, atol=1e-6)
    assert angular_speed_deg_s(back, **EYE).max() <= 300.0 * 1.01  # six decimals in the file


def test_gaze_trace_api_checks():
    with pytest.raises(FovrayError):
        GazeTrace([0.0, 0.0], [[0.5, 0.5], [0.5, 0.5]])
    with pytest.raises(FovrayError, match=r"shape \(2, 3\)"):
        GazeTrace([0.0, 1.0], [[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    with pytest.raises(FovrayError, match="off|0..1"):
        GazeTrace([0.0, 1.0], [[0.5, 0.5], [0.5, 1.5]])
    np.testing.assert_allclose(GazeTrace([0.0, 1.0], [[0.2, 0.4], [0.6, 0.8]]).at(0.5), [[0.4, 0.6], [0.4, 0.6]])
    with pytest.raises(FovrayError):
        saccade_trace(1, -1.0, **EYE)
