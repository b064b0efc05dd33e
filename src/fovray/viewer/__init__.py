"""`fovray view`: the interactive viewer, in layers so that all but the window test headless.

  state   ViewerState: knobs (one frozen Foveation), display, mouse, key -> method table (BINDINGS, keys_help)
  gaze_modes  GazeModes, ViewerState's base: the gaze modes, gaze targets, tracker latency, recordings
  gaze    GazeFilter (latency + smoothing), GazeTrace, write_gaze_trace
  fly     the fly camera: fly, turn, head_angles
  core    ViewerCore: Renderer + state -> one frame per step, the present kernel (Warp)
  window  ViewerWindow (pyglet): texture upload (CUDA-GL interop on the GPU), HUD, events
  app     run_viewer, state_from_args: from `fovray view`'s options to a running window

Importing this package loads no pyglet and no viewer kernels: `core`, `window` and `app` are imported by
name where they are used.
"""

from .fly import copy_head, fly, head_angles, turn
from .gaze import GazeFilter, GazeTrace, gaze_trace_bytes, write_gaze_trace
from .state import (
    ALPHA_MAX,
    ALPHA_MIN,
    BINDINGS,
    BLUR_MAX,
    BLUR_MIN,
    GAZE_MODES,
    IPD_MAX,
    IPD_MIN,
    LATENCY_STEPS_MS,
    LAYOUTS,
    LENSES,
    RATIO_MAX,
    RATIO_MIN,
    SMOOTHING_STEPS_MS,
    VIEWS,
    Binding,
    ViewerState,
    fit_rect,
    keys_help,
)

__all__ = [
    "ALPHA_MAX", "ALPHA_MIN", "BINDINGS", "BLUR_MAX", "BLUR_MIN", "GAZE_MODES", "IPD_MAX", "IPD_MIN",
    "LATENCY_STEPS_MS", "LAYOUTS", "LENSES", "RATIO_MAX", "RATIO_MIN", "SMOOTHING_STEPS_MS", "VIEWS", "Binding",
    "GazeFilter", "GazeTrace", "ViewerState", "copy_head", "fit_rect", "fly", "gaze_trace_bytes", "head_angles",
    "keys_help", "turn", "write_gaze_trace",
]
