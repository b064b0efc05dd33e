"""Gaze for the viewer: an eye-tracker stand-in (latency + smoothing) and recorded gaze traces.

Gaze is normalised per eye (0..1, x right, y down), as `Renderer.render(gaze=...)` takes it.
"""

from __future__ import annotations

import math
import os
from collections import deque
from pathlib import Path

import numpy as np

from ..motion.gaze import GazeTrace as MotionGazeTrace
from ..motion.gaze import read_trace, trace_csv
from ..outputs import write_atomic


class GazeFilter:
    """An eye tracker stand-in: what the renderer sees `latency_ms` after the eye moved, then
    exponentially smoothed with time constant `smoothing_ms` (0 = off).

    Latency: a queue of timestamped raw samples; the delayed value at time t is the newest sample
    taken at or before t - latency (the oldest one until the first is that old).
    Smoothing: s += (1 - exp(-dt / tau)) * (delayed - s), exact for any frame time dt.
    """

    def __init__(self, smoothing_ms: float = 0.0, latency_ms: float = 0.0):
        self.smoothing_ms = float(smoothing_ms)
        self.latency_ms = float(latency_ms)
        self.reset()

    def reset(self) -> None:
        self.samples: deque[tuple[float, np.ndarray]] = deque()
        self.value: np.ndarray | None = None
        self.t: float | None = None

    def delayed(self, t: float) -> np.ndarray:
        due = t - self.latency_ms * 1e-3
        while len(self.samples) >= 2 and self.samples[1][0] <= due:
            self.samples.popleft()
        return self.samples[0][1]

    def update(self, t: float, raw) -> np.ndarray:
        """Push the raw sample taken at time t (seconds) and return the gaze to render with now."""
        raw = np.array(raw, dtype=np.float64).reshape(2, 2)
        if self.samples and t < self.samples[-1][0]:
            self.reset()  # the clock went back (trace loop, tests): start afresh
        self.samples.append((float(t), raw))
        target = self.delayed(t)
        tau = self.smoothing_ms * 1e-3
        if self.value is None or tau <= 0.0:
            self.value = target.copy()
        else:
            k = 1.0 - math.exp(-max(t - self.t, 0.0) / tau)
            self.value = self.value + k * (target - self.value)
        self.t = float(t)
        return self.value.copy()


class GazeTrace(MotionGazeTrace):
    """A recorded gaze trace (CSV rows `time, xl, yl, xr, yr` or `time, x, y`; seconds; gaze normalised
    0..1 per eye, y down) as the viewer replays it: linear between samples, looping at its end
    (motion.GazeTrace holds its ends: a clip has a length, the viewer runs on)."""

    @classmethod
    def load(cls, path: str | os.PathLike) -> "GazeTrace":
        """The one reader of gaze traces (motion.read_trace: 't,x,y' or 't,xl,yl,xr,yr'), replayed looping."""
        tr = read_trace(path)
        return cls(tr.times, tr.gaze, tr.path)

    def at(self, t: float) -> np.ndarray:
        """(2, 2) gaze at t seconds after the trace's first sample, looping at its end."""
        if self.duration <= 0.0:
            return self.gaze[0].copy()
        tt = self.times[0] + (t % self.duration)
        flat = self.gaze.reshape(-1, 4)
        return np.array([np.interp(tt, self.times, flat[:, k]) for k in range(4)]).reshape(2, 2)


def gaze_trace_bytes(rows) -> bytes:
    """rows of (t, (2, 2) gaze) -> the CSV text that `GazeTrace.load` reads back."""
    return trace_csv(rows).encode()


def write_gaze_trace(path: str | os.PathLike, rows) -> None:
    """rows of (t, (2, 2) gaze) -> a CSV that `GazeTrace.load` reads back, written whole or not at all."""
    write_atomic(Path(path), gaze_trace_bytes(rows))
