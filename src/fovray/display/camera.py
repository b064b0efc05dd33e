"""Cameras: a pinhole eye and the stereo rig around a head pose (symmetric, or a headset's own views).

Convention (same as the shared scenes): right = normalize(cross(forward, up)); image x grows to the
right, y down; vfov is the full vertical field of view; pixels are square in tangent space, so the
horizontal field of view follows from the aspect.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import FovrayError
from ..scene import CameraSpec
from ..scene.values import MAX_COORD
from . import pinhole
from ..foveation.logpolar import check_gaze
from .headset import mounted_frame
from .pinhole import Intrinsics

DEFAULT_IPD = 0.063  # metres


MAX_PIXELS_PER_EYE = 8192 * 8192


def check_resolution(width, height) -> None:
    for label, v in (("width", width), ("height", height)):
        if not isinstance(v, (int, np.integer)) or v < 8 or v > 16384:
            raise FovrayError(f"{label} {v!r} is not a usable resolution: allowed integers 8..16384 per eye")
    if width * height > MAX_PIXELS_PER_EYE:
        raise FovrayError(f"resolution {width}x{height} per eye is too large: at most {MAX_PIXELS_PER_EYE} pixels")


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of two 3-vectors, term for term, without its axis handling (a head pose's frame is
    made every frame a head moves: np.cross was most of that)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _unit(v, label: str) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not np.all(np.isfinite(v)) or n < 1e-12:
        raise FovrayError(f"{label} {v.tolist()} is not a usable direction: allowed a finite non-zero 3-vector")
    return v / n


@dataclass
class Eye:
    """One pinhole eye: where it is, its orthonormal frame, and its render target's intrinsics."""

    name: str
    position: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    right: np.ndarray
    k: Intrinsics
    lens_px: tuple[float, float] | None = None  # the lens centre, if not on the optical axis

    @property
    def width(self) -> int:
        return self.k.width

    @property
    def height(self) -> int:
        return self.k.height

    @property
    def vfov_deg(self) -> float:
        return self.k.vfov_deg

    @property
    def hfov_deg(self) -> float:
        return self.k.hfov_deg

    @property
    def focal_px(self) -> float:
        """Vertical focal length in pixels: a point at depth z and offset b moves f * b / z pixels."""
        return self.k.fy

    @property
    def centre_px(self) -> tuple[float, float]:
        """The eye looking straight through its lens: the natural gaze (the optical axis by default)."""
        return self.lens_px if self.lens_px is not None else (self.k.cx, self.k.cy)

    def ray_direction(self, x, y) -> np.ndarray:
        """Unit world directions through continuous display coordinates (numpy twin of the kernel)."""
        return pinhole.world_directions(x, y, self.k, self.forward, self.right, self.up)

    def project(self, point) -> tuple[float, float, float]:
        """World point -> (x, y) display coordinates and depth along forward."""
        x, y, z = pinhole.project(point, self.k, self.position, self.forward, self.right, self.up)
        return float(x), float(y), float(z)

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "position": self.position.tolist(),
            "forward": self.forward.tolist(),
            "up": self.up.tolist(),
            "right": self.right.tolist(),
            "vfov_deg": self.vfov_deg,
            "hfov_deg": self.hfov_deg,
            "width": self.width,
            "height": self.height,
            "intrinsics": self.k.to_json(),
        }


@dataclass
class HeadPose:
    position: np.ndarray
    target: np.ndarray
    up: np.ndarray

    def __post_init__(self):
        for name in ("position", "target", "up"):
            v = getattr(self, name)
            try:
                a = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError, OverflowError):  # an int too large for a float
                a = None
            # bounded like a scene's coordinates: beyond, |target - position| overflows and the pose fails
            # later with a message about the up vector
            if a is None or a.shape != (3,) or not np.all(np.isfinite(a)) or np.abs(a).max() > MAX_COORD:
                raise FovrayError(f"head pose {name} {str(v)[:60]} is not usable: allowed three finite numbers "
                                  f"(x, y, z) within +-{MAX_COORD:g}")
            setattr(self, name, a)

    @classmethod
    def from_spec(cls, spec: CameraSpec) -> "HeadPose":
        return cls(np.asarray(spec.position, float), np.asarray(spec.target, float), np.asarray(spec.up, float))

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, up, right), orthonormal."""
        forward = _unit(self.target - self.position, "view direction (target - position)")
        up0 = _unit(self.up, "up")
        right = _cross(forward, up0)
        if np.linalg.norm(right) < 1e-9:
            raise FovrayError(f"up {self.up.tolist()} is parallel to the view direction: allowed any other up")
        right /= np.linalg.norm(right)
        return forward, _cross(right, forward), right


def stereo_eyes(head: HeadPose, ipd: float, vfov_deg: float, width: int, height: int) -> list[Eye]:
    """Two parallel-axis eyes, -IPD/2 (left) and +IPD/2 (right) along the head's right axis."""
    if not (math.isfinite(ipd) and 0.0 <= ipd <= 0.5):
        raise FovrayError(f"ipd {ipd!r} m is out of range: allowed 0 <= ipd <= 0.5 metres")
    if not (math.isfinite(vfov_deg) and 1.0 <= vfov_deg <= 170.0):
        raise FovrayError(f"vertical field of view {vfov_deg!r} deg is out of range: allowed 1..170 degrees")
    check_resolution(width, height)
    forward, up, right = head.frame()
    k = Intrinsics.symmetric(vfov_deg, width, height)
    return [
        Eye(name, head.position + sign * 0.5 * ipd * right, forward, up, right, k)
        for name, sign in (("left", -1.0), ("right", 1.0))
    ]


def headset_eyes(head: HeadPose, headset, width: int, height: int) -> list[Eye]:
    """The eyes of a headset model (fovray.display.headset): each its own asymmetric frustum, eye-to-head
    pose (IPD offset, cant) and lens centre, on a width x height target (same angles)."""
    return view_eyes(head, mount_views(headset, width, height))


@dataclass(frozen=True)
class EyeMount:
    """What of a headset's eye view on its target size stays fixed while the head moves: its axes
    and position in head coordinates, its intrinsics and lens centre. A renderer mounts its views
    once; making them per frame (sizing re-checks the hidden area) was most of a moving head's host
    time per frame."""

    name: str
    axes: tuple  # (forward, up, right) in head coordinates (EyeView.axes_in_head)
    offset: np.ndarray  # the eye's position in head coordinates
    k: Intrinsics
    lens_px: tuple[float, float] | None

    @classmethod
    def of(cls, view) -> "EyeMount":
        lens = None if view.lens_centre is None else view.lens_centre_px()
        return cls(view.name, view.axes_in_head(), np.asarray(view.pose.position, float), view.intrinsics(), lens)


def mount_views(headset, width: int, height: int) -> list[EyeMount]:
    """The headset's eye views on a width x height target, mounted (the size checked once)."""
    check_resolution(width, height)
    return [EyeMount.of(view.with_size(width, height)) for view in headset.eyes]


def view_eyes(head: HeadPose, mounts) -> list[Eye]:
    """headset_eyes for eye views already mounted on their target size (EyeMount)."""
    forward, up, right = head.frame()
    eyes = []
    for m in mounts:
        position, f, u, r = mounted_frame(m.axes, m.offset, head.position, forward, up, right)
        eyes.append(Eye(m.name, position, f, u, r, m.k, m.lens_px))
    return eyes


def gaze_pixels(eyes, width: int, height: int, gaze=None, fixate=None) -> list[tuple[float, float]]:
    """Per-eye gaze in display pixels (each eye width x height) from: None (each eye's optical
    axis), (x, y) normalised for both eyes, ((xl, yl), (xr, yr)) normalised per eye, or `fixate`,
    a world point both eyes look at."""
    if not (isinstance(eyes, (list, tuple)) and len(eyes) == 2):
        raise FovrayError(f"eyes {eyes!r:.60} is not usable: allowed the two eyes of Renderer.eyes_for(head)")
    if fixate is not None:
        if gaze is not None:
            raise FovrayError("give either a gaze or a fixation point, not both")
        try:
            pt = np.asarray(fixate, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):  # an int too large for a float
            pt = np.array([np.nan])
        if pt.shape != (3,) or not np.all(np.isfinite(pt)):
            raise FovrayError(f"fixation point {fixate!r} is not usable: allowed three finite numbers (x, y, z)")
        out = []
        for e in eyes:
            x, y, z = e.project(pt)
            if not z > 0:
                raise FovrayError(f"fixation point {pt.tolist()} is behind the {e.name} eye")
            check_gaze((x, y), width, height, f"fixation point {pt.tolist()} seen by the {e.name} eye at")
            out.append((x, y))
        return out
    if gaze is None:
        return [e.centre_px for e in eyes]
    try:
        g = np.asarray(gaze, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):  # an int too large for a float
        g = np.zeros(0)
    if g.shape == (2,):
        g = np.stack([g, g])
    if g.shape != (2, 2):
        raise FovrayError(f"gaze {gaze!r} is not usable: allowed (x, y) or ((xl, yl), (xr, yr)), normalised 0..1")
    out = []
    for e, (gx, gy) in zip(eyes, g):
        if not (np.isfinite(gx) and np.isfinite(gy) and 0.0 <= gx <= 1.0 and 0.0 <= gy <= 1.0):
            raise FovrayError(f"{e.name} gaze ({gx:g}, {gy:g}) is off the display: allowed 0 <= x, y <= 1 (normalised)")
        out.append((gx * width, gy * height))
    return out
