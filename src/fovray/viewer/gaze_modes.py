"""The viewer's gaze: its four modes (mouse, fixed, fixate, trace), the scene's gaze targets, the
simulated tracker's latency and smoothing, and the recordings. A part of ViewerState (its base
class), apart because it is its own state machine; it uses the state's `say`, `mouse_px`,
`pick_pending`, `head` and recordings."""

from __future__ import annotations

import math

import numpy as np

from ..errors import FovrayError
from .fly import copy_head
from .gaze import GazeFilter, GazeTrace

GAZE_MODES = ("mouse", "fixed", "fixate", "trace")
SMOOTHING_STEPS_MS = (0, 10, 20, 50, 100, 200, 500)
LATENCY_STEPS_MS = (0, 5, 10, 20, 35, 50, 75, 100, 150, 200, 300, 500)


class GazeModes:
    """The gaze half of ViewerState: its keys' methods and the gaze a frame renders with."""

    def init_gaze(self, gaze_mode: str, gaze, fixate, gaze_targets, trace: GazeTrace | None,
                  smoothing_ms: float, latency_ms: float) -> None:
        if gaze_mode not in GAZE_MODES:
            raise FovrayError(f"gaze mode {gaze_mode!r} is unknown: allowed {', '.join(GAZE_MODES)}")
        if gaze_mode == "trace" and trace is None:
            raise FovrayError("gaze mode 'trace' needs a trace: pass --gaze-trace FILE")
        self.gaze_mode = gaze_mode
        g = np.full((2, 2), 0.5) if gaze is None else np.array(gaze, float)
        self.fixed_gaze = np.stack([g, g]) if g.shape == (2,) else g.reshape(2, 2)
        self.mouse_gaze = self.fixed_gaze.copy()
        self.fixate_point = None if fixate is None else np.asarray(fixate, float)
        if gaze_mode == "fixate" and self.fixate_point is None:
            raise FovrayError("gaze mode 'fixate' needs a point: pass --fixate x,y,z or a gaze target name")
        self.gaze_targets = list(gaze_targets)  # [(name, position)]
        self.target_index = -1
        self.trace, self.trace_t0 = trace, None
        self.filter = GazeFilter(smoothing_ms, latency_ms)
        self.raw = self.fixed_gaze.copy()  # last raw and filtered gaze, for the HUD markers
        self.gaze = self.fixed_gaze.copy()
        self.recording: list | None = None  # (t, raw gaze) per frame, for --record-gaze
        self.path_recording: list | None = None  # (t, head pose) per frame, for --record-path

    def cycle_gaze_mode(self) -> None:
        modes = [m for m in GAZE_MODES if (m != "fixate" or self.fixate_point is not None)
                 and (m != "trace" or self.trace is not None)]
        i = modes.index(self.gaze_mode) if self.gaze_mode in modes else -1
        self.set_gaze_mode(modes[(i + 1) % len(modes)])

    def set_gaze_mode(self, mode: str) -> None:
        if mode == "fixed" and self.gaze_mode != "fixed":
            self.fixed_gaze = np.full((2, 2), 0.5)  # G pins the gaze to the centre
        self.gaze_mode = mode
        self.trace_t0 = None
        self.say(f"gaze: {mode}")

    def request_pick(self) -> None:
        """F: the core looks up the world point under the mouse after this frame (needs its buffers)."""
        if self.mouse_px is None:
            self.fixate_first_target("the mouse is not over the image")
            return
        self.pick_pending = True

    def picked(self, point) -> None:
        """The core's answer to request_pick: a world point, or None (background under the mouse)."""
        self.pick_pending = False
        if point is None:
            self.fixate_first_target("nothing under the mouse")
            return
        self.fixate_point = np.asarray(point, float)
        self.gaze_mode = "fixate"
        self.say("fixate " + ", ".join(f"{v:.2f}" for v in self.fixate_point))

    def fixate_first_target(self, why: str) -> None:
        if not self.gaze_targets:
            self.say(f"{why} and the scene has no gaze targets")
            return
        self.target_index = -1
        self.next_gaze_target(why + ": ")

    def next_gaze_target(self, prefix: str = "") -> None:
        if not self.gaze_targets:
            self.say("the scene has no gaze targets")
            return
        self.target_index = (self.target_index + 1) % len(self.gaze_targets)
        name, pos = self.gaze_targets[self.target_index]
        self.fixate_point = np.asarray(pos, float)
        self.gaze_mode = "fixate"
        self.say(f"{prefix}fixate gaze target {name!r}")

    def step_smoothing(self, direction: int) -> None:
        self.filter.smoothing_ms = _step_list(SMOOTHING_STEPS_MS, self.filter.smoothing_ms, direction)

    def step_latency(self, direction: int) -> None:
        self.filter.latency_ms = _step_list(LATENCY_STEPS_MS, self.filter.latency_ms, direction)

    def raw_gaze(self, now: float, eyes=None) -> np.ndarray:
        """(2, 2) normalised gaze the 'eye tracker' measures now, before latency and smoothing."""
        if self.gaze_mode == "mouse":
            return self.mouse_gaze.copy()
        if self.gaze_mode == "fixed":
            return self.fixed_gaze.copy()
        if self.gaze_mode == "trace":
            if self.trace_t0 is None:
                self.trace_t0 = now
            return self.trace.at(now - self.trace_t0)
        out = np.full((2, 2), 0.5)
        for i, e in enumerate(eyes or ()):
            x, y, z = e.project(self.fixate_point)
            if z > 0 and math.isfinite(x) and math.isfinite(y):  # behind the eye: look ahead
                out[i] = (min(1.0, max(0.0, x / e.width)), min(1.0, max(0.0, y / e.height)))
        return out

    def gaze_at(self, now: float, eyes=None) -> np.ndarray:
        """The gaze to render with at time `now` (seconds): raw, then latency, then smoothing."""
        self.raw = self.raw_gaze(now, eyes)
        if self.recording is not None:
            self.recording.append((now, self.raw.copy()))
        if self.path_recording is not None:  # the same frames' times: gaze and path replay together
            self.path_recording.append((now, copy_head(self.head)))
        self.gaze = np.clip(self.filter.update(now, self.raw), 0.0, 1.0)
        return self.gaze


def _step_list(steps, value: float, direction: int) -> float:
    if direction > 0:
        bigger = [s for s in steps if s > value + 1e-9]
        return float(bigger[0] if bigger else steps[-1])
    smaller = [s for s in steps if s < value - 1e-9]
    return float(smaller[-1] if smaller else steps[0])
