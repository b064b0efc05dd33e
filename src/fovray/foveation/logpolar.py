"""The log-polar map: KFR's classic form and the annular form that serves only the periphery.

Every mapping has a numpy version (tests, analysis, the planners) and a Warp function with a `wp_`
prefix used by the kernels; tests check that the two agree.

Coordinates (see DESIGN.md)
- display: continuous pixel coordinates per eye, x right, y down; pixel (i, j) covers [i, i+1) x
  [j, j+1), so its centre is (i + 0.5, j + 0.5). The gaze g is in the same coordinates.
- log-polar buffer: w x h texels per eye, u radial (column), v angular (row), texel centres at
  (i + 0.5, j + 0.5). theta = 2 pi v / h runs from +x towards +y (down) of display coordinates.
- annular map, l0 = ln r0 (the classic map is l0 = 0, r0 = 1 px):
  buffer -> display:  r = exp(l0 + (L - l0) (u / w) ** (1 / alpha)),  x = g + r (cos theta, sin theta)
  display -> buffer:  u = w ((ln r - l0) / (L - l0)) ** alpha  (ln r < l0 clamps to u = 0)
  alpha > 1 moves texels outwards, away from r0 (KFR's direction).
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from ..errors import FovrayError

TWO_PI = 2.0 * math.pi

# ---------------------------------------------------------------------------------------------
# Log-polar map parameters
# ---------------------------------------------------------------------------------------------


def buffer_size(width: int, height: int, ratio: float) -> tuple[int, int]:
    """Log-polar buffer w x h keeping the display's aspect: KFR's w = W / sigma, h = H / sigma."""
    check_ratio(ratio)
    s = math.sqrt(ratio)
    return max(2, round(width * s)), max(2, round(height * s))


def check_ratio(ratio: float) -> None:
    # the range first: math.isfinite of an int too large for a float raises
    if not (isinstance(ratio, (int, float)) and not isinstance(ratio, bool) and 0.0 < ratio <= 1.0
            and math.isfinite(ratio)):
        raise FovrayError(f"ratio {ratio!r} is out of range: allowed 0 < ratio <= 1 (primary rays over the full frame's)")


def check_alpha(alpha: float) -> None:
    if not (isinstance(alpha, (int, float)) and math.isfinite(alpha) and 1.0 <= alpha <= 16.0):
        raise FovrayError(f"alpha {alpha!r} is out of range: allowed 1 <= alpha <= 16, or 'mar'")


def log_max_radius(width: int, height: int, gaze: tuple[float, float]) -> float:
    """L = ln(largest distance from the gaze to a display corner), so the buffer covers the display."""
    gx, gy = gaze
    d = max(math.hypot(cx - gx, cy - gy) for cx in (0.0, width) for cy in (0.0, height))
    return math.log(max(d, 1.0 + 1e-6))


def check_gaze(gaze: tuple[float, float], width: int, height: int, label: str = "gaze") -> None:
    gx, gy = gaze
    if not (math.isfinite(gx) and math.isfinite(gy) and 0.0 <= gx <= width and 0.0 <= gy <= height):
        raise FovrayError(
            f"{label} ({gx:g}, {gy:g}) px is off the display: allowed 0 <= x <= {width}, 0 <= y <= {height} "
            "(normalised gaze must lie in 0..1)"
        )


# ---------------------------------------------------------------------------------------------
# numpy twins
# ---------------------------------------------------------------------------------------------


def buffer_to_display(u, v, w: int, h: int, L: float, alpha: float, gaze, log_r0: float = 0.0):
    """Continuous buffer coordinates (u, v) -> display coordinates (x, y). Arrays broadcast.
    log_r0 = ln r0 of the annular map (0: the classic map)."""
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    r = np.exp(log_r0 + (L - log_r0) * np.clip(u / w, 0.0, None) ** (1.0 / alpha))
    theta = TWO_PI * v / h
    return gaze[0] + r * np.cos(theta), gaze[1] + r * np.sin(theta)


def display_to_buffer(x, y, w: int, h: int, L: float, alpha: float, gaze, log_r0: float = 0.0):
    """Continuous display coordinates (x, y) -> buffer coordinates (u, v), v in [0, h)."""
    dx = np.asarray(x, dtype=np.float64) - gaze[0]
    dy = np.asarray(y, dtype=np.float64) - gaze[1]
    r = np.hypot(dx, dy)
    lr = np.log(np.maximum(r, 1e-30))
    u = w * np.clip((lr - log_r0) / (L - log_r0), 0.0, None) ** alpha
    theta = np.mod(np.arctan2(dy, dx), TWO_PI)
    return u, h * theta / TWO_PI


def texel_spacing(u, w: int, h: int, L: float, alpha: float, log_r0: float = 0.0):
    """Display-pixel distance from a texel at column u to its next radial and angular neighbours:
    the derivatives of buffer_to_display, dr/du and r dtheta/dv."""
    s = np.maximum(np.asarray(u, dtype=np.float64) / w, 1e-12)
    r = np.exp(log_r0 + (L - log_r0) * s ** (1.0 / alpha))
    return r * (L - log_r0) / (alpha * w) * s ** (1.0 / alpha - 1.0), r * TWO_PI / h


# ---------------------------------------------------------------------------------------------
# Warp twins (same names with wp_ prefix)
# ---------------------------------------------------------------------------------------------


# The annular map in the kernels; log_r0 = 0 is the classic map (DESIGN.md), to float rounding.


@wp.func
def wp_annulus_to_display(u: float, v: float, w: float, h: float, L: float, log_r0: float, inv_alpha: float,
                          gaze: wp.vec2):
    s = wp.max(u / w, 0.0)
    if inv_alpha != 1.0:
        s = wp.pow(s, inv_alpha)
    r = wp.exp(log_r0 + (L - log_r0) * s)
    theta = 6.283185307179586 * v / h
    return wp.vec2(gaze[0] + r * wp.cos(theta), gaze[1] + r * wp.sin(theta))


@wp.func
def wp_display_to_annulus(x: float, y: float, w: float, h: float, L: float, log_r0: float, alpha: float,
                          gaze: wp.vec2):
    dx = x - gaze[0]
    dy = y - gaze[1]
    r2 = dx * dx + dy * dy
    u = float(0.0)
    if r2 > 0.0:
        t = (0.5 * wp.log(r2) - log_r0) / (L - log_r0)
        if t > 0.0:
            if alpha != 1.0:
                t = wp.pow(t, alpha)
            u = w * t
    theta = wp.atan2(dy, dx)
    if theta < 0.0:
        theta = theta + 6.283185307179586
    return wp.vec2(u, h * theta / 6.283185307179586)


@wp.func
def wp_annulus_spacing(u: float, w: float, h: float, L: float, log_r0: float, inv_alpha: float):
    s = wp.max(u / w, 1.0e-12)
    r = wp.exp(log_r0 + (L - log_r0) * wp.pow(s, inv_alpha))
    return wp.vec2(r * (L - log_r0) * inv_alpha * wp.pow(s, inv_alpha - 1.0) / w, r * 6.283185307179586 / h)
