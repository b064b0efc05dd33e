"""Headsets as runtimes report them: per-eye asymmetric frusta, eye-to-head poses, hidden area.

A `Headset` holds two `EyeView`s (left, right), each what an OpenXR runtime gives per view: an
`XrFovf` (radians), the recommended render-target size, the eye's `XrPosef` in head coordinates
(metres, x right, y up, z back; unit quaternion (x, y, z, w) rotating eye-frame vectors into the
head frame) and the hidden area: triangles of target pixels the lens never shows (docs/headsets.md).

Target pixels (DESIGN.md "Stereo"): continuous (x, y) in [0, W] x [0, H], y down, centres at +0.5;
(x, y) looks along the eye-frame direction (tan_x, tan_y, -1), tan_x = tan L + (x / W)(tan R - tan L),
tan_y = tan U - (y / H)(tan U - tan D). As pinhole intrinsics: fx = W / (tan R - tan L), cx = -tan L fx,
fy = H / (tan U - tan D), cy = tan U fy. The optical axis lands on (cx, cy): the default gaze unless a
lens centre is given.

The JSON files and presets (fovray.headset/1) are read and checked by headset_file.py; the
model checks its own values, so the Python API is held to the file's rules.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import FovrayError
from .hidden_area import hidden_area_mask, hidden_fraction, mesh_area, outline_hidden_area, triangle_mask  # noqa: F401

SCHEMA = "fovray.headset/1"
MIN_SIZE, MAX_SIZE = 8, 16384
HALF_PI = math.pi / 2 - 1e-6  # pinhole.Intrinsics.from_fov's margin: tan stays finite


# --------------------------------------------------------------------------------------- model

@dataclass(frozen=True)
class Fov:
    """An XrFovf: the angles of the frustum's four edges from the view axis, radians (left, down < 0)."""

    angle_left: float
    angle_right: float
    angle_up: float
    angle_down: float

    def tangents(self) -> tuple[float, float, float, float]:
        """(tan left, tan right, tan up, tan down)."""
        return (math.tan(self.angle_left), math.tan(self.angle_right),
                math.tan(self.angle_up), math.tan(self.angle_down))

    def mirrored(self) -> "Fov":
        """The other eye's frustum of a left/right-symmetric headset."""
        return Fov(-self.angle_right, -self.angle_left, self.angle_up, self.angle_down)


@dataclass(frozen=True)
class Pose:
    """Eye-to-head pose: position (metres; x right, y up, z back) and unit quaternion (x, y, z, w)."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    def rotation(self) -> np.ndarray:
        """3x3 matrix taking eye-frame vectors to head-frame vectors."""
        x, y, z, w = self.orientation
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def mounted_frame(axes, offset, head_position, head_forward, head_up, head_right):
    """(position, forward, up, right) in the world of an eye with `axes` (forward, up, right) and
    `offset` in head coordinates, for a head frame."""
    basis = np.stack([np.asarray(head_right, float), np.asarray(head_up, float),
                      -np.asarray(head_forward, float)], axis=1)
    f, u, r = (basis @ v for v in axes)
    return np.asarray(head_position, float) + basis @ offset, f, u, r


@dataclass(frozen=True, eq=False)
class EyeView:
    """One eye's view as a runtime reports it (see the module docstring for every convention)."""

    name: str
    angles: Fov
    width: int
    height: int
    pose: Pose = field(default_factory=Pose)
    hidden_area: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 2)))  # (N, 3, 2), 0..1, y down
    lens_centre: tuple[float, float] | None = None  # normalised, y down; None = the optical axis
    k1: float = 0.0
    k2: float = 0.0

    def __post_init__(self):  # the Python API is held to the file's rules
        a = self.angles
        check_angles(f"eye view {self.name}", "angles", {"angleLeft": a.angle_left, "angleRight": a.angle_right,
                                                   "angleUp": a.angle_up, "angleDown": a.angle_down})
        for key in ("width", "height"):
            check_size(f"eye view {self.name}", key, getattr(self, key))
        try:
            t = np.asarray(self.hidden_area, dtype=np.float64)
        except (TypeError, ValueError):
            t = np.full((1, 1), np.nan)
        if t.size == 0:
            t = t.reshape(0, 3, 2)
        if t.ndim != 3 or t.shape[1:] != (3, 2) or not np.all(np.isfinite(t)):
            raise bad_value(f"eye view {self.name}", "hidden_area", f"shape {t.shape}", "a finite (N, 3, 2) array")
        check_hidden_work(f"eye view {self.name}", t)
        object.__setattr__(self, "hidden_area", t)

    def intrinsics_params(self) -> dict:
        """Pinhole intrinsics in pixels: {width, height, fx, fy, cx, cy} (module docstring)."""
        tl, tr, tu, td = self.angles.tangents()
        fx, fy = self.width / (tr - tl), self.height / (tu - td)
        return {"width": self.width, "height": self.height, "fx": fx, "fy": fy, "cx": -tl * fx, "cy": tu * fy}

    def intrinsics(self):
        """`fovray.display.pinhole.Intrinsics` of this view (equal to `intrinsics_params()`)."""
        from .pinhole import Intrinsics  # lazy: pinhole imports Warp; loading a headset needs none

        a = self.angles
        return Intrinsics.from_fov(a.angle_left, a.angle_right, a.angle_up, a.angle_down, self.width, self.height)

    def optical_axis_px(self) -> tuple[float, float]:
        p = self.intrinsics_params()
        return p["cx"], p["cy"]

    def lens_centre_px(self) -> tuple[float, float]:
        """The lens centre in target pixels: the given one, else the optical axis."""
        if self.lens_centre is None:
            return self.optical_axis_px()
        return self.lens_centre[0] * self.width, self.lens_centre[1] * self.height

    default_gaze_px = lens_centre_px  # an eye looking straight through its lens

    def tangents_at(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(tan_x, tan_y) of continuous target coordinates, in the eye's frame (y up)."""
        tl, tr, tu, td = self.angles.tangents()
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        return tl + x / self.width * (tr - tl), tu - y / self.height * (tu - td)

    def directions(self, x, y) -> np.ndarray:
        """Unit eye-frame directions (..., 3) through target coordinates (`@ pose.rotation().T`: head)."""
        tx, ty = self.tangents_at(x, y)
        d = np.stack(np.broadcast_arrays(tx, ty, -np.ones_like(tx)), axis=-1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def with_size(self, width: int, height: int) -> "EyeView":
        """The same view on a target of another size (the hidden area is normalised: it follows)."""
        return replace(self, width=check_size("eye view", "width", width), height=check_size("eye view", "height", height))

    def project(self, directions) -> tuple[np.ndarray, np.ndarray]:
        """Eye-frame directions (..., 3) -> target coordinates (x, y); NaN behind the eye."""
        d = np.asarray(directions, dtype=np.float64)
        z = np.where(-d[..., 2] > 1e-12, -d[..., 2], np.nan)
        tx, ty = d[..., 0] / z, d[..., 1] / z
        tl, tr, tu, td = self.angles.tangents()
        return (tx - tl) / (tr - tl) * self.width, (tu - ty) / (tu - td) * self.height

    def axes_in_head(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, up, right) of this eye in head coordinates (cant included)."""
        r = self.pose.rotation()
        return -r[:, 2], r[:, 1], r[:, 0]

    def world_frame(self, head_position, head_forward, head_up, head_right):
        """(position, forward, up, right) in the world for a head frame (e.g. `HeadPose.frame()`'s)."""
        return mounted_frame(self.axes_in_head(), np.asarray(self.pose.position), head_position, head_forward,
                             head_up, head_right)


@dataclass(frozen=True, eq=False)
class Headset:
    name: str
    eyes: tuple[EyeView, EyeView]  # (left, right)
    refresh_hz: tuple[float, ...]
    nominal_hz: float
    ipd: float
    title: str = ""
    sources: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    left = property(lambda self: self.eyes[0])
    right = property(lambda self: self.eyes[1])
    budget_ms = property(lambda self: 1000.0 / self.nominal_hz, doc="The frame budget at the nominal refresh rate.")

    def with_ipd(self, ipd: float) -> "Headset":
        """A copy with the eyes moved symmetrically about their midpoint to the given IPD (metres)."""
        ipd = check_number("headset", "ipd", ipd, 0.0, 0.5, "metres")
        pl, pr = (np.asarray(e.pose.position) for e in self.eyes)
        mid, span = 0.5 * (pl + pr), pr - pl
        n = float(np.linalg.norm(span))
        axis = span / n if n > 0 else np.array([1.0, 0.0, 0.0])
        eyes = tuple(replace(e, pose=replace(e.pose, position=tuple((mid + s * 0.5 * ipd * axis).tolist())))
                     for e, s in zip(self.eyes, (-1.0, 1.0)))
        return replace(self, eyes=eyes, ipd=ipd)

    def to_json(self) -> dict:
        """The schema's dict (json.dumps-able); `headset_file.headset_from_json(h.to_json())` gives h back."""
        def eye(e: EyeView) -> dict:
            a = e.angles
            return {"angles": {"angleLeft": a.angle_left, "angleRight": a.angle_right,
                               "angleUp": a.angle_up, "angleDown": a.angle_down},
                    "width": e.width, "height": e.height,
                    "pose": {"position": list(e.pose.position), "orientation": list(e.pose.orientation)},
                    "hidden_area": {"convention": "target_y_down", "triangles": e.hidden_area.tolist()},
                    "lens_centre": None if e.lens_centre is None else list(e.lens_centre),
                    "k1": e.k1, "k2": e.k2}
        return {"schema": SCHEMA, "name": self.name, "title": self.title,
                "refresh_hz": list(self.refresh_hz), "nominal_hz": self.nominal_hz, "ipd": self.ipd,
                "eyes": {"left": eye(self.left), "right": eye(self.right)},
                "sources": dict(self.sources), "notes": list(self.notes)}


# ------------------------------------------------------------------------------ value checks

# A runtime's hidden area is a border of thin triangles (the presets: 33 to 520 triangles whose
# bounding boxes add up to under 0.7 of the target). Each triangle is rasterised over its bounding
# box, so these bound the work a hostile file can ask for, far above any real mesh.
MAX_HIDDEN_TRIANGLES = 8192
MAX_HIDDEN_BOX_COVER = 4.0  # the triangles' bounding boxes, summed, over the target's area


def check_hidden_work(where, t: np.ndarray) -> None:
    if len(t) > MAX_HIDDEN_TRIANGLES:
        raise bad_value(where, "hidden_area", f"{len(t)} triangles", f"at most {MAX_HIDDEN_TRIANGLES} triangles per eye")
    cover = float(np.sum(np.ptp(t[..., 0], axis=1) * np.ptp(t[..., 1], axis=1))) if len(t) else 0.0
    if cover > MAX_HIDDEN_BOX_COVER:
        raise bad_value(where, "hidden_area", f"triangles whose bounding boxes cover the target {cover:.1f} times",
                   f"at most {MAX_HIDDEN_BOX_COVER:g} times over (a hidden area is a border of thin triangles)")


def bad_value(where, key, value, allowed) -> FovrayError:
    shown = repr(value) if isinstance(value, (int, float, str, type(None))) else json.dumps(value)
    shown = shown if len(shown) <= 60 else shown[:57] + "..."
    return FovrayError(f"{where}: {key} {shown} is not usable: allowed {allowed}")


def check_number(where, key, v, lo, hi, what="", open_range=False) -> float:
    ok = isinstance(v, (int, float)) and not isinstance(v, bool)
    ok = ok and ((lo < v < hi) if open_range else (lo <= v <= hi))  # NaN fails; huge ints compare exactly
    if not ok:
        rng = f"({lo:g}, {hi:g})" if open_range else f"{lo:g}..{hi:g}"
        raise bad_value(where, key, v, f"a finite number in {rng}{' ' + what if what else ''}")
    return float(v)


def check_size(where, key, v) -> int:
    if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or not MIN_SIZE <= v <= MAX_SIZE:
        raise bad_value(where, key, v, f"an integer {MIN_SIZE}..{MAX_SIZE} (pixels)")
    return int(v)


def check_keys(where, prefix, d, required, optional=()):
    if not isinstance(d, dict):
        raise bad_value(where, prefix or "headset", d, "a JSON object")
    for k in d:
        if k not in required and k not in optional:
            raise bad_value(where, f"{prefix}.{k}" if prefix else k, "present",
                       f"only the keys {', '.join(tuple(required) + tuple(optional))}")
    for k in required:
        if k not in d:
            raise bad_value(where, f"{prefix}.{k}" if prefix else k, "(missing)", "a value: the key is required")


ANGLE_KEYS = ("angleLeft", "angleRight", "angleUp", "angleDown")


def check_angles(where, key, a) -> Fov:
    check_keys(where, key, a, ANGLE_KEYS)
    ang = {k: check_number(where, f"{key}.{k}", a[k], -HALF_PI, HALF_PI, "radians", open_range=True) for k in ANGLE_KEYS}
    if not ang["angleLeft"] < ang["angleRight"]:
        raise bad_value(where, f"{key}.angleRight", ang["angleRight"], f"more than angleLeft ({ang['angleLeft']:g})")
    if not ang["angleDown"] < ang["angleUp"]:
        raise bad_value(where, f"{key}.angleUp", ang["angleUp"], f"more than angleDown ({ang['angleDown']:g})")
    return Fov(*(ang[k] for k in ANGLE_KEYS))


# -------------------------------------------------------------------------- angles per pixel

def pixels_per_degree(eye: EyeView) -> tuple[float, float]:
    """(horizontal, vertical) pixels per degree on the optical axis (a pinhole's most: d tan = d theta there)."""
    p = eye.intrinsics_params()
    return p["fx"] * math.pi / 180.0, p["fy"] * math.pi / 180.0


def pixel_angle_deg(eye: EyeView, x=None, y=None) -> np.ndarray:
    """Angular size (degrees) of a pixel at (x, y), default every centre ((H, W)): sqrt of its solid
    angle, da db / (1 + a^2 + b^2)^(3/2) steradians for tangent size da x db at (a, b)."""
    if x is None or y is None:
        x, y = np.meshgrid(np.arange(eye.width) + 0.5, np.arange(eye.height) + 0.5)
    p = eye.intrinsics_params()
    a, b = eye.tangents_at(x, y)
    omega = 1.0 / (p["fx"] * p["fy"]) / (1.0 + a * a + b * b) ** 1.5
    return np.degrees(np.sqrt(omega))


def eccentricity_deg(eye: EyeView, gaze_px, x=None, y=None) -> np.ndarray:
    """Angle (degrees) between the ray through (x, y) and the ray through the gaze point."""
    if x is None or y is None:
        x, y = np.meshgrid(np.arange(eye.width) + 0.5, np.arange(eye.height) + 0.5)
    g = eye.directions(gaze_px[0], gaze_px[1])
    d = eye.directions(x, y)
    return np.degrees(np.arccos(np.clip(d @ g, -1.0, 1.0)))
