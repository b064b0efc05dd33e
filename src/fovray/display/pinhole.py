"""The pinhole projection, in one place: intrinsics of an eye's render target, and the two maps
between display pixels and eye-space tangents. numpy functions with `wp_` Warp twins.

Display coordinates are continuous pixels, x right, y down; pixel (i, j) covers [i, i+1) x [j, j+1).
A point (x, y) looks along `forward + a * right + b * up` with

    a = (x - cx) / fx        b = -(y - cy) / fy

(cx, cy) is the principal point (where the optical axis meets the target) and fx, fy the focal
lengths in pixels. A symmetric frustum has (cx, cy) at the target's centre; an OpenXR view's
asymmetric `XrFovf` moves it (DESIGN.md, "Stereo"): tan_x runs from tan(angleLeft) at x = 0 to
tan(angleRight) at x = W.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..errors import FovrayError


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def symmetric(cls, vfov_deg: float, width: int, height: int) -> "Intrinsics":
        """Square pixels, the optical axis through the target's centre, `vfov_deg` top to bottom."""
        if not (isinstance(vfov_deg, (int, float)) and math.isfinite(vfov_deg) and 1.0 <= vfov_deg <= 170.0):
            raise FovrayError(f"vertical field of view {vfov_deg!r} deg is out of range: allowed 1..170 degrees")
        f = 0.5 * height / math.tan(math.radians(vfov_deg) / 2.0)
        return cls(width, height, f, f, 0.5 * width, 0.5 * height)

    @classmethod
    def from_fov(cls, angle_left: float, angle_right: float, angle_up: float, angle_down: float,
                 width: int, height: int) -> "Intrinsics":
        """OpenXR XrFovf angles (radians; left < right, down < up, each inside (-pi/2, pi/2))."""
        angles = (angle_left, angle_right, angle_up, angle_down)
        if not (all(isinstance(a, (int, float)) and math.isfinite(a) and abs(a) < 0.5 * math.pi - 1e-6 for a in angles)
                and angle_left < angle_right and angle_down < angle_up):
            raise FovrayError(f"field of view {angles!r} is not usable: allowed radians with "
                              "left < right, down < up, each inside (-pi/2, pi/2)")
        tl, tr, tu, td = (math.tan(a) for a in angles)
        fx, fy = width / (tr - tl), height / (tu - td)
        return cls(width, height, fx, fy, -tl * fx, tu * fy)

    @property
    def tangents(self) -> tuple[float, float, float, float]:
        """(tan left, tan right, tan up, tan down) of the target's edges."""
        return (-self.cx / self.fx, (self.width - self.cx) / self.fx,
                self.cy / self.fy, -(self.height - self.cy) / self.fy)

    @property
    def vfov_deg(self) -> float:
        _, _, tu, td = self.tangents
        return math.degrees(math.atan(tu) - math.atan(td))

    @property
    def hfov_deg(self) -> float:
        tl, tr, _, _ = self.tangents
        return math.degrees(math.atan(tr) - math.atan(tl))

    def to_json(self) -> dict:
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy,
                "cx": self.cx, "cy": self.cy}


def pixel_to_tangent(x, y, k: Intrinsics):
    """Display points -> eye-space tangents (a, b): the ray is forward + a right + b up."""
    return (np.asarray(x, dtype=np.float64) - k.cx) / k.fx, -(np.asarray(y, dtype=np.float64) - k.cy) / k.fy


def tangent_to_pixel(a, b, k: Intrinsics):
    return k.cx + k.fx * np.asarray(a, dtype=np.float64), k.cy - k.fy * np.asarray(b, dtype=np.float64)


def camera_directions(x, y, k: Intrinsics) -> np.ndarray:
    """Unit eye-space directions (right, up, forward components) through display points."""
    a, b = pixel_to_tangent(x, y, k)
    d = np.stack([a, b, np.ones_like(a)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def world_directions(x, y, k: Intrinsics, forward, right, up) -> np.ndarray:
    a, b = pixel_to_tangent(x, y, k)
    d = np.asarray(forward) + a[..., None] * np.asarray(right) + b[..., None] * np.asarray(up)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def project(points, k: Intrinsics, position, forward, right, up):
    """World points (..., 3) -> display x, y and depth along forward (x, y NaN behind the eye)."""
    p = np.asarray(points, dtype=np.float64) - np.asarray(position)
    z = p @ np.asarray(forward)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(z > 1e-9, (p @ np.asarray(right)) / z, np.nan)
        b = np.where(z > 1e-9, (p @ np.asarray(up)) / z, np.nan)
    x, y = tangent_to_pixel(a, b, k)
    return x, y, z


# ---------------------------------------------------------------------------------------------
# Warp twins. Kernels carry (cx, cy) and the reciprocal focal lengths: a multiply per pixel.
# ---------------------------------------------------------------------------------------------


@wp.func
def wp_pixel_to_tangent(x: float, y: float, cx: float, cy: float, inv_fx: float, inv_fy: float):
    return wp.vec2((x - cx) * inv_fx, -(y - cy) * inv_fy)


@wp.func
def wp_world_direction(x: float, y: float, cx: float, cy: float, inv_fx: float, inv_fy: float,
                       forward: wp.vec3, right: wp.vec3, up: wp.vec3):
    t = wp_pixel_to_tangent(x, y, cx, cy, inv_fx, inv_fy)
    return wp.normalize(forward + t[0] * right + t[1] * up)


@wp.func
def wp_project(p: wp.vec3, origin: wp.vec3, forward: wp.vec3, right: wp.vec3, up: wp.vec3,
               cx: float, cy: float, fx: float, fy: float):
    """World point -> (x, y, depth); depth <= 0 means behind the eye (x, y then meaningless)."""
    d = p - origin
    z = wp.dot(d, forward)
    if z <= 1.0e-9:
        return wp.vec3(0.0, 0.0, z)
    return wp.vec3(cx + fx * wp.dot(d, right) / z, cy - fy * wp.dot(d, up) / z, z)
