"""Reprojection into last frame's log-polar buffer: where a surface point this frame's texel sees
sat in the previous frame's (u, v), with the previous eye pose and gaze. The grid moves with the
gaze, so a saccade is a reprojection like any other: the previous map (its gaze, L, r0, alpha)
places the point, not this frame's.

The buffer lives in the undistorted eye image (the lens warps panel pixels onto it, inverse.py),
so the barrel lens does not enter: world point -> pinhole (display/pinhole.project) -> the annular map
(foveation/logpolar.display_to_buffer) of the previous eye. Each function has a numpy twin on
host records of EyeCamera (`Renderer.eye_params.numpy()[eye]`) and MapParams (`map_record`),
and tests check that they agree.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from ..foveation import texel_spacing, wp_annulus_spacing
from ..display.pinhole import wp_project
from .structs import MODE_LOGPOLAR, EyeCamera, MapParams

TWO_PI = 2.0 * np.pi
FAR = 1.0e4  # a miss is the point this far along its ray: only the head's rotation moves it


@wp.func
def wp_reproject(p: wp.vec3, pe: EyeCamera, m: MapParams, mode: int):
    """World point p -> (u, v, ok) in the buffer of previous eye pe: continuous texel coordinates
    (centres at i + 0.5, v in [0, h)), ok = 1 where last frame's buffer held it (in front of the
    eye, at or beyond its r0: nearer the gaze it was the inset's), else 0. u is not clamped.
    MODE_CARTESIAN (full resolution): the display pixel, ok where it is on the display."""
    q = wp_project(p, pe.origin, pe.forward, pe.right, pe.up, pe.cx, pe.cy, 1.0 / pe.inv_fx, 1.0 / pe.inv_fy)
    if q[2] <= 0.0:
        return wp.vec3(0.0, 0.0, 0.0)
    if mode != MODE_LOGPOLAR:
        ok = q[0] >= 0.0 and q[0] < m.bw and q[1] >= 0.0 and q[1] < m.bh
        return wp.vec3(q[0], q[1], wp.where(ok, 1.0, 0.0))
    dx = q[0] - pe.gaze[0]
    dy = q[1] - pe.gaze[1]
    r2 = dx * dx + dy * dy
    if r2 <= 0.0:
        return wp.vec3(0.0, 0.0, 0.0)
    t = (0.5 * wp.log(r2) - pe.log_r0) / (pe.L - pe.log_r0)
    if t < 0.0:
        return wp.vec3(0.0, 0.0, 0.0)
    if m.alpha != 1.0:
        t = wp.pow(t, m.alpha)
    theta = wp.atan2(dy, dx)
    if theta < 0.0:
        theta = theta + 6.283185307179586
    return wp.vec3(m.bw * t, m.bh * theta / 6.283185307179586, 1.0)


@wp.func
def wp_texel_size(col: int, e: EyeCamera, m: MapParams):
    """The larger of a texel's radial and angular spacing, display pixels."""
    s = wp_annulus_spacing(float(col) + 0.5, m.bw, m.bh, e.L, e.log_r0, m.inv_alpha)
    return wp.max(s[0], s[1])


@wp.func
def wrap_dv(dv: float, rows: float):
    """An angular difference in rows, wrapped to [-rows / 2, rows / 2)."""
    if dv >= 0.5 * rows:
        return dv - rows
    if dv < -0.5 * rows:
        return dv + rows
    return dv


# ---------------------------------------------------------------------------------------------
# numpy twins
# ---------------------------------------------------------------------------------------------


def map_record(plan) -> dict:
    """The MapParams the kernels get (structs.map_params), as a dict for the numpy twins."""
    return {"bw": float(plan.cols), "bh": float(plan.rows), "alpha": plan.alpha, "inv_alpha": 1.0 / plan.alpha}


def reproject(points, pe, m, logpolar: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """wp_reproject's twin: points (..., 3) -> (u, v, ok) arrays for eye record pe, map m."""
    p = np.asarray(points, dtype=np.float64) - np.asarray(pe["origin"], np.float64)
    z = p @ np.asarray(pe["forward"], np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = pe["cx"] + (p @ np.asarray(pe["right"], np.float64)) / z / pe["inv_fx"]
        y = pe["cy"] - (p @ np.asarray(pe["up"], np.float64)) / z / pe["inv_fy"]
        if not logpolar:
            ok = (z > 1e-9) & (x >= 0) & (x < m["bw"]) & (y >= 0) & (y < m["bh"])
            return np.where(ok, x, 0.0), np.where(ok, y, 0.0), ok
        dx, dy = x - pe["gaze"][0], y - pe["gaze"][1]
        r = np.hypot(dx, dy)
        t = (np.log(r) - pe["log_r0"]) / (pe["L"] - pe["log_r0"])
        ok = (z > 1e-9) & (r > 0) & (t >= 0)
        u = m["bw"] * np.where(ok, np.maximum(t, 0.0), 0.0) ** m["alpha"]
        v = m["bh"] * np.mod(np.arctan2(dy, dx), TWO_PI) / TWO_PI
    return np.where(ok, u, 0.0), np.where(ok, v, 0.0), ok


def buffer_jitter(e, m, cols: int, jitter, scale: float = 1.0, px: float = 0.0) -> np.ndarray:
    """(cols, 2) jitter of each column of eye record e's buffer, in texels (texels.buffer_jitter):
    the frame's `jitter` shifted by the eye's jitter_shift (texels.eye_jitter), times `scale`,
    and along each axis at most `px` display pixels (0: no bound)."""
    j = np.asarray(jitter, np.float64)
    shift = np.asarray(e["jitter_shift"], np.float64)
    if np.any(shift != 0.0) and np.any(j != 0.0):
        j = j + shift
        j = np.where(j >= 0.5, j - 1.0, j)
    j = np.broadcast_to(j * scale, (cols, 2)).copy()
    if px > 0.0:
        su, sv = texel_spacing(np.arange(cols) + 0.5, m["bw"], m["bh"], e["L"], m["alpha"], e["log_r0"])
        j *= np.minimum(1.0, px / np.stack([su, sv], 1))
    return j


def texel_points(e, m, cols: int, rows: int, jitter=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Display points (x, y) of every texel's sample of eye record e: (rows, cols) arrays, the
    forward map (texels.raygen_logpolar) in numpy. jitter: one (2,) offset, or (cols, 2) a column
    (buffer_jitter)."""
    j = np.broadcast_to(np.asarray(jitter, np.float64), (cols, 2))
    uu = np.broadcast_to(np.arange(cols) + 0.5 + j[:, 0], (rows, cols))
    vv = (np.arange(rows) + 0.5)[:, None] + j[None, :, 1]
    s = np.clip(uu / m["bw"], 0.0, None) ** m["inv_alpha"]
    r = np.exp(e["log_r0"] + (e["L"] - e["log_r0"]) * s)
    th = TWO_PI * vv / m["bh"]
    return e["gaze"][0] + r * np.cos(th), e["gaze"][1] + r * np.sin(th)


def texel_rays(e, x, y) -> np.ndarray:
    """Unit world directions (..., 3) of display points (x, y) of eye record e (texels.eye_ray)."""
    a = (np.asarray(x) - e["cx"]) * e["inv_fx"]
    b = -(np.asarray(y) - e["cy"]) * e["inv_fy"]
    d = (np.asarray(e["forward"], np.float64) + a[..., None] * np.asarray(e["right"], np.float64)
         + b[..., None] * np.asarray(e["up"], np.float64))
    return d / np.linalg.norm(d, axis=-1, keepdims=True)
