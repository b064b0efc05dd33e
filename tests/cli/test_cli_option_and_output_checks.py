"""Hostile input at the command line (issue 13): negative option values, option pairs that
exclude each other, outputs checked before any work, inputs never overwritten (by path or inode),
late output failures and Ctrl-C as one line. CPU, tiny images."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fovray.cli import main
from fovray.commands.parsing import join_negative_values
from cli_checks import interruptible
from cli_checks import one_error as _one_error

PLANE_OBJ = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n"
TINY = ["--width", "24", "--device", "cpu"]


@pytest.fixture
def scene_dir(tmp_path):
    d = tmp_path / "scene"
    (d / "tex").mkdir(parents=True)
    (d / "plane.obj").write_text(PLANE_OBJ)
    (d / "tex" / "wood.png").write_bytes(b"\x89PNG not really")
    (d / "scene.json").write_text(json.dumps({"mesh": "plane.obj", "camera": {"position": [0, 0, 3],
                                                                             "target": [0, 0, 0]}}))
    return d


def _snapshot(d):
    return {p: p.read_bytes() for p in d.rglob("*") if p.is_file()}


# ---------------------------------------------------------------- negative numbers as values


def test_join_negative_values():
    opts = {"--fixate", "--gaze"}
    assert join_negative_values(["render", "--fixate", "-1.1,0.5,-1.2", "--full"], opts) == \
        ["render", "--fixate=-1.1,0.5,-1.2", "--full"]
    assert join_negative_values(["--gaze", "-.1,0.5"], opts) == ["--gaze=-.1,0.5"]
    assert join_negative_values(["--gaze", "--full"], opts) == ["--gaze", "--full"]  # argparse says what is missing
    assert join_negative_values(["--", "--gaze", "-1"], opts) == ["--", "--gaze", "-1"]


def test_negative_camera_reaches_the_renderer(tmp_path, capsys):
    out = tmp_path / "c.png"
    assert main(["render", *TINY, "-q", "--camera", "-1,1.4,0.6:0,1,-0.5", "--out", str(out)]) == 0
    eyes = json.loads(out.with_suffix(".json").read_text())["eyes"]
    centre = (np.asarray(eyes[0]["position"]) + np.asarray(eyes[1]["position"])) / 2
    np.testing.assert_allclose(centre, [-1, 1.4, 0.6], atol=1e-9)
    fwd = np.array([1, -0.4, -1.1]) / np.linalg.norm([1, -0.4, -1.1])
    np.testing.assert_allclose(eyes[0]["forward"], fwd, atol=1e-9)


def test_negative_fixate_reaches_the_renderer(tmp_path, capsys):
    out = tmp_path / "f.png"
    # a point just left of and below the camera's target, in front of both eyes
    assert main(["render", *TINY, "-q", "--camera", "-1,1.4,0.6:0,1,-0.5", "--fixate", "-0.1,0.9,-0.4",
                 "--out", str(out)]) == 0
    gaze = json.loads(out.with_suffix(".json").read_text())["foveation"]["gaze_px"]
    assert gaze[0] != [12.0, 9.0] and all(0 <= x <= 24 and 0 <= y <= 18 for x, y in gaze)


def test_negative_gaze_reaches_our_parser(tmp_path, capsys):
    code = main(["render", *TINY, "--gaze", "-0.1,0.5", "--out", str(tmp_path / "g.png")])
    _one_error(code, capsys.readouterr().err, "-0.1")  # our range message, not argparse's "expected one argument"
    assert not any(tmp_path.iterdir())


# ---------------------------------------------------------------- options that exclude each other


@pytest.mark.parametrize("argv,token", [
    (["bench", "--warmup", "-1"], "warmup -1"),
    (["render", "--up", "0,0,1"], "--camera"),
    (["render", "--gaze", "0.5,0.5", "--fixate", "0,1,0"], "--gaze"),
    (["render", "--gaze-left", "0.5,0.5", "--fixate", "0,1,0"], "--gaze-left"),
])
def test_one_line_errors_for_misuse(tmp_path, capsys, argv, token):
    code = main(argv + TINY + (["--out", str(tmp_path / "o.png")] if argv[0] == "render" else []))
    _one_error(code, capsys.readouterr().err, token)
    assert not any(tmp_path.iterdir())


# ---------------------------------------------------------------- outputs, before any work


def test_out_naming_an_existing_folder(tmp_path, capsys):
    (tmp_path / "d.png").mkdir()
    _one_error(main(["render", *TINY, "--out", str(tmp_path / "d.png")]), capsys.readouterr().err, "is a folder")
    assert [p.name for p in tmp_path.iterdir()] == ["d.png"] and not any((tmp_path / "d.png").iterdir())


def test_out_under_a_regular_file(tmp_path, capsys):
    (tmp_path / "f").write_text("keep")
    _one_error(main(["render", *TINY, "--out", str(tmp_path / "f" / "o.png")]), capsys.readouterr().err, "is a file")
    assert (tmp_path / "f").read_text() == "keep"
    code = main(["sweep", *TINY, "--frames", "1", "--ratios", "0.5", "--alphas", "1", "--out", str(tmp_path / "f" / "s")])
    _one_error(code, capsys.readouterr().err, "f")


def test_out_in_a_missing_folder(tmp_path, capsys):
    _one_error(main(["render", *TINY, "--out", str(tmp_path / "no" / "o.png")]), capsys.readouterr().err,
               "does not exist")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere: no unwritable folder to test with")
def test_out_in_an_unwritable_folder(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        _one_error(main(["render", *TINY, "--out", str(ro / "o.png")]), capsys.readouterr().err, "not writable")
    finally:
        ro.chmod(0o755)


def test_a_late_output_failure_is_one_line(tmp_path, capsys, monkeypatch):
    import fovray.commands.aov_files as af

    def full_disk(path, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(af, "write_atomic", full_disk)
    code = main(["render", *TINY, "-q", "--out", str(tmp_path / "o.png")])
    _one_error(code, capsys.readouterr().err, "no space left")


# ---------------------------------------------------------------- inputs are never outputs


def test_texture_in_a_subfolder_and_scene_json_are_protected(scene_dir, capsys):
    before = _snapshot(scene_dir)
    for out in (scene_dir / "tex" / "wood.png", scene_dir / "scene.png"):  # scene.png -> scene.json sidecar
        _one_error(main(["render", str(scene_dir / "scene.json"), *TINY, "--out", str(out)]),
                   capsys.readouterr().err, "overwrite an input")
    assert _snapshot(scene_dir) == before


def test_hard_link_and_symlink_to_an_input_are_protected(scene_dir, tmp_path, capsys):
    outdir = tmp_path / "out"
    outdir.mkdir()
    os.link(scene_dir / "plane.obj", outdir / "o.json")  # the sidecar's name, the mesh's inode
    (outdir / "s.png").symlink_to(scene_dir / "scene.json")
    before = _snapshot(scene_dir)
    for out in ("o.png", "s.png"):
        _one_error(main(["render", str(scene_dir / "scene.json"), *TINY, "--out", str(outdir / out)]),
                   capsys.readouterr().err, "overwrite an input")
    assert _snapshot(scene_dir) == before


def test_view_record_gaze_never_overwrites_an_input(scene_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("DISPLAY", ":fovray-test")  # checked before any window opens
    trace = tmp_path / "trace.csv"
    trace.write_text("time,xl,yl,xr,yr\n0,0.5,0.5,0.5,0.5\n1,0.4,0.5,0.4,0.5\n")
    before = {**_snapshot(scene_dir), trace: trace.read_bytes()}
    for target in (scene_dir / "scene.json", trace):
        code = main(["view", str(scene_dir / "scene.json"), "--gaze-trace", str(trace), "--record-gaze", str(target)])
        _one_error(code, capsys.readouterr().err, "--record-gaze")
    assert {**_snapshot(scene_dir), trace: trace.read_bytes()} == before


def test_protected_inputs_lists_the_loaders_files_too(scene_dir):
    from fovray.options import protected_inputs
    from fovray.scene import load_scene

    s = load_scene(scene_dir / "scene.json")
    s.input_files = (str(scene_dir.parent / "elsewhere.png"),)  # as the loader will list them
    got = protected_inputs(s, extra=("trace.csv",))
    assert str(scene_dir.parent / "elsewhere.png") in got and "trace.csv" in got
    assert str(scene_dir / "scene.json") in got and str(scene_dir / "tex" / "wood.png") in got


# ---------------------------------------------------------------- Ctrl-C


def _interrupt(argv, ready: str, cwd):
    """Start `fovray argv`, wait for the stderr line containing `ready` (work has begun), send
    SIGINT, and return (exit status, stderr after that line)."""
    import fovray

    env = dict(os.environ, PYTHONPATH=str(Path(fovray.__file__).resolve().parents[1]))  # this checkout's code
    proc = subprocess.Popen([sys.executable, "-m", "fovray.cli", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd, env=env, preexec_fn=interruptible)
    try:
        t0 = time.monotonic()
        while True:
            line = proc.stderr.readline()
            assert line, f"{argv} ended before {ready!r}"
            if ready in line:
                break
            assert time.monotonic() - t0 < 120, f"no {ready!r} from {argv}"
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, err


@pytest.mark.parametrize("argv", [
    ["render", "--preset", "quest3", "--width", "1024", "--full"],
    ["bench", "--preset", "quest3", "--width", "64", "--frames", "10000", "--warmup", "0"],
    ["sweep", "--preset", "quest3", "--width", "64", "--frames", "10000", "--warmup", "0", "--ratios", "0.5",
     "--alphas", "1", "--no-progress"],
], ids=["render", "bench", "sweep"])
@pytest.mark.slow
def test_ctrl_c_is_one_line_and_exit_130(tmp_path, argv):
    code, err = _interrupt(argv + ["--device", "cpu"], "preset quest3 at", tmp_path)
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1:] == ["fovray: interrupted"], (code, err)
    assert code == 130
    assert not list(tmp_path.glob("*.png")) and not list(tmp_path.glob("**/sweep.json"))


@pytest.mark.parametrize("argv,token", [(["--gaze-latency", "-5"], "latency -5"), (["--max-fps", "0"], "max-fps 0"),
                                        (["--shots", "/no/such/folder"], "/no/such/folder"),
                                        (["--record-gaze", "/no/such/folder/g.csv"], "/no/such/folder")])
def test_view_options_are_checked_before_any_window(capsys, monkeypatch, argv, token):
    monkeypatch.setenv("DISPLAY", ":fovray-test")
    _one_error(main(["view", *argv]), capsys.readouterr().err, token)


def test_a_fifo_or_device_as_scene_is_refused_without_hanging(tmp_path, capsys):
    fifo = tmp_path / "scene.glb"
    os.mkfifo(fifo)
    for scene in (str(fifo), "/dev/zero"):
        _one_error(main(["render", scene, *TINY, "--out", str(tmp_path / "o.png")]), capsys.readouterr().err,
                   "regular file")
