"""`fovray view`: from parsed options to a running window (ViewerState + ViewerCore + ViewerWindow).

The window module is imported only once a display is known to exist: pyglet opens the display on
import.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from ..options import check_not_input, check_writable_file, gaze_from_options, protected_inputs
from .gaze import GazeTrace, write_gaze_trace
from .state import ViewerState

NO_DISPLAY = ("no display: `fovray view` opens a window but {why}; on a headless machine render to "
              "files with `fovray render` (or run under Xvfb)")
CPU_DEFAULT_WIDTH = 160  # per eye, when no size is given and there is no GPU


def check_display() -> None:
    """Fail early, in one line, where no window can open (before any scene or GPU work)."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        raise FovrayError(NO_DISPLAY.format(why="DISPLAY is not set"))


def import_window():
    """The pyglet window module, or a one-line FovrayError (pyglet missing, display unreachable)."""
    try:
        import pyglet  # noqa: F401
    except ImportError:
        raise FovrayError("the viewer needs pyglet: pip install 'fovray[viewer]' (pyglet 2.x)") from None
    try:
        from . import window
    except Exception as exc:  # pyglet opens the display (its shadow window) on import
        if type(exc).__name__ == "NoSuchDisplayException":
            raise FovrayError(NO_DISPLAY.format(
                why=f"cannot connect to DISPLAY={os.environ.get('DISPLAY')!r}")) from None
        raise FovrayError(f"the viewer cannot start OpenGL: {type(exc).__name__}: {exc}".splitlines()[0]) from None
    return window


def check_view_options(args) -> None:
    """The viewer's own numbers, before any scene or GPU work."""
    if args.scale is not None and not (math.isfinite(args.scale) and 0.05 <= args.scale <= 64):
        raise FovrayError(f"scale {args.scale:g} is out of range: allowed 0.05..64 window pixels per frame pixel")
    if not (math.isfinite(args.max_fps) and 1 <= args.max_fps <= 1000):
        raise FovrayError(f"max-fps {args.max_fps:g} is out of range: allowed 1..1000")
    if args.frames < 0:
        raise FovrayError(f"frames {args.frames} is out of range: allowed 0 (until closed) or more")
    for label, v in (("gaze smoothing", args.gaze_smoothing), ("gaze latency", args.gaze_latency)):
        if not (math.isfinite(v) and 0.0 <= v <= 10000.0):
            raise FovrayError(f"{label} {v:g} ms is out of range: allowed 0..10000 ms")
    if not 0 <= args.profile_every <= 100000:
        raise FovrayError(f"profile-every {args.profile_every} is out of range: allowed 0 (never)..100000 frames")
    if args.record_gaze is not None:
        check_writable_file(args.record_gaze, "--record-gaze")
    if args.record_path is not None:
        check_writable_file(args.record_path, "--record-path")
        if args.record_gaze is not None and Path(args.record_path).resolve() == Path(args.record_gaze).resolve():
            raise FovrayError(f"record-path {args.record_path!r} is not usable: allowed a file other than --record-gaze's")
    if not Path(args.shots).is_dir():
        raise FovrayError(f"screenshot folder {str(args.shots)!r} does not exist")


def write_recordings(args, state) -> None:
    """The session's gaze trace and head path, both timed from the first frame: `fovray video
    --path P --gaze-trace G` replays the session exactly."""
    rows = state.recording or state.path_recording or []
    t0 = rows[0][0] if rows else 0.0
    if state.recording is not None:
        write_gaze_trace(args.record_gaze, [(t - t0, g) for t, g in state.recording])
    if state.path_recording:
        from ..motion.paths import HeadPath

        HeadPath.from_poses([(t - t0, h) for t, h in state.path_recording], name="viewer").save(args.record_path)


def view_inputs(args, scene) -> tuple[str, ...]:
    """The files `fovray view` reads: the scene's, the headset preset's and the gaze trace."""
    return protected_inputs(scene, args)


def state_from_args(args, scene, renderer) -> ViewerState:
    """A ViewerState from `fovray view` arguments (the frame arguments as for `fovray render`)."""
    gaze, fixate = gaze_from_options(args, scene)
    trace = GazeTrace.load(args.gaze_trace) if args.gaze_trace else None
    mode = args.gaze_mode or ("trace" if trace else "fixate" if fixate is not None
                              else "fixed" if gaze is not None else "mouse")
    lo, hi = scene.bounds
    st = ViewerState(renderer.width, renderer.height, renderer.head,
                     scale=float(np.linalg.norm(hi - lo)) or 1.0, foveation=renderer.foveation, ipd=renderer.ipd,
                     gaze_mode=mode, gaze=gaze, fixate=fixate, trace=trace,
                     gaze_targets=[(t.name, t.position) for t in scene.gaze_targets],
                     smoothing_ms=args.gaze_smoothing, latency_ms=args.gaze_latency, view=args.view,
                     layout=args.eye, profile_every=args.profile_every, vfov_deg=renderer.vfov_deg)
    if args.record_gaze is not None:
        st.recording = []
    if args.record_path is not None:
        st.path_recording = []
    return st


def run_viewer(args, notice=sys.stderr) -> int:
    from ..options import load_scene_from_options, renderer_from_options
    from .core import ViewerCore

    check_display()
    check_view_options(args)
    scene = load_scene_from_options(args)
    protect = view_inputs(args, scene)
    if args.record_gaze is not None:
        check_not_input([args.record_gaze], protect, "--record-gaze")
    if args.record_path is not None:
        check_not_input([args.record_path], protect, "--record-path")
    window_mod = import_window()
    from ..render.device import init_warp, select_device

    init_warp(silence_native=True)  # after the display check: Warp's no-driver warning said in one line
    if args.width is None and args.height is None and args.preset is None:
        if select_device(args.device, notice=None) == "cpu":
            args.width = CPU_DEFAULT_WIDTH
    renderer = renderer_from_options(args, scene, notice)
    if renderer.head is None:
        raise FovrayError("the scene has no camera: pass --camera x,y,z:x,y,z")
    state = state_from_args(args, scene, renderer)
    core = ViewerCore(renderer, state, shots_dir=Path(args.shots), protect=protect)
    win = window_mod.ViewerWindow(core, scale=args.scale, vsync=args.vsync, interop=not args.no_interop)
    try:
        win.run(max_fps=args.max_fps, frames=args.frames)
    finally:
        from ..interrupts import keep_on_interrupt

        with keep_on_interrupt():
            write_recordings(args, state)  # also after Ctrl-C: what was recorded is kept
    ms = win.timing_summary()
    print(f"{core.summary()}; per frame: step {ms['step']:.2f} ms, upload {ms['upload']:.2f} ms, "
          f"draw {ms['draw']:.2f} ms")
    return 0
