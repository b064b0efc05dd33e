"""`fovray video` on the built-in room (CPU, 32x24 per eye, a few frames): the MP4 decodes back,
the sidecar matches the head path and gaze, --reference and --frames-dir, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from fovray import viewer
from fovray.display.camera import HeadPose, stereo_eyes
from fovray.cli import main
from fovray.motion import builtin_path, read_trace
from fovray.render.taa import jitter_sequence
from fovray.scene import load_scene

iio = pytest.importorskip("imageio.v2", reason="imageio not installed (pip install 'fovray[video]')")
pytest.importorskip("imageio_ffmpeg", reason="imageio-ffmpeg not installed (pip install 'fovray[video]')")

W, H, N = 32, 24, 4
SIZE = ["--width", str(W), "--height", str(H), "--no-progress"]
RECORD_KEYS = {"frame", "t", "foveated", "head", "gaze_px", "fixate", "rays", "ms", "timings_ms", "taa"}


def _decode(path):
    with iio.get_reader(path, format="FFMPEG") as r:
        meta = r.get_meta_data()
        frames = [np.asarray(f) for f in r]
    return meta, frames


def _lines(path):
    return [json.loads(x) for x in path.read_text().splitlines()]


def _errors(err: str) -> list[str]:
    assert "Traceback" not in err
    return [x for x in err.splitlines() if x.startswith("fovray: error:")]


@pytest.fixture(scope="module")
def pan_clip(tmp_path_factory):
    d = tmp_path_factory.mktemp("pan")
    frames = d / "frames"
    frames.mkdir()
    rc = main(["video", *SIZE, "--path", "pan", "--saccades", "3", "--frames", str(N), "--fps", "30",
               "--out", str(d / "clip.mp4"), "--reference", "--frames-dir", str(frames), "--crf", "0"])
    return rc, d, frames


def test_video_writes_n_frames_that_decode_back(pan_clip):
    rc, d, frames = pan_clip
    assert rc == 0
    meta, decoded = _decode(d / "clip.mp4")
    assert len(decoded) == N
    assert all(f.shape == (H, 2 * W, 3) for f in decoded)
    assert meta["fps"] == pytest.approx(30.0)
    assert meta["codec"].startswith("h264")
    # the frames are the rendered ones (H.264 at crf 0, less the chroma subsampling of yuv420p)
    for i, f in enumerate(decoded):
        png = np.asarray(Image.open(frames / f"frame_{i:04d}.png"))
        assert png.shape == f.shape
        assert np.abs(png.astype(int) - f.astype(int)).mean() < 6.0
    assert not np.array_equal(decoded[0], decoded[-1])  # the head pans
    assert not list(d.glob(".*tmp*"))  # no temporary file left behind


def test_sidecar_has_one_line_per_frame_matching_path_and_gaze(pan_clip):
    rc, d, _ = pan_clip
    recs = _lines(d / "clip.jsonl")
    assert [r["frame"] for r in recs] == list(range(N))
    scene = load_scene(None)
    path = builtin_path("pan", HeadPose.from_spec(scene.camera), None)
    for r in recs:
        assert set(r) == RECORD_KEYS
        assert r["foveated"] is True and r["fixate"] is None
        assert r["t"] == pytest.approx(r["frame"] / 30.0)
        want = path.at(r["t"])
        np.testing.assert_allclose(r["head"]["position"], want.position, atol=1e-9)
        np.testing.assert_allclose(r["head"]["target"], want.target, atol=1e-9)
        assert r["rays"]["primary"] > 0 and r["ms"] > 0
        assert len(r["gaze_px"]) == 2
        # TAA as applied: the clip's own jitter sequence from its first frame, history after it
        np.testing.assert_allclose(r["taa"]["jitter"], jitter_sequence(16)[r["frame"] % 16])
        assert 0.0 <= r["taa"]["motion_fade"] <= 1.0
    assert recs[0]["taa"]["history"] is False and recs[1]["taa"]["history"] is True


def test_reference_writes_the_full_resolution_clip_beside_it(pan_clip):
    rc, d, frames = pan_clip
    meta, decoded = _decode(d / "clip.full.mp4")
    assert len(decoded) == N and decoded[0].shape == (H, 2 * W, 3)
    full, fov = _lines(d / "clip.full.jsonl"), _lines(d / "clip.jsonl")
    assert len(full) == N
    for a, b in zip(full, fov):
        assert a["foveated"] is False
        assert a["rays"]["primary"] == 2 * W * H  # one ray per display pixel
        assert a["head"] == b["head"] and a["gaze_px"] == b["gaze_px"]  # same path and gaze
    assert len(list(frames.glob("full_*.png"))) == N


def test_replays_the_viewers_gaze_recording(tmp_path):
    rows = [(0.0, [[0.3, 0.4], [0.35, 0.4]]), (0.1, [[0.7, 0.6], [0.75, 0.6]])]
    rec = tmp_path / "rec.csv"
    viewer.write_gaze_trace(rec, rows)
    out = tmp_path / "g.mp4"
    assert main(["video", *SIZE, "--gaze-trace", str(rec), "--frames", "3", "--fps", "20", "--out", str(out)]) == 0
    trace = read_trace(rec)
    for r in _lines(out.with_suffix(".jsonl")):
        (xl, yl), (xr, yr) = trace.at(r["t"])
        np.testing.assert_allclose(r["gaze_px"], [[xl * W, yl * H], [xr * W, yr * H]], atol=1e-6)
    assert len(_decode(out)[1]) == 3


def test_fixation_follows_the_point_as_the_head_moves(tmp_path):
    out = tmp_path / "f.mp4"
    assert main(["video", *SIZE, "--path", "orbit", "--fixate", "red_vase_top", "--frames", "3", "--fps", "2",
                 "--out", str(out)]) == 0
    scene = load_scene(None)
    point = scene.gaze_target("red_vase_top").position
    recs = _lines(out.with_suffix(".jsonl"))
    for r in recs:
        head = HeadPose(*(np.array(r["head"][k]) for k in ("position", "target", "up")))
        eyes = stereo_eyes(head, 0.063, scene.camera.vfov_deg, W, H)
        np.testing.assert_allclose(r["gaze_px"], [e.project(point)[:2] for e in eyes], atol=1e-4)
        assert r["fixate"] == pytest.approx(list(point))
    assert recs[0]["gaze_px"] != recs[-1]["gaze_px"]


def test_default_frame_count_covers_the_path(tmp_path):
    out = tmp_path / "d.mp4"
    assert main(["video", *SIZE, "--path", "pan", "--fps", "2", "--out", str(out)]) == 0
    assert len(_lines(out.with_suffix(".jsonl"))) == 4  # 2 s at 2 fps, the loop's end not repeated


@pytest.mark.parametrize("body, expect", [
    ('{"keys": [\n{"t": 0, "position": [0, 1, 0], "target": [0, 1, -1], "up": [0, 1, 0]},\n'
     '{"t": 0, "position": [0, 1, 0], "target": [0, 1, -1], "up": [0, 1, 0]}]}', "key 1 (line 3): t 0 does not increase"),
    ('{"keys": [\n{"t": 0, "position": [0, 1, 0]\n', "line 3 column 1: not JSON"),
])
def test_bad_path_file_exits_2_with_one_line(tmp_path, capsys, body, expect):
    f = tmp_path / "bad.json"
    f.write_text(body)
    out = tmp_path / "x.mp4"
    assert main(["video", *SIZE, "--path", str(f), "--out", str(out)]) == 2
    err = _errors(capsys.readouterr().err)
    assert len(err) == 1 and str(f) in err[0] and expect in err[0], err
    assert list(tmp_path.iterdir()) == [f]


def test_bad_trace_file_exits_2_with_one_line(tmp_path, capsys):
    f = tmp_path / "bad.csv"
    f.write_text("time,xl,yl,xr,yr\n0,0.5,0.5,0.5,0.5\n0.1,0.5,0.5,0.5,2\n")
    assert main(["video", *SIZE, "--gaze-trace", str(f), "--out", str(tmp_path / "x.mp4")]) == 2
    err = _errors(capsys.readouterr().err)
    assert len(err) == 1 and str(f) in err[0] and "line 3" in err[0] and "gaze 2" in err[0], err
    assert list(tmp_path.iterdir()) == [f]


@pytest.mark.parametrize("extra, expect", [
    (["--out", "x.png"], "allowed a name ending in .mp4"),
    (["--out", "missing/x.mp4"], "output folder 'missing' does not exist"),
    (["--out", "x.mp4", "--frames-dir", "nope"], "frames folder 'nope' does not exist"),
    (["--out", "x.mp4", "--frames", "0"], "frames 0 is out of range"),
    (["--out", "x.mp4", "--fps", "nan"], "fps nan is out of range"),
    (["--out", "x.mp4", "--saccades", "1", "--gaze", "0.5,0.5"], "--saccades and --gaze are not usable together"),
    (["--out", "x.mp4", "--path", "spin"], "head path 'spin' is neither a built-in nor a file"),
    (["--out", "x.mp4", "--height", "25"], "height 25 per eye is odd"),
    (["--out", "x.mp4", "--fixate", "9,9,9", "--path", "pan"], "fixation point"),
])
def test_bad_arguments_exit_2_before_writing(tmp_path, monkeypatch, capsys, extra, expect):
    monkeypatch.chdir(tmp_path)
    assert main(["video", *SIZE, *extra]) == 2
    err = _errors(capsys.readouterr().err)
    assert len(err) == 1 and expect in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_out_that_is_a_folder_is_refused(tmp_path, capsys):
    (tmp_path / "x.mp4").mkdir()
    assert main(["video", *SIZE, "--out", str(tmp_path / "x.mp4")]) == 2
    assert "is a folder" in _errors(capsys.readouterr().err)[0]


@pytest.mark.parametrize("stop_at", [4, 10])  # in the foveated clip; in the reference, after the first is encoded
def test_ctrl_c_exits_130_and_leaves_no_mp4(tmp_path, monkeypatch, capsys, stop_at):
    from fovray.render import Renderer

    real, calls = Renderer.render, []

    def render(self, *a, **k):
        calls.append(1)
        if len(calls) == stop_at:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    monkeypatch.setattr(Renderer, "render", render)
    out = tmp_path / "c.mp4"
    assert main(["video", *SIZE, "--path", "pan", "--frames", "6", "--reference", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "fovray: interrupted: no video written"
    assert list(tmp_path.iterdir()) == []


def test_real_entry_point_prints_one_line_for_a_bad_trace(tmp_path):
    import subprocess
    import sys

    f = tmp_path / "bad.csv"
    f.write_bytes(b"t,x,y\n0,0.5,0.5\n\x00\n")
    proc = subprocess.run([sys.executable, "-m", "fovray.cli", "video", "--gaze-trace", str(f), "--width", "32",
                           "--out", str(tmp_path / "x.mp4")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"fovray: error: gaze trace {str(f)!r} line 3: a NUL byte: "
                                                "allowed text (is it a binary file?)"]
    assert proc.stdout == ""


def test_encoder_failure_is_one_line_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    import imageio_ffmpeg

    real = imageio_ffmpeg.write_frames

    def broken(*a, **k):  # ffmpeg refuses the options: what a missing codec or a full disk looks like
        k["output_params"] = list(k.get("output_params") or []) + ["-no-such-option", "1"]
        return real(*a, **k)

    monkeypatch.setattr(imageio_ffmpeg, "write_frames", broken)
    out = tmp_path / "e.mp4"
    assert main(["video", *SIZE, "--frames", "2", "--out", str(out)]) == 2
    err = _errors(capsys.readouterr().err)
    assert len(err) == 1 and f"encoding {str(out)!r} failed" in err[0], err
    assert list(tmp_path.iterdir()) == []
