"""Issue 34 point 1: a Ctrl-C at any moment of any command ends it promptly with `fovray:
interrupted` and exit 130, leaving no partial file.

"Any moment" is tested in process and deterministically: a profile hook counts the Python calls of
one run of the command, then raises a real SIGINT at several call counts spread over the run (the
main thread takes it at the next bytecode, as it would a key press). A library that swallows the
KeyboardInterrupt is simulated too: the run must still end within about interrupts.REPEAT_S.
"""

from __future__ import annotations

import signal
import sys
import time

import pytest

from fovray import interrupts
from fovray.cli import main

TINY = ["--width", "16", "--device", "cpu", "-q"]
MOMENTS = 5  # per command, spread over the run (7 commands: 35 moments in about 30 s on a 2-core CPU)
COMMANDS = {
    "render": lambda d: ["render", *TINY, "--out", str(d / "o.png")],
    "bench": lambda d: ["bench", *TINY, "--frames", "2", "--warmup", "0", "--ratios", "0.5"],
    "sweep": lambda d: ["sweep", *TINY, "--frames", "1", "--warmup", "0", "--ratios", "0.5", "--alphas", "1",
                        "--metrics", "psnr,ssim", "--no-progress", "--out", str(d / "s")],
    "sweep-motion": lambda d: ["sweep", *TINY, "--motion", "pan", "--motion-frames", "2", "--ratios", "0.5",
                               "--gt-spp", "1", "--jod-eyes", "none", "--no-progress", "--out", str(d / "m")],
    "video": lambda d: ["video", *TINY, "--frames", "2", "--no-progress", "--out", str(d / "c.mp4")],
    "scenes": lambda d: ["scenes", str(d)],
}


@pytest.fixture(autouse=True)
def _restore_sigint():
    yield
    interrupts.handled()
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import threading

    t0 = time.monotonic()  # no repeating Ctrl-C left to land in the next test
    while any(t.name == "fovray-interrupt" for t in threading.enumerate()) and time.monotonic() - t0 < 5:
        time.sleep(0.01)


class _At:
    """A profile hook: counts Python calls from the moment the CLI's handler is in (the return of
    interrupts.install: before it, Python's own Ctrl-C handling applies), and raises SIGINT at
    call `at` (None: only counts)."""

    def __init__(self, at=None):
        self.at, self.calls, self.fired, self.armed = at, 0, None, False

    def __call__(self, frame, event, arg):
        if event == "return" and frame.f_code is interrupts.install.__code__:
            self.armed = True
        if event != "call" or not self.armed:
            return
        self.calls += 1
        if self.calls == self.at:
            sys.setprofile(None)
            self.fired = time.monotonic()
            signal.raise_signal(signal.SIGINT)


def _run(argv, hook):
    sys.setprofile(hook)
    try:
        return main(argv)
    finally:
        sys.setprofile(None)


def _partial_files(d, err):
    """Half-written files; a sweep's parts folder is kept on purpose when it says so (--resume)."""
    kept = "rerun with --resume" in err
    return [p for p in d.rglob("*") if p.name.endswith((".tmp", ".tmp.mp4"))
            or (p.name.endswith(".partial") and not kept)]


@pytest.mark.parametrize("name", list(COMMANDS))
def test_ctrl_c_at_many_moments_ends_the_command(tmp_path, capsys, monkeypatch, name):
    import fovray.sweep.settings as settings

    # the sweep's plots are most of its Python calls, and slow under a profile hook: not drawn here
    monkeypatch.setitem(settings.OPTIONAL, "plots", (("fovray_no_such_module",),) + settings.OPTIONAL["plots"][1:])
    if name == "video":
        pytest.importorskip("imageio_ffmpeg", reason="fovray video needs pip install 'fovray[video]'")
    argv = COMMANDS[name]
    warm = tmp_path / "warm"
    warm.mkdir()
    assert main(argv(warm)) == 0, capsys.readouterr().err  # imports and kernels in: the counted run is steady
    count = _At()
    counted = tmp_path / "counted"
    counted.mkdir()
    assert _run(argv(counted), count) == 0
    capsys.readouterr()
    total = count.calls
    assert total > 100
    for k in range(MOMENTS):
        d = tmp_path / f"at{k}"
        d.mkdir()
        hook = _At(1 + k * int(0.9 * total) // (MOMENTS - 1))  # the last 10%: the run's own end varies
        code = _run(argv(d), hook)
        err = capsys.readouterr().err
        assert hook.fired is not None, f"call {hook.at} of {total} never came"
        assert code == 130, (hook.at, total, err)
        last = err.strip().splitlines()[-1]
        assert last.startswith("fovray: interrupted"), (hook.at, err)
        assert "Traceback" not in err
        assert time.monotonic() - hook.fired < 10.0, "the run went on after the Ctrl-C"
        assert _partial_files(d, err) == [], (hook.at, err)


def _swallowing(real):
    """What a library does around an optional import (trimesh's `except BaseException`): the
    Ctrl-C that lands inside it is lost to the caller."""
    def call(*a, **kw):
        try:
            signal.raise_signal(signal.SIGINT)
            time.sleep(0.01)  # the handler runs here
        except BaseException:  # noqa: BLE001
            pass
        return real(*a, **kw)
    return call


def test_a_ctrl_c_a_library_swallows_still_ends_a_long_sweep(tmp_path, capsys, monkeypatch):
    import fovray.sweep.run as run

    # the sweep's own checks would see it only after its first task (10000 frames): the repeat must
    monkeypatch.setattr(interrupts, "check", lambda: None)

    monkeypatch.setattr(run, "available_optional", _swallowing(run.available_optional))
    t0 = time.monotonic()
    code = main(["sweep", *TINY, "--frames", "10000", "--warmup", "1000", "--ratios", "0.5", "--alphas", "1",
                 "--no-progress", "--out", str(tmp_path / "s")])
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err
    assert code == 130 and err.strip().splitlines()[-1] == "fovray: interrupted", err
    assert elapsed < 30.0, f"{elapsed:.0f} s: the swallowed Ctrl-C was not repeated"  # the sweep alone: minutes
    assert not (tmp_path / "s").exists()


def test_a_ctrl_c_during_the_sweeps_optional_imports_is_not_lost(tmp_path, capsys, monkeypatch):
    import importlib

    import fovray.sweep.settings as settings

    swallow = _swallowing(importlib.import_module)
    monkeypatch.setattr(settings.importlib, "import_module", swallow)
    # neither the repeat nor the outputs' check may save it: only held() around the imports
    monkeypatch.setattr(interrupts, "REPEAT_S", 1000.0)
    monkeypatch.setattr(interrupts, "check", lambda: None)
    t0 = time.monotonic()
    code = main(["sweep", *TINY, "--frames", "10000", "--ratios", "0.5", "--alphas", "1", "--no-progress",
                 "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert code == 130 and err.strip().splitlines()[-1] == "fovray: interrupted", err
    # held() kept the signal out of the import's handlers: it landed right after, before the repeat
    assert time.monotonic() - t0 < 30.0


# Moments inside the imports, which the in-process runs above have behind them: a child run with
# `python -X importtime` prints a line as each module finishes importing; SIGINT is sent on the
# line of one module, so it lands while the next ones import (the option parsers, trimesh under
# held(), the sweep's optional packages).
IMPORT_MOMENTS = ("fovray.sweep", "trimesh.creation", "fovray.render.device", "matplotlib._api")


@pytest.mark.parametrize("module", IMPORT_MOMENTS)
def test_ctrl_c_during_the_imports_is_one_line_and_130(tmp_path, module):
    import os
    import subprocess
    from pathlib import Path

    import fovray
    from cli_checks import interruptible

    env = dict(os.environ, PYTHONPATH=str(Path(fovray.__file__).resolve().parents[1]))
    argv = [sys.executable, "-X", "importtime", "-m", "fovray.cli", "sweep", *TINY, "--frames", "1", "--warmup",
            "0", "--ratios", "0.5", "--alphas", "1", "--no-progress", "--out", str(tmp_path / "s")]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=env,
                            preexec_fn=interruptible)
    try:
        sent = False
        for line in proc.stderr:
            if line.startswith("import time:") and line.rsplit("|", 1)[-1].strip() == module:
                proc.send_signal(signal.SIGINT)
                sent = True
                break
        _, rest = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    if not sent:
        pytest.skip(f"{module} is not imported here (an optional package not installed)")
    said = [ln for ln in rest.splitlines() if not ln.startswith("import time:")]
    assert "Traceback" not in rest
    assert said[-1:] == ["fovray: interrupted"] and proc.returncode == 130, (module, proc.returncode, said)
    assert not (tmp_path / "s").exists()
