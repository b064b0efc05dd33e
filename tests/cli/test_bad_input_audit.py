"""A fresh-eyes audit of the bad-input standard: an environment map with a broken .hdr header or
scanline, an empty or -inf --exposure, --bounces with direct shading, and empty or repeated list
options are one line each (exit 2) before any output; none is a traceback or silently ignored."""

from __future__ import annotations

import json

import pytest

from fovray.cli import main
from cli_checks import one_error

TINY = ["--width", "16", "--device", "cpu"]
SWEEP = ["sweep", *TINY, "-q", "--no-progress", "--frames", "1", "--warmup", "0", "--ratios", "0.5", "--alphas", "1"]
BENCH = ["bench", *TINY, "-q", "--frames", "1", "--warmup", "0"]
HEADER = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n"


@pytest.mark.parametrize("resolution, body", [
    (b"-Y abc +X 2", b""),  # a size that is not a number
    (b"-Y -3 +X 2", b""),  # negative
    (b"-Y 0 +X 0", b""),  # no texels: a map that lights nothing
    (b"-Y 2000000000 +X 2000000000", b"\0" * 8),  # beyond any memory, from an 8-byte body
    (b"-Y 1 +X 8", bytes([2, 2, 0, 8, 8, 1, 2])),  # an RLE literal cut short by the file's end
    (b"-Y 1 +X 8", bytes([2, 2, 0, 8, 200, 5] + [1, 1] * 40)),  # an RLE run past the scanline's end
    (b"-Y 1 +X 8", bytes([2, 2, 0, 8, 200])),  # a run whose value is past the file's end
], ids=["word", "negative", "empty", "huge", "literal-cut", "run-past-row", "run-cut"])
def test_a_broken_hdr_environment_map_is_one_line(tmp_path, capsys, resolution, body):
    (tmp_path / "plane.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nf 1 2 3\n")
    (tmp_path / "sky.hdr").write_bytes(HEADER + resolution + b"\n" + body)
    (tmp_path / "scene.json").write_text(json.dumps({"mesh": "plane.obj", "environment": {"map": "sky.hdr"}}))
    out = tmp_path / "out"
    out.mkdir()
    code = main(["render", str(tmp_path), *TINY, "--shading", "path", "--out", str(out / "o.png")])
    one_error(code, capsys.readouterr().err, "sky.hdr")
    assert not any(out.iterdir())


@pytest.mark.parametrize("value, token", [("", "exposure ''"), ("  ", "exposure '  '"), ("-inf", "-inf")])
def test_an_empty_or_infinite_exposure_is_refused(tmp_path, capsys, value, token):
    code = main(["render", *TINY, "--exposure", value, "--out", str(tmp_path / "o.png")])
    one_error(code, capsys.readouterr().err, token)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("argv", [["render"], BENCH, SWEEP, ["video", "--frames", "2", "--no-progress"]],
                         ids=["render", "bench", "sweep", "video"])
def test_bounces_with_direct_shading_is_refused_not_ignored(tmp_path, capsys, argv):
    out = {"render": "o.png", "sweep": "s", "video": "c.mp4"}.get(argv[0])
    code = main([*argv, *(TINY if argv[0] in ("render", "video") else []), "--bounces", "3",
                 *(["--out", str(tmp_path / out)] if out else [])])
    one_error(code, capsys.readouterr().err, "--bounces 3")
    assert not any(tmp_path.iterdir())


def test_bounces_still_reach_the_path_tracer(tmp_path, capsys):
    out = tmp_path / "p.png"
    assert main(["render", *TINY, "-q", "--shading", "path", "--bounces", "1", "--denoise", "off", "--out", str(out)]) == 0
    assert out.exists()


@pytest.mark.parametrize("argv, token", [
    ([*BENCH, "--ratios", ""], "--ratios ''"),
    ([*SWEEP, "--metrics", ""], "--metrics ''"),
    ([*SWEEP, "--metrics", "psnr,psnr"], "appears twice"),
    ([*SWEEP, "--motion", ""], "head path ''"),
    ([*SWEEP, "--connect-timeout", "nan"], "timeout nan"),
    ([*SWEEP, "--history", "3"], "--history 3 is not usable with --shading direct"),
], ids=["bench-ratios-empty", "metrics-empty", "metrics-twice", "motion-empty", "connect-timeout-nan", "history-direct"])
def test_empty_repeated_or_nan_sweep_and_bench_options_are_refused(tmp_path, capsys, monkeypatch, argv, token):
    monkeypatch.chdir(tmp_path)
    code = main([*argv, *(["--out", str(tmp_path / "s")] if argv[0] == "sweep" else [])])
    one_error(code, capsys.readouterr().err, token)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("argv, token", [
    (["render", "--camera", ""], "camera ''"),
    (["render", "--camera", "0,1,3:0,1,0", "--up", ""], "up ''"),
    (["render", "--fixate", ""], "fixate target ''"),
    (["render", "--gaze", ""], "gaze ''"),
    (["render", "--gaze-left", ""], "gaze-left ''"),
    (["render", "--gaze-right", ""], "gaze-right ''"),
    (["render", "--buffer", ""], "buffer ''"),
    (["video", "--frames", "2", "--no-progress", "--gaze-trace", ""], "--gaze-trace ''"),
    (["video", "--frames", "2", "--no-progress", "--frames-dir", ""], "--frames-dir ''"),  # was the working folder
], ids=lambda v: v if isinstance(v, str) else "-".join(v[:2] + v[-2:-1]))
def test_an_empty_value_is_refused_not_taken_as_not_given(tmp_path, capsys, monkeypatch, argv, token):
    monkeypatch.chdir(tmp_path)
    out = "o.png" if argv[0] == "render" else "c.mp4"
    code = main([*argv, *TINY, "--out", str(tmp_path / out)])
    one_error(code, capsys.readouterr().err, token)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("argv, token", [
    ([*SWEEP, "--motion", "still", "--motion-frames", "2", "--gt-spp", "1", "--jod-eyes", "none", "--motion-out", ""],
     "--motion-out ''"),
    (["scenes", ""], "scenes folder ''"),
], ids=["motion-out", "scenes"])
def test_an_empty_folder_is_not_the_working_folder(tmp_path, capsys, monkeypatch, argv, token):
    monkeypatch.chdir(tmp_path)
    code = main([*argv, *(["--out", str(tmp_path / "s")] if argv[0] == "sweep" else [])])
    one_error(code, capsys.readouterr().err, token)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("flag", ["--record-gaze", "--record-path"])
def test_view_refuses_an_empty_recording_path(capsys, monkeypatch, flag):
    monkeypatch.setenv("DISPLAY", ":fovray-test")  # checked before any window opens
    one_error(main(["view", flag, ""]), capsys.readouterr().err, f"{flag} ''")


def test_a_camera_beyond_the_scene_coordinates_names_the_position(tmp_path, capsys):
    code = main(["render", *TINY, "--camera", "1e300,1,3:0,1,0", "--out", str(tmp_path / "o.png")])
    one_error(code, capsys.readouterr().err, "head pose position")


def test_one_scene_twice_under_two_spellings_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    d = tmp_path / "room"
    d.mkdir()
    (d / "plane.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nf 1 2 3\n")
    (d / "scene.json").write_text(json.dumps({"mesh": "plane.obj"}))
    for scenes in ("room,room/scene.json", "room,./room/"):
        code = main([*SWEEP, "--out", str(tmp_path / "s"), scenes])
        one_error(code, capsys.readouterr().err, "appears twice (as 'room')")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["room"]


@pytest.mark.parametrize("name", ["two\nlines", "", "n" * 101, 7])
def test_a_scene_name_is_one_printable_line(tmp_path, capsys, name):
    (tmp_path / "plane.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nf 1 2 3\n")
    (tmp_path / "scene.json").write_text(json.dumps({"mesh": "plane.obj", "name": name}))
    code = main(["render", str(tmp_path), *TINY, "--out", str(tmp_path / "o.png")])
    one_error(code, capsys.readouterr().err, "'name'")
    assert not (tmp_path / "o.png").exists()
