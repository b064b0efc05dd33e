"""Head paths: where the head is and where it looks at each instant of a clip.

A path is a list of keyframes (t, position, target, up). Between keys the position follows a
cubic Hermite spline with Catmull-Rom tangents on the key *times* (a non-uniform Catmull-Rom
spline knotted at t): it passes through every key and its velocity is continuous in time (C1).
The centripetal variant spaces its knots by the square root of the chord length instead, which
makes it C1 in a curve parameter but not in time once each segment is mapped onto its key
interval, and a head path is about speed as much as shape. The look frame (forward, up) is a unit
quaternion per key, slerped along the shortest arc; the distance to the target is interpolated
linearly, so target = position + distance * forward.

Built-in paths (`still`, `pan`, `orbit`, `walk`) are made relative to a base head pose, usually
the scene's camera; they are sampled into keys densely enough that the spline and the slerp
reproduce the analytic motion (exactly at the keys).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..display.camera import HeadPose
from ..errors import FovrayError
from .files import read_text

MAX_PATH_BYTES = 16 * 1024 * 1024
BUILTIN_PATHS = ("still", "pan", "orbit", "walk")
BUILTIN_SECONDS = 2.0
BUILTIN_KEYS_PER_S = 120  # dense enough that slerp between keys follows the sine sweeps closely
PAN_DEG = 15.0
ORBIT_DEG = 30.0
WALK_SPEED = 1.2  # m/s, a relaxed walk
WALK_BOB = 0.02  # m, half the vertical excursion of the head over a stride
WALK_STEP_HZ = 2.0  # steps per second: the head bobs once per step
WALK_ROOM_DIAG = 10.0  # m: scenes smaller than this walk proportionally slower (units may not be metres)


# ---- quaternions (w, x, y, z) of the look frame ------------------------------------------------


def frame_matrix(forward, up) -> np.ndarray:
    """Columns right, up, -forward (the camera's local x, y, z in world space): a rotation; of
    (n, 3) forwards and ups, the (n, 3, 3) rotations."""
    f = np.asarray(forward, float)
    f = f / np.linalg.norm(f, axis=-1, keepdims=True)
    r = np.cross(f, np.asarray(up, float))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    return np.stack([r, np.cross(r, f), -f], axis=-1)


def quat_from_matrix(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's branch on the largest term)."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def matrix_from_quat(q) -> np.ndarray:
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def slerp(q0, q1, u: float) -> np.ndarray:
    """Constant-angular-speed interpolation from q0 (u = 0) to q1 (u = 1) along the shorter arc."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    d = float(q0 @ q1)
    if d < 0.0:  # q and -q are the same rotation: go the short way
        q1, d = -q1, -d
    if d > 0.9995:  # nearly equal: the sine ratio is ill-conditioned, a normalised lerp is as good
        q = q0 + u * (q1 - q0)
        return q / np.linalg.norm(q)
    th = math.acos(min(1.0, d))
    return (math.sin((1 - u) * th) * q0 + math.sin(u * th) * q1) / math.sin(th)


def rotate(v, axis, deg: float) -> np.ndarray:
    """Rodrigues: v turned by deg about the unit axis (right-handed)."""
    v, k = np.asarray(v, float), np.asarray(axis, float) / np.linalg.norm(axis)
    a = math.radians(deg)
    return v * math.cos(a) + np.cross(k, v) * math.sin(a) + k * (k @ v) * (1 - math.cos(a))


# ---- the path ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Key:
    t: float
    position: np.ndarray
    target: np.ndarray
    up: np.ndarray


def _finite(x) -> bool:
    """A real, finite number (not a bool; a JSON integer too large for a float counts as infinite)."""
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


# Bounds that keep the spline's arithmetic finite (a segment's velocity is a coordinate difference
# over a time difference): far beyond any recording or scene.
MAX_SECONDS, MIN_STEP_S, MAX_COORD = 1e7, 1e-6, 1e6


def check_key(where: str, t, position, target, up, previous_t=None) -> None:
    """One line naming the bad value of a key: t finite and increasing, vectors finite, the target
    away from the position, up not along the view direction."""
    if not (_finite(t) and abs(float(t)) <= MAX_SECONDS):
        raise FovrayError(f"{where}: t {_short(t)} is not usable: allowed a finite number of seconds, "
                          f"-{MAX_SECONDS:g}..{MAX_SECONDS:g}")
    if previous_t is not None and not t >= previous_t + MIN_STEP_S:
        raise FovrayError(f"{where}: t {t!r} does not increase (previous key {previous_t!r}): allowed t at least "
                          f"{MIN_STEP_S:g} s after the previous key's")
    for name, v in (("position", position), ("target", target), ("up", up)):
        a = v.tolist() if isinstance(v, np.ndarray) else v
        if not (isinstance(a, (list, tuple)) and len(a) == 3 and all(_finite(x) and abs(float(x)) <= MAX_COORD for x in a)):
            raise FovrayError(f"{where}: {name} {_short(v)} is not usable: allowed 3 finite numbers [x, y, z], "
                              f"each within +-{MAX_COORD:g}")
    # plain floats: numpy's per-call overhead on 3-vectors made a recording of 180k keys load in 30 s
    fx, fy, fz = (float(target[i]) - float(position[i]) for i in range(3))
    ux, uy, uz = (float(up[i]) for i in range(3))
    fn, un = math.sqrt(fx * fx + fy * fy + fz * fz), math.sqrt(ux * ux + uy * uy + uz * uz)
    if fn < 1e-9:
        raise FovrayError(f"{where}: target {_short(target)} equals position: allowed a target away from the head")
    cx, cy, cz = fy * uz - fz * uy, fz * ux - fx * uz, fx * uy - fy * ux
    if un < 1e-12 or math.sqrt(cx * cx + cy * cy + cz * cz) / (fn * un) < 1e-6:
        raise FovrayError(f"{where}: up {_short(up)} is parallel to the view direction (or zero): "
                          "allowed any other direction")


class HeadPath:
    """Keyframed head motion; `at(t)` is the HeadPose at t seconds (held at the first and last key
    outside them). Consecutive keys should turn the head by less than 180 degrees: slerp takes
    the shorter way round."""

    def __init__(self, keys: list[Key], name: str = "path", lines=None):
        """lines: each key's line in the file it came from, for the messages (read_path)."""
        if not keys:
            raise FovrayError(f"head path {name!r} has no keys: allowed one or more {{t, position, target, up}}")
        for i, k in enumerate(keys):
            line = f" (line {lines[i]})" if lines is not None and lines[i] else ""
            check_key(f"head path {name!r} key {i}{line}", k.t, k.position, k.target, k.up,
                      keys[i - 1].t if i else None)
        keys = [Key(float(k.t), *(np.array(v, float) for v in (k.position, k.target, k.up))) for k in keys]
        self.keys = keys
        self.name = name
        self.times = np.array([k.t for k in keys], float)
        self.positions = np.array([k.position for k in keys], float)
        fwd = np.array([k.target - k.position for k in keys], float)
        self.distances = np.linalg.norm(fwd, axis=1)
        ups = np.array([k.up for k in keys], float)
        self.quats = np.array([quat_from_matrix(m) for m in frame_matrix(fwd, ups)])
        self._tangents = self._catmull_rom_tangents()

    @classmethod
    def from_poses(cls, rows, name: str = "recording") -> "HeadPath":
        """A path through recorded (t, HeadPose) rows, e.g. a viewer session (save() writes it)."""
        return cls([Key(float(t), np.array(h.position, float), np.array(h.target, float), np.array(h.up, float))
                    for t, h in rows], name)

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    def _catmull_rom_tangents(self) -> np.ndarray:
        t, p = self.times, self.positions
        n = len(t)
        m = np.zeros_like(p)
        if n < 2:
            return m
        v = np.diff(p, axis=0) / np.diff(t)[:, None]  # mean velocity over each segment
        m[0], m[-1] = v[0], v[-1]
        for i in range(1, n - 1):
            # The non-uniform Catmull-Rom tangent: the segments' velocities weighted by the *other*
            # segment's length, i.e. the derivative of the parabola through the three keys.
            h0, h1 = t[i] - t[i - 1], t[i + 1] - t[i]
            m[i] = (h1 * v[i - 1] + h0 * v[i]) / (h0 + h1)
        return m

    def _segment(self, t: float) -> tuple[int, float]:
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        i = min(max(i, 0), len(self.times) - 2)
        return i, (t - self.times[i]) / (self.times[i + 1] - self.times[i])

    def at(self, t: float) -> HeadPose:
        t = float(t)
        if not math.isfinite(t):
            raise FovrayError(f"time {t!r} s is not usable: allowed a finite number of seconds")
        if len(self.keys) == 1 or t <= self.times[0]:
            return self._pose(self.positions[0], self.quats[0], self.distances[0])
        if t >= self.times[-1]:
            return self._pose(self.positions[-1], self.quats[-1], self.distances[-1])
        i, u = self._segment(t)
        h = self.times[i + 1] - self.times[i]
        u2, u3 = u * u, u * u * u
        p = ((2 * u3 - 3 * u2 + 1) * self.positions[i] + (u3 - 2 * u2 + u) * h * self._tangents[i]
             + (-2 * u3 + 3 * u2) * self.positions[i + 1] + (u3 - u2) * h * self._tangents[i + 1])
        q = slerp(self.quats[i], self.quats[i + 1], u)
        d = (1 - u) * self.distances[i] + u * self.distances[i + 1]
        return self._pose(p, q, d)

    @staticmethod
    def _pose(p, q, d) -> HeadPose:
        m = matrix_from_quat(q)
        return HeadPose(np.array(p, float), p - d * m[:, 2], np.array(m[:, 1]))

    def to_json(self) -> dict:
        return {"keys": [{"t": k.t, "position": np.asarray(k.position).tolist(),
                          "target": np.asarray(k.target).tolist(), "up": np.asarray(k.up).tolist()}
                         for k in self.keys]}

    def save(self, path: str | os.PathLike) -> None:
        from ..outputs import write_atomic

        write_atomic(Path(path), (json.dumps(self.to_json(), indent=1) + "\n").encode())


# ---- built-in paths ---------------------------------------------------------------------------


def _sampled(name: str, pose_at) -> HeadPath:
    n = int(round(BUILTIN_SECONDS * BUILTIN_KEYS_PER_S))
    keys = []
    for i in range(n + 1):
        t = BUILTIN_SECONDS * i / n
        p, tgt, up = pose_at(t)
        keys.append(Key(t, np.asarray(p, float), np.asarray(tgt, float), np.asarray(up, float)))
    return HeadPath(keys, name)


def builtin_path(name: str, base: HeadPose, scene_diag: float | None = None) -> HeadPath:
    """One of BUILTIN_PATHS, relative to `base` (2 s each):
    still: the base pose; pan: yaw sin-swept +-15 deg about the head's up axis (one period);
    orbit: 30 deg around the look target at its distance, about the base's up vector, at a
    constant rate; walk: forward (along the ground plane) at 1.2 m/s with a bob of 2 cm per step,
    slower in scenes whose diagonal is under 10 units."""
    if name not in BUILTIN_PATHS:
        raise FovrayError(f"head path {name!r} is unknown: allowed {', '.join(BUILTIN_PATHS)} or a JSON file")
    pos, tgt = np.asarray(base.position, float), np.asarray(base.target, float)
    forward, up, _ = base.frame()  # raises a one-line error for a degenerate base pose
    world_up = np.asarray(base.up, float) / np.linalg.norm(base.up)
    dist = float(np.linalg.norm(tgt - pos))
    if name == "still":
        return HeadPath([Key(0.0, pos, tgt, up), Key(BUILTIN_SECONDS, pos, tgt, up)], name)
    if name == "pan":
        def pan(t):
            yaw = PAN_DEG * math.sin(2 * math.pi * t / BUILTIN_SECONDS)
            return pos, pos + dist * rotate(forward, up, yaw), up
        return _sampled(name, pan)
    if name == "orbit":
        def orbit(t):
            a = ORBIT_DEG * t / BUILTIN_SECONDS
            return tgt + rotate(pos - tgt, world_up, a), tgt, world_up
        return _sampled(name, orbit)
    scale = 1.0 if scene_diag is None else min(1.0, max(float(scene_diag), 0.0) / WALK_ROOM_DIAG)
    ground = forward - (forward @ world_up) * world_up
    if np.linalg.norm(ground) < 1e-6:  # looking straight down or up: walk towards the head's up
        ground = up - (up @ world_up) * world_up
    ground /= np.linalg.norm(ground)

    def walk(t):
        off = scale * (WALK_SPEED * t * ground + WALK_BOB * math.sin(2 * math.pi * WALK_STEP_HZ * t) * world_up)
        return pos + off, tgt + off, np.asarray(base.up, float)
    return _sampled(name, walk)


# ---- JSON files -------------------------------------------------------------------------------


class _Obj(dict):
    """A JSON object that remembers the line it starts on (for error messages)."""

    line = 0


def _json_with_lines(text: str):
    """json.loads, but each object is an _Obj carrying its line number. Uses the pure-Python
    scanner, whose object parser can be wrapped; files are capped so its speed does not matter."""
    import bisect
    import re
    from json import decoder, scanner

    dec = json.JSONDecoder()
    newlines = [m.start() for m in re.finditer("\n", text)]  # counting them per object is quadratic

    def parse_object(s_and_end, *rest):
        end = s_and_end[1]
        obj, new_end = decoder.JSONObject(s_and_end, *rest)
        o = _Obj(obj)
        o.line = bisect.bisect_left(newlines, end) + 1
        return o, new_end

    dec.parse_object = parse_object
    dec.scan_once = scanner.py_make_scanner(dec)
    return dec.decode(text)


def _short(v) -> str:
    if isinstance(v, np.ndarray):
        v = v.tolist()
    try:
        s = repr(v) if isinstance(v, float) else json.dumps(v)
    except (TypeError, ValueError):
        s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def read_path(path: str | os.PathLike) -> HeadPath:
    """A JSON head path: {"keys": [{"t", "position", "target", "up"}, ...]} or the bare list."""
    p = Path(path)
    text = read_text(p, "head path", MAX_PATH_BYTES)
    try:
        doc = _json_with_lines(text)
    except json.JSONDecodeError as exc:
        raise FovrayError(f"head path {str(p)!r} line {exc.lineno} column {exc.colno}: not JSON ({exc.msg})") from None
    except ValueError as exc:  # e.g. an integer literal beyond Python's digit limit
        raise FovrayError(f"head path {str(p)!r}: not usable JSON ({str(exc).splitlines()[0][:80]})") from None
    except RecursionError:
        raise FovrayError(f"head path {str(p)!r}: nested too deeply: allowed {{\"keys\": [...]}}") from None
    keys_doc = doc.get("keys") if isinstance(doc, dict) else doc
    if not isinstance(keys_doc, list) or not keys_doc:
        raise FovrayError(f"head path {str(p)!r}: expected {{\"keys\": [{{t, position, target, up}}, ...]}} "
                          "or that list, with at least one key")
    keys: list[Key] = []
    lines: list[int] = []
    for i, k in enumerate(keys_doc):
        line = getattr(k, "line", 0)
        where = f"head path {str(p)!r} key {i}" + (f" (line {line})" if line else "")
        if not isinstance(k, dict):
            raise FovrayError(f"{where}: {_short(k)} is not usable: allowed an object {{t, position, target, up}}")
        missing = [n for n in ("t", "position", "target", "up") if n not in k]
        if missing:
            raise FovrayError(f"{where}: missing {', '.join(missing)}: allowed {{t, position, target, up}}")
        extra = sorted(set(k) - {"t", "position", "target", "up"})
        if extra:
            raise FovrayError(f"{where}: field {extra[0]!r} is unknown: allowed t, position, target, up")
        keys.append(Key(k["t"], k["position"], k["target"], k["up"]))  # HeadPath checks the values
        lines.append(line)
    return HeadPath(keys, str(p), lines)


def load_path(spec: str, base_head: HeadPose | None, scene_diag: float | None = None) -> HeadPath:
    """A built-in path name (relative to `base_head`) or a JSON file (absolute world poses)."""
    if spec in BUILTIN_PATHS:
        if base_head is None:
            raise FovrayError(f"head path {spec!r} is relative to the scene camera, and the scene has none: "
                              "pass a camera or a JSON path")
        return builtin_path(spec, base_head, scene_diag)
    if not os.path.lexists(spec):
        raise FovrayError(f"head path {spec!r} is neither a built-in nor a file: allowed "
                          f"{', '.join(BUILTIN_PATHS)} or a JSON file")
    return read_path(spec)
