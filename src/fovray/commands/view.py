"""`fovray view`: an interactive window (fovray.viewer runs it once the options are checked)."""

from __future__ import annotations

import argparse
import sys

from ..options import add_frame_arguments


def add_parser(sub):
    from ..viewer.state import GAZE_MODES, LAYOUTS, VIEWS, keys_help

    v = sub.add_parser("view", help="interactive window: fly, move the gaze, turn the knobs live",
                       description="Open a window showing the side-by-side stereo frame, rendered every frame "
                                   "by the same Renderer as `fovray render`. Needs a display and pyglet "
                                   "(pip install 'fovray[viewer]').",
                       epilog="keys:\n" + keys_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    add_frame_arguments(v)
    g = v.add_argument_group("viewer")
    g.add_argument("--gaze-mode", choices=GAZE_MODES,
                   help="gaze source (default: mouse; fixed with --gaze, fixate with --fixate, trace with --gaze-trace)")
    g.add_argument("--gaze-trace", help="replay a gaze trace: CSV rows 'time, xl, yl, xr, yr' (seconds, normalised)")
    g.add_argument("--record-gaze", help="write the raw gaze of every frame to this CSV on exit (replayable)")
    g.add_argument("--record-path", help="write the head pose of every frame to this JSON path on exit "
                                         "(`fovray video --path FILE --gaze-trace GAZE` replays the session)")
    g.add_argument("--gaze-smoothing", type=float, default=0.0, help="exponential gaze smoothing time constant, ms (default 0)")
    g.add_argument("--gaze-latency", type=float, default=0.0, help="eye-tracker latency, ms (default 0)")
    g.add_argument("--view", choices=VIEWS, default="final", help="buffer shown (default final)")
    g.add_argument("--eye", choices=LAYOUTS, default="stereo", help="both eyes or one (default stereo)")
    g.add_argument("--scale", type=float, help="window pixels per frame pixel (default: fit 1280x800)")
    g.add_argument("--profile-every", type=int, default=30, help="time each pass every N frames, 0 = never (default 30)")
    g.add_argument("--shots", default=".", help="folder for screenshots (default .)")
    g.add_argument("--frames", type=int, default=0, help="close after N frames (default 0: when the window closes)")
    g.add_argument("--max-fps", type=float, default=120.0, help="frame rate cap (default 120)")
    g.add_argument("--vsync", action="store_true", help="wait for vertical sync")
    g.add_argument("--no-interop", action="store_true", help="on CUDA, upload through the host instead of CUDA-GL interop")
    return v


def run(args) -> int:
    from ..viewer.app import run_viewer

    return run_viewer(args, notice=None if getattr(args, "quiet", False) else sys.stderr)
