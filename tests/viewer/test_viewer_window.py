"""`fovray view` as a user starts it: its help, the one-line error without a display, and the
real pyglet window under Xvfb (what it shows is what `Renderer.render` renders; Ctrl-C is one line
and keeps the recorded gaze). Skipped where Xvfb or pyglet is missing. The viewer's state and core
without a window are in test_viewer.py."""

from __future__ import annotations

import importlib.util
import json
import os
import select
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cli_checks import interruptible
from fovray.viewer import GazeTrace

HERE = Path(__file__).resolve().parents[1]  # tests/, where viewer_xvfb_driver.py lives

# ---------------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------------


def run_cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "fovray.cli", *args], capture_output=True, text=True,
                          env=env, timeout=120)


def test_view_help_documents_the_keys():
    out = run_cli("view", "--help")
    assert out.returncode == 0
    for text in ("ratio down", "foveation on/off", "--gaze-trace", "--gaze-latency", "Ctrl+S / P"):
        assert text in out.stdout


def test_headless_view_is_one_line_and_exit_2():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = run_cli("view", env=env)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "no display" in lines[0] and "fovray render" in lines[0]


# ---------------------------------------------------------------------------------------------
# the real window, under Xvfb
# ---------------------------------------------------------------------------------------------


@pytest.fixture
def xvfb_display():
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb not installed (apt-get install xvfb libgl1-mesa-dri): viewer window test skipped")
    if importlib.util.find_spec("pyglet") is None:
        pytest.skip("pyglet not installed (pip install 'fovray[viewer]'): viewer window test skipped")
    r, w = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(w)
    try:
        ready, _, _ = select.select([r], [], [], 15)
        number = os.read(r, 64).decode().strip() if ready else ""
        if not number:
            proc.kill()
            pytest.skip(f"Xvfb did not start: {proc.communicate(timeout=5)[1].decode()[-200:]!r}")
        yield f":{number}"
    finally:
        os.close(r)
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_window_under_xvfb_shows_exactly_what_render_renders(xvfb_display, tmp_path):
    env = dict(os.environ, DISPLAY=xvfb_display)
    out = subprocess.run([sys.executable, str(HERE / "viewer_xvfb_driver.py"), str(tmp_path)], env=env,
                         capture_output=True, text=True, timeout=120)
    if out.returncode == 3:
        pytest.skip(out.stderr.strip().splitlines()[-1])
    assert out.returncode == 0, out.stderr[-3000:]
    res = json.loads((tmp_path / "result.json").read_text())
    names = [c["name"] for c in res["checks"]]
    assert names == ["start", "ratio down + gaze moved", "foveation off", "left eye"]
    for c in res["checks"]:
        assert c["shape"] == c["ref_shape"], c
        assert c["max_abs"] <= 1, c  # the window's pixels are Renderer.render's pixels
    moved = res["checks"][1]
    assert moved["ratio"] == pytest.approx(0.2) and moved["gaze"][0] == pytest.approx([0.3, 0.3], abs=0.02)
    assert res["checks"][2]["enabled"] is False
    assert sorted(Path(p).name for p in res["shots"]) == ["fovray-view-0001.json", "fovray-view-0001.png"]
    t = res["timing"]
    assert t["frame_ms"] > 0
    print(f"viewer frame on the CPU, {t['size']}, window {t['window']}: {t['frame_ms']:.2f} ms "
          f"(step {t['phases_ms']['step']:.2f}, upload {t['phases_ms']['upload']:.2f}, "
          f"draw {t['phases_ms']['draw']:.2f})")


def test_ctrl_c_in_the_window_is_one_line_and_keeps_the_recorded_gaze(xvfb_display, tmp_path):
    import signal
    import time

    import fovray

    env = dict(os.environ, DISPLAY=xvfb_display, PYTHONPATH=str(Path(fovray.__file__).resolve().parents[1]))
    rec = tmp_path / "gaze.csv"
    proc = subprocess.Popen([sys.executable, "-m", "fovray.cli", "view", "--preset", "quest3", "--width", "32",
                             "--device", "cpu", "--record-gaze", str(rec)], env=env, cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible)
    try:
        line = proc.stderr.readline()  # the preset line: set-up has begun
        assert "preset quest3 at 32x35" in line, line
        time.sleep(4.0)  # into the frame loop (set-up takes about a second on a CPU)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and err.strip().splitlines() == ["fovray: interrupted"], err
    assert GazeTrace.load(rec).times.size >= 1
