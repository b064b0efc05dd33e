"""Temporal quality (fovray.temporal): the clip metrics against hand-computed values on synthetic
clips, and the motion sweep on a tiny analytic scene (32 x 24 per eye, 6 frames, 4 spp)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from analytic_scenes import box, grey, make_scene, quad, renderer
from fovray.errors import FovrayError
from fovray.motion import FixedGaze, builtin_path
from fovray.display.pinhole import Intrinsics
from fovray.render import Foveation
from fovray.scene import Light
from fovray.temporal import (BAND_NAMES, OUTPUT_NAMES, ClipErrors, eccentricity_map, run_motion_sweep,
                             write_motion_sweep)
from fovray.temporal.clip_metrics import band_index

K = Intrinsics.symmetric(90.0, 32, 24)
GAZE = (16.0, 12.0)


def _clip(n=6, seed=0):
    rng = np.random.default_rng(seed)
    return rng.integers(20, 200, size=(n, 24, 32, 3), dtype=np.uint8)


def test_eccentricity_is_the_angle_from_the_gaze_ray():
    ecc = eccentricity_map(K, GAZE)
    x, y = np.meshgrid(np.arange(32) + 0.5, np.arange(24) + 0.5)
    a, b = (x - K.cx) / K.fx, (y - K.cy) / K.fy
    assert np.allclose(ecc, np.degrees(np.arctan(np.hypot(a, b))), atol=1e-9)
    # off-axis gaze: the angle between two rays, by the dot product
    ecc2 = eccentricity_map(K, (4.5, 20.5))
    d = np.stack([a, -b, np.ones_like(a)], -1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    g = np.array([(4.5 - K.cx) / K.fx, -(20.5 - K.cy) / K.fy, 1.0])
    g /= np.linalg.norm(g)
    assert np.allclose(ecc2, np.degrees(np.arccos(np.clip(d @ g, -1, 1))), atol=1e-6)
    assert ecc2[20, 4] < 1e-6


def test_a_clip_identical_to_the_ground_truth_has_no_error():
    gt, ecc = _clip(), eccentricity_map(K, GAZE)
    e = ClipErrors()
    for f in gt:
        e.add(f, f, ecc)
    q = e.result()
    assert q["frames"] == 6 and q["fovea_psnr"] == math.inf
    for kind in ("temporal", "added_flicker", "static"):
        assert all(q[kind][b] == 0.0 for b in BAND_NAMES if q[kind][b] is not None)
        assert q[kind]["10_20"] == 0.0 and q[kind]["beyond_10"] == 0.0


def test_a_flickering_band_has_error_only_there_of_its_known_size():
    gt, ecc = _clip(), eccentricity_map(K, GAZE)
    band = band_index(ecc)
    inside = band == BAND_NAMES.index("10_20")
    a = 12
    e = ClipErrors()
    for t, f in enumerate(gt):
        test = f.copy()
        test[inside] += np.uint8(a * (t % 2))  # +a on odd frames only: every frame-to-frame change is +-a
        e.add(test, f, ecc)
    q = e.result()
    assert q["temporal"]["10_20"] == pytest.approx(a)
    assert q["static"]["10_20"] == pytest.approx(a * 3 / 6)  # three of six frames are off by a
    for b in BAND_NAMES:
        if b != "10_20" and q["temporal"][b] is not None:
            assert q["temporal"][b] == 0.0 and q["static"][b] == 0.0
    counts = np.bincount(band.ravel(), minlength=5)
    assert q["temporal"]["beyond_10"] == pytest.approx(a * counts[2] / counts[2:].sum())
    assert q["fovea_psnr"] == math.inf


def test_added_flicker_counts_change_the_ground_truth_lacks_and_not_change_the_clip_misses():
    gt, ecc = _clip(), eccentricity_map(K, GAZE)
    still = np.repeat(gt[:1], len(gt), axis=0)
    inside = band_index(ecc) == BAND_NAMES.index("10_20")
    a = 12
    # a still ground truth, and a clip that toggles by a in one band: every change is flicker
    toggling = ClipErrors()
    for t, f in enumerate(still):
        test = f.copy()
        test[inside] += np.uint8(a * (t % 2))
        toggling.add(test, f, ecc)
    q = toggling.result()
    assert q["added_flicker"]["10_20"] == pytest.approx(a) and q["temporal"]["10_20"] == pytest.approx(a)
    assert all(q["added_flicker"][b] in (0.0, None) for b in BAND_NAMES if b != "10_20")
    # a frozen clip of a changing ground truth: it misses every change (temporal error) and adds none
    frozen = ClipErrors()
    for f in gt:
        frozen.add(gt[0], f, ecc)
    q = frozen.result()
    expected = np.abs(np.diff(gt.astype(np.int16), axis=0)).mean(axis=-1)[:, inside].mean()
    assert q["temporal"]["10_20"] == pytest.approx(expected) and expected > 10
    assert all(q["added_flicker"][b] in (0.0, None) for b in (*BAND_NAMES, "beyond_10"))


def test_a_steady_offset_in_the_fovea_is_static_error_not_flicker():
    gt, ecc = _clip(), eccentricity_map(K, GAZE)
    fovea = ecc <= 5.0
    e = ClipErrors(fovea_deg=5.0)
    for f in gt:
        test = f.copy()
        test[fovea] += np.uint8(5)
        e.add(test, f, ecc)
    q = e.result()
    assert q["temporal"]["0_5"] == 0.0 and q["static"]["0_5"] == pytest.approx(5.0)
    assert q["fovea_psnr"] == pytest.approx(20 * math.log10(255 / 5))


def test_invalid_pixels_count_nowhere_and_bad_frames_are_one_line_errors():
    gt, ecc = _clip(), eccentricity_map(K, GAZE)
    valid = np.ones(ecc.shape, bool)
    valid[:, :4] = False
    e = ClipErrors()
    for f in gt:
        test = f.copy()
        test[:, :4] = 0  # wrong only where nothing counts
        e.add(test, f, ecc, valid)
    q = e.result()
    assert all(v in (0.0, None) for v in q["static"].values())
    with pytest.raises(FovrayError, match="uint8"):
        e.add(gt[0].astype(np.float32), gt[0], ecc)
    with pytest.raises(FovrayError, match="same"):
        e.add(gt[0], gt[0], ecc[:, :8])
    with pytest.raises(FovrayError, match="fovea_deg"):
        ClipErrors(fovea_deg=0)


# ---- the sweep on a tiny scene ------------------------------------------------------------------


def _scene():
    v, i, uv = quad((0.0, 0.0, -4.0), (3.0, 0, 0), (0, 3.0, 0))
    bv, bi, buv = box((-0.4, -0.4, -2.4), (0.4, 0.4, -1.6))
    return make_scene([(v, i, uv, 0), (bv, bi, buv, 1)], [grey("wall", 0.3), grey("box", 0.9)],
                      [Light("directional", (1.0, 1.0, 1.0), direction=(0.3, -0.2, -1.0))])


def _tiny(**kw):
    return renderer(_scene(), 32, 24, foveation=Foveation(ratio=0.5), **kw)


def test_the_sweep_writes_its_files_with_a_row_per_setting(tmp_path):
    r = _tiny()
    path = builtin_path("pan", r.head)
    res = run_motion_sweep(r, path, FixedGaze(None), ratios=(0.5,), frames=6, fps=30.0, gt_spp=4, jod_eyes=())
    labels = [row["setting"] for row in res["rows"]]
    assert labels == ["full", "full + TAA", "ratio 0.5", "ratio 0.5 + TAA"]
    assert [row["taa"] for row in res["rows"]] == [False, True, False, True]
    assert all(row["frames"] == 6 and row["rays_primary"] > 0 and row["ms_per_frame"] > 0 for row in res["rows"])
    assert res["rows"][2]["rays_primary"] < res["rows"][0]["rays_primary"]  # foveated traces fewer
    assert [row["history_resets"] for row in res["rows"]] == [None, 0, None, 0]  # a fixed gaze: no saccade
    assert res["header"]["jod_skipped"] and res["ground_truth"]["spp"] == 4
    assert r.foveation.ratio == 0.5 and r.foveation.enabled  # the renderer's settings are restored
    out = tmp_path / "motion"
    written = write_motion_sweep(res, out)
    assert sorted(p.name for p in written) == sorted(OUTPUT_NAMES)
    rows = list(csv.DictReader((out / "motion_sweep.csv").open()))
    assert [row["setting"] for row in rows] == labels
    assert float(rows[0]["temporal_10_20"]) == pytest.approx(res["rows"][0]["temporal_10_20"])
    doc = json.loads((out / "motion_sweep.json").read_text())
    assert len(doc["rows"]) == 4 and doc["header"]["frames"] == 6
    write_motion_sweep(res, out)  # a second set replaces the first
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_NAMES)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp folder left
    (out / "notes.txt").write_text("mine")
    with pytest.raises(FovrayError, match="notes.txt"):
        write_motion_sweep(res, out)
    assert (out / "notes.txt").read_text() == "mine"


def test_a_still_head_without_taa_flickers_exactly_as_the_ground_truth_does():
    still = builtin_path("still", _tiny().head)
    res = run_motion_sweep(_tiny(), still, FixedGaze(None), ratios=(), frames=6, fps=30.0, gt_spp=1, jod_eyes=())
    full = res["rows"][0]
    assert full["setting"] == "full"
    assert all(full[f"temporal_{b}"] in (0.0, None) for b in BAND_NAMES)
    assert all(full[f"static_{b}"] in (0.0, None) for b in BAND_NAMES)
    # a 4-spp ground truth changes its sample positions every frame: its own flicker is the error
    r = _tiny()
    res = run_motion_sweep(r, still, FixedGaze(None), ratios=(), frames=6, fps=30.0, gt_spp=4, jod_eyes=())
    ref = _tiny()
    with ref.settings(foveation=Foveation(enabled=False), spp=4):
        ref.render(head=still.at(0.0))  # the sweep's untimed first frame
        ref.reset_history()  # a clip starts its sample sequence afresh, whatever came before it
        gt = [ref.render(head=still.at(i / 30.0)).image.astype(np.int16) for i in range(6)]
        eyes, gaze = ref.eyes_for(still.at(0.0)), ref.gaze_pixels(ref.eyes_for(still.at(0.0)))
    ecc = np.concatenate([eccentricity_map(e.k, g) for e, g in zip(eyes, gaze)], axis=1)
    band = band_index(ecc)
    flicker = np.mean([np.abs(b - a).mean(axis=2) for a, b in zip(gt, gt[1:])], axis=0)
    assert np.abs(np.diff(gt, axis=0)).max() > 0  # the test means something: the ground truth flickers
    for k, b in enumerate(BAND_NAMES):
        if (band == k).any():
            assert res["rows"][0][f"temporal_{b}"] == pytest.approx(flicker[band == k].mean(), abs=1e-9)


def test_each_taa_row_counts_the_saccades_that_reset_its_history():
    from fovray.motion import GazeTrace

    r = _tiny()
    still = builtin_path("still", r.head)
    # the gaze jumps 0.4 of the display's width (far above the 2 deg threshold) once, at frame 3
    t = np.arange(6) / 30.0
    g = np.where((t < 0.09)[:, None, None], 0.3, 0.7) * np.ones((6, 2, 2))
    g[..., 1] = 0.5
    res = run_motion_sweep(r, still, GazeTrace(t, g), ratios=(0.5,), frames=6, fps=30.0, gt_spp=1, jod_eyes=())
    assert [row["history_resets"] for row in res["rows"]] == [None, 1, None, 1]


def test_bad_sweep_arguments_are_one_line_errors(tmp_path):
    r = _tiny()
    path = builtin_path("still", r.head)
    for kw, match in (({"frames": 1}, "frames"), ({"gt_spp": 0}, "spp"), ({"fps": 0.0}, "fps"),
                      ({"jod_eyes": ("middle",)}, "middle"), ({"fovea_deg": -1.0}, "fovea_deg")):
        with pytest.raises(FovrayError, match=match):
            run_motion_sweep(r, path, FixedGaze(None), ratios=(), **{"frames": 2, **kw})
    (tmp_path / "f").write_text("x")
    with pytest.raises(FovrayError, match="is a file"):
        write_motion_sweep({"rows": []}, tmp_path / "f")


def test_video_jod_is_ten_for_the_ground_truth_itself_and_lower_for_a_flickering_clip():
    pytest.importorskip("pyfvvdp", reason="FovVideoVDP is optional: pip install 'fovray[jod]'")
    from fovray.temporal import video_jod

    rng = np.random.default_rng(1)
    gt = np.repeat(rng.integers(40, 200, size=(1, 48, 64, 3), dtype=np.uint8), 6, axis=0)
    fix = np.tile([32.0, 24.0], (6, 1))
    assert video_jod(gt, gt, fix, 90.0, 60.0) == pytest.approx(10.0, abs=1e-3)
    flicker = gt.copy()
    flicker[1::2] = np.clip(flicker[1::2].astype(int) + 30, 0, 255).astype(np.uint8)
    assert video_jod(gt, flicker, fix, 90.0, 60.0) < 9.5
    with pytest.raises(FovrayError, match="fixation"):
        video_jod(gt, gt, fix[:3], 90.0, 60.0)


def test_motion_arguments_parse_and_bad_values_are_one_line_errors():
    import argparse

    from fovray.motion import Fixation, GazeTrace
    from fovray.temporal import add_motion_arguments, gaze_source, parse_jod_eyes
    from fovray.temporal.options import parse_ratios

    p = argparse.ArgumentParser()
    p.add_argument("--fixate")
    p.add_argument("--gaze")
    add_motion_arguments(p)
    a = p.parse_args(["--motion", "pan", "--saccades", "3", "--motion-frames", "4", "--jod-eyes", "left"])
    assert (a.motion, a.saccades, a.motion_frames, a.gt_spp, a.fps) == ("pan", 3, 4, 16, 90.0)
    assert parse_jod_eyes(a.jod_eyes) == ("left",) and parse_jod_eyes("none") == ()
    r = _tiny()
    assert isinstance(gaze_source(a, r.scene, r, 0.5), GazeTrace)
    a.saccades, a.fixate = None, "0,0,-4"
    assert isinstance(gaze_source(a, r.scene, r, 0.5), Fixation)
    a.gaze = "0.5,0.5"
    with pytest.raises(FovrayError, match="--fixate and --gaze"):
        gaze_source(a, r.scene, r, 0.5)
    for bad, fn, match in (("left,left", parse_jod_eyes, "jod-eyes"), ("0.5,2", parse_ratios, "'2'"),
                           ("0.5,0.5", parse_ratios, "twice")):
        with pytest.raises(FovrayError, match=match):
            fn(bad)


def test_the_entry_point_writes_the_set_and_bad_input_is_one_line(tmp_path, capsys):
    from fovray.temporal.__main__ import main

    out = tmp_path / "m"
    args = ["default", "--width", "16", "--height", "12", "--device", "cpu", "--motion", "still",
            "--motion-frames", "2", "--gt-spp", "2", "--ratios", "0.5", "--jod-eyes", "none", "--no-progress"]
    assert main(args + ["--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_NAMES)
    assert "ratio 0.5 + TAA" in capsys.readouterr().out
    assert main(args + ["--out", str(tmp_path / "n"), "--gt-spp", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "spp 0" in err[0]
    assert not (tmp_path / "n").exists()


def test_fovray_sweep_motion_writes_the_temporal_table(tmp_path, capsys):
    from fovray.cli import main

    out = tmp_path / "sw"
    code = main(["sweep", "--motion", "pan", "--width", "24", "--height", "16", "--device", "cpu", "--ratios", "0.5",
                 "--motion-frames", "3", "--gt-spp", "2", "--jod-eyes", "none", "--out", str(out)])  # with its progress bar
    assert code == 0, capsys.readouterr().err
    rows = (out / "motion" / "motion_sweep.csv").read_text().splitlines()
    assert len(rows) == 1 + 4  # full and ratio 0.5, each with TAA on and off
    assert main(["sweep", "--motion", "pan", "--workers", "2", "--width", "24", "--device", "cpu",
                 "--out", str(tmp_path / "x")]) == 2
