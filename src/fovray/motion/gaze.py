"""Gaze over time: recorded traces (CSV), a fixed gaze, fixation on a world point, and a seeded
synthetic saccade generator.

Every source answers `render_kwargs(t)`: the `gaze=` / `fixate=` arguments of Renderer.render
for the frame at t seconds. Gaze is normalised 0..1 per eye, y down (DESIGN.md).

CSV traces are `t,x,y` (both eyes) or `t,xl,yl,xr,yr` (what the viewer's --record-gaze writes),
with an optional header line and '#' comments; playback interpolates linearly in time and holds
the first and last sample outside the trace (times are the trace's own: the viewer's recordings
start at 0, as clips do).
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from .files import read_text
from .paths import MAX_SECONDS

MAX_TRACE_BYTES = 64 * 1024 * 1024
TRACE_HEADER = ("time", "xl", "yl", "xr", "yr")  # the viewer's (viewer.write_gaze_trace)


class GazeTrace:
    """Per-eye gaze samples: times (n,) seconds, strictly increasing; gaze (n, 2, 2) normalised,
    [sample, eye (left, right), (x, y)]. `events` lists what a generator put in it (else empty)."""

    def __init__(self, times, gaze, path: str | None = None, events=()):
        try:
            self.times = np.asarray(times, dtype=np.float64).reshape(-1)
            g = np.asarray(gaze, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):  # OverflowError: an int too large for a float
            raise FovrayError("gaze trace times / gaze are not usable: allowed numbers") from None
        if g.ndim == 2 and g.shape[1] == 2:  # (n, 2): both eyes alike
            g = np.stack([g, g], axis=1)
        if g.ndim != 3 or g.shape[1:] != (2, 2):
            raise FovrayError(f"gaze trace gaze of shape {g.shape} is not usable: allowed (n, 2) or (n, 2, 2)")
        self.gaze = g
        if len(self.times) == 0 or len(self.times) != len(self.gaze):
            raise FovrayError(f"gaze trace of {len(self.times)} times and {len(self.gaze)} samples is not usable: "
                              "allowed one or more samples, one time each")
        if not (np.all(np.abs(self.times) <= MAX_SECONDS) and np.all(np.diff(self.times) > 0)):
            raise FovrayError(f"gaze trace times are not usable: allowed strictly increasing seconds within "
                              f"+-{MAX_SECONDS:g} (as a head path's)")
        if not (np.all(np.isfinite(self.gaze)) and self.gaze.min() >= 0.0 and self.gaze.max() <= 1.0):
            raise FovrayError("gaze trace gaze is not usable: allowed finite values in 0..1 (normalised per eye)")
        self.path = path
        self.events = list(events)

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    def at(self, t: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """((xl, yl), (xr, yr)) at t seconds, linear between samples, held outside them."""
        flat = self.gaze.reshape(-1, 4)
        v = [float(np.interp(t, self.times, flat[:, k])) for k in range(4)]
        return (v[0], v[1]), (v[2], v[3])

    def render_kwargs(self, t: float) -> dict:
        return {"gaze": self.at(t)}

    def csv_text(self) -> str:
        return trace_csv(zip(self.times, self.gaze))

    def save(self, path: str | os.PathLike) -> None:
        """The viewer's recording format (readable by `fovray view --gaze-trace` and `read_trace`)."""
        from ..outputs import write_atomic

        write_atomic(Path(path), self.csv_text().encode())


def trace_csv(rows) -> str:
    """(t, (2, 2) gaze) rows -> the recording format `read_trace` and the viewer read back."""
    lines = [",".join(TRACE_HEADER)]
    for t, g in rows:
        lines.append(",".join([f"{t:.6f}"] + [f"{v:.6f}" for v in np.asarray(g, dtype=np.float64).ravel()]))
    return "\n".join(lines) + "\n"


def read_trace(path: str | os.PathLike) -> GazeTrace:
    p = Path(path)
    text = read_text(p, "gaze trace", MAX_TRACE_BYTES)
    where = f"gaze trace {str(p)!r}"
    times: list[float] = []
    rows: list[list[float]] = []
    ncols = 0
    reader = csv.reader(text.splitlines())
    header_seen = False
    for row in reader:
        n = reader.line_num
        cells = [c.strip() for c in row]
        if not cells or (len(cells) == 1 and not cells[0]) or cells[0].startswith("#"):
            continue
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            # a header line: only before the first sample, and only names (a sample with a typo in
            # it, '0,0.5,x', is an error, not a header that silently drops the row)
            if not times and not header_seen and not any(_is_float(c) for c in cells):
                header_seen = True
                continue
            bad = next(c for c in cells if not _is_float(c))
            raise FovrayError(f"{where} line {n}: {bad!r} is not a number: allowed rows 't,x,y' or "
                              "'t,xl,yl,xr,yr' of numbers") from None
        if len(vals) not in (3, 5):
            raise FovrayError(f"{where} line {n}: {len(vals)} columns: allowed 3 (t,x,y) or 5 (t,xl,yl,xr,yr)")
        if ncols and len(vals) != ncols:
            raise FovrayError(f"{where} line {n}: {len(vals)} columns, earlier rows have {ncols}: "
                              "allowed the same count on every row")
        ncols = len(vals)
        bad = next((c for c, v in zip(cells, vals) if not math.isfinite(v)), None)
        if bad is not None:
            raise FovrayError(f"{where} line {n}: {bad!r} is not finite: allowed finite numbers")
        off = next((v for v in vals[1:] if not 0.0 <= v <= 1.0), None)
        if off is not None:
            raise FovrayError(f"{where} line {n}: gaze {off:g} is off the display: allowed 0..1 (normalised per eye)")
        if times and vals[0] <= times[-1]:
            raise FovrayError(f"{where} line {n}: time {vals[0]:g} s does not increase "
                              f"(previous {times[-1]:g} s): allowed increasing times")
        times.append(vals[0])
        rows.append(vals[1:] * 2 if ncols == 3 else vals[1:])
    if not times:
        raise FovrayError(f"{where} has no samples: allowed rows 't,x,y' or 't,xl,yl,xr,yr'")
    return GazeTrace(times, np.array(rows).reshape(-1, 2, 2), str(p))


def _is_float(c: str) -> bool:
    try:
        float(c)
        return True
    except ValueError:
        return False


class FixedGaze:
    """The same gaze every frame: None (the display centres), (x, y) or ((xl, yl), (xr, yr))."""

    def __init__(self, gaze=None):
        self.gaze = gaze

    def render_kwargs(self, t: float) -> dict:
        return {"gaze": self.gaze}


class Fixation:
    """Both eyes fixate a world point: the renderer projects it into each eye every frame, so the
    gaze follows the point as the head moves."""

    def __init__(self, point, name: str | None = None):
        try:
            p = np.asarray(point, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            p = np.zeros(0)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise FovrayError(f"fixation point {point!r} is not usable: allowed 3 finite numbers")
        self.point, self.name = p, name

    @classmethod
    def on_target(cls, scene, name: str) -> "Fixation":
        return cls(scene.gaze_target(name).position, name)

    def render_kwargs(self, t: float) -> dict:
        return {"fixate": tuple(self.point)}


# ---- synthetic saccades -----------------------------------------------------------------------

MAIN_SEQ_MS = 21.0  # saccade duration = 21 ms + 2.2 ms per degree (the main sequence, Carpenter 1988)
MAIN_SEQ_MS_PER_DEG = 2.2


def _eye_dirs(xy, vfov_deg: float, width: int, height: int) -> np.ndarray:
    """Normalised display (x, y) -> unit view directions in the eye's frame (x right, y up, z forward)."""
    xy = np.asarray(xy, float)
    inv_f = 2.0 * math.tan(math.radians(vfov_deg) / 2.0) / height
    a = (xy[..., 0] * width - 0.5 * width) * inv_f
    b = -(xy[..., 1] * height - 0.5 * height) * inv_f
    d = np.stack([a, b, np.ones_like(a)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _eye_xy(d, vfov_deg: float, width: int, height: int) -> np.ndarray:
    d = np.asarray(d, float)
    f = 0.5 * height / math.tan(math.radians(vfov_deg) / 2.0)
    x = (0.5 * width + f * d[..., 0] / d[..., 2]) / width
    y = (0.5 * height - f * d[..., 1] / d[..., 2]) / height
    return np.stack([x, y], axis=-1)


def angular_speed_deg_s(trace: GazeTrace, vfov_deg: float, width: int, height: int, eye: int = 0) -> np.ndarray:
    """Angular speed between consecutive samples of one eye, degrees per second (n - 1,)."""
    d = _eye_dirs(trace.gaze[:, eye], vfov_deg, width, height)
    cos = np.clip(np.sum(d[1:] * d[:-1], axis=-1), -1.0, 1.0)
    return np.degrees(np.arccos(cos)) / np.diff(trace.times)


def _turn(d0: np.ndarray, d1: np.ndarray, u: float) -> np.ndarray:
    """Unit vector a fraction u of the way along the great circle from d0 to d1."""
    th = math.acos(max(-1.0, min(1.0, float(d0 @ d1))))
    if th < 1e-12:
        return d0
    return (math.sin((1 - u) * th) * d0 + math.sin(u * th) * d1) / math.sin(th)


def _offset(d0: np.ndarray, deg: float, theta: float) -> np.ndarray:
    """d0 turned by `deg` towards the image-plane direction theta (0 = right, pi/2 = up)."""
    right = np.cross([0.0, 1.0, 0.0], d0)
    right /= np.linalg.norm(right)
    up = np.cross(d0, right)
    e = math.cos(theta) * right + math.sin(theta) * up
    a = math.radians(deg)
    return math.cos(a) * d0 + math.sin(a) * e


def saccade_trace(seed: int, duration: float, *, vfov_deg: float, width: int, height: int,
                  rate_hz: float = 1000.0, fixation_s=(0.2, 0.4), amplitude_deg=(2.0, 12.0),
                  max_speed_deg_s: float = 300.0, drift_deg_s: float = 0.3, start=(0.5, 0.5),
                  margin: float = 0.1) -> GazeTrace:
    """A synthetic trace of `duration` seconds, both eyes alike, sampled at `rate_hz`.

    Fixations last uniformly `fixation_s` seconds and drift slowly (a random direction, up to
    `drift_deg_s`); saccades between them have a uniform random amplitude in `amplitude_deg` and
    direction, land within `margin` of the display's edges, last the main sequence's
    21 + 2.2 * A ms (longer where that would exceed `max_speed_deg_s`), and follow a raised-cosine
    velocity profile (peak 2 A / D) along the great circle. Angles are converted to display units
    through the eye's projection (`vfov_deg`, `width` x `height` per eye). Same seed, same trace."""
    for label, v, lo, hi in (("duration", duration, 0.0, 3600.0), ("rate", rate_hz, 1.0, 100000.0),
                             ("vfov", vfov_deg, 1.0, 170.0), ("max saccade speed", max_speed_deg_s, 1.0, 2000.0),
                             ("drift", drift_deg_s, 0.0, 100.0), ("margin", margin, 0.0, 0.45)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
            raise FovrayError(f"saccade {label} {v!r} is out of range: allowed {lo:g}..{hi:g}")
    f0, f1 = fixation_s
    a0, a1 = amplitude_deg
    if not (0 < f0 <= f1 and 0 < a0 <= a1 < 90):
        raise FovrayError(f"saccade fixation {fixation_s!r} s / amplitude {amplitude_deg!r} deg are not usable: "
                          "allowed 0 < lo <= hi (amplitudes under 90 deg)")
    rng = np.random.default_rng(seed)
    box = (margin, 1.0 - margin)

    def inside(d) -> bool:
        if d[2] <= 1e-6:
            return False
        x, y = _eye_xy(d, vfov_deg, width, height)
        return box[0] <= x <= box[1] and box[0] <= y <= box[1]

    d = _eye_dirs(np.clip(np.asarray(start, float), *box), vfov_deg, width, height)
    segments, events, t = [], [], 0.0
    while t < duration:
        fix = float(rng.uniform(f0, f1))
        speed = float(rng.uniform(0.0, drift_deg_s))
        theta = float(rng.uniform(0.0, 2 * math.pi))
        d_end = _offset(d, speed * fix, theta)
        if not inside(d_end):  # drifting off the box: drift back the other way
            d_end = _offset(d, speed * fix, theta + math.pi)
        segments.append((t, t + fix, d, d_end, None))
        events.append({"kind": "fixation", "t0": t, "t1": min(t + fix, duration), "truncated": t + fix > duration})
        t, d = t + fix, d_end
        if t >= duration:
            break
        for _ in range(64):
            target = _offset(d, float(rng.uniform(a0, a1)), float(rng.uniform(0.0, 2 * math.pi)))
            if inside(target):
                break
        else:  # the display is too small for these amplitudes: jump to a point in the box
            target = _eye_dirs(rng.uniform(*box, size=2), vfov_deg, width, height)
        amp = math.degrees(math.acos(max(-1.0, min(1.0, float(d @ target)))))
        dur = max((MAIN_SEQ_MS + MAIN_SEQ_MS_PER_DEG * amp) / 1000.0, 2.0 * amp / max_speed_deg_s)
        segments.append((t, t + dur, d, target, amp))
        events.append({"kind": "saccade", "t0": t, "t1": min(t + dur, duration), "truncated": t + dur > duration,
                       "amplitude_deg": amp, "peak_deg_s": 2.0 * amp / dur})
        t, d = t + dur, target
    n = max(2, int(math.floor(duration * rate_hz + 1e-9)) + 1)
    times = np.arange(n) / rate_hz
    dirs = np.empty((n, 3))
    k = 0
    for i, ts in enumerate(times):
        while k < len(segments) - 1 and ts >= segments[k][1]:
            k += 1
        s0, s1, da, db, amp = segments[k]
        u = min(max((ts - s0) / (s1 - s0), 0.0), 1.0)
        if amp is not None:  # raised-cosine velocity: the fraction of the amplitude covered
            u = u - math.sin(2 * math.pi * u) / (2 * math.pi)
        dirs[i] = _turn(da, db, u)
    xy = np.clip(_eye_xy(dirs, vfov_deg, width, height), 0.0, 1.0)
    return GazeTrace(times, np.stack([xy, xy], axis=1), f"saccades:{seed}", events)
