"""Barrel lens pre-distortion (DESIGN.md "Lens pre-distortion"): numpy twins, the Warp function
the inverse pass calls, and the published coefficient presets."""

from __future__ import annotations

import numpy as np
import warp as wp

from ..errors import FovrayError


def lens_source(x, y, cx: float, cy: float, norm: float, k1: float, k2: float):
    """Barrel pre-distortion: panel pixel -> the rendered-image pixel it shows.

    r_src = r (1 + k1 r^2 + k2 r^4) on the radius normalised by `norm` about the lens centre.
    """
    dx = (np.asarray(x, dtype=np.float64) - cx) / norm
    dy = (np.asarray(y, dtype=np.float64) - cy) / norm
    r2 = dx * dx + dy * dy
    s = 1.0 + k1 * r2 + k2 * r2 * r2
    return cx + dx * s * norm, cy + dy * s * norm


def lens_panel(xs, ys, cx: float, cy: float, norm: float, k1: float, k2: float, iters: int = 30):
    """Inverse of `lens_source` (Newton on the radius): where on the panel a rendered pixel appears."""
    dx = (np.asarray(xs, dtype=np.float64) - cx) / norm
    dy = (np.asarray(ys, dtype=np.float64) - cy) / norm
    rs = np.hypot(dx, dy)
    r = rs.copy()
    for _ in range(iters):
        f = r * (1.0 + k1 * r**2 + k2 * r**4) - rs
        df = 1.0 + 3.0 * k1 * r**2 + 5.0 * k2 * r**4
        r = r - f / df
    scale = np.where(rs > 0, r / np.maximum(rs, 1e-30), 1.0)
    return cx + dx * scale * norm, cy + dy * scale * norm


@wp.func
def wp_lens_source(x: float, y: float, cx: float, cy: float, norm: float, k1: float, k2: float):
    dx = (x - cx) / norm
    dy = (y - cy) / norm
    r2 = dx * dx + dy * dy
    s = 1.0 + k1 * r2 + k2 * r2 * r2
    return wp.vec2(cx + dx * s * norm, cy + dy * s * norm)


@wp.func
def wp_lens_panel(xs: float, ys: float, cx: float, cy: float, norm: float, k1: float, k2: float):
    """lens_panel's twin. Barrel coefficients are >= 0, so r (1 + k1 r^2 + k2 r^4) is convex and
    increasing: Newton from r = r_src approaches the root from above, quadratically (10 steps reach
    float precision at k1 = k2 = 2 and twice the normalised radius)."""
    dx = (xs - cx) / norm
    dy = (ys - cy) / norm
    rs = wp.sqrt(dx * dx + dy * dy)
    if rs <= 0.0:
        return wp.vec2(xs, ys)
    r = rs
    for _ in range(10):
        r2 = r * r
        r = r - (r * (1.0 + k1 * r2 + k2 * r2 * r2) - rs) / (1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2)
    s = r / rs
    return wp.vec2(cx + dx * s * norm, cy + dy * s * norm)


# ---------------------------------------------------------------------------------------------
# Lens presets
# ---------------------------------------------------------------------------------------------

# Normalised radius 1 = half the eye's width, about the eye's centre (the lens axis).
LENS_PRESETS: dict[str, tuple[float, float]] = {
    "none": (0.0, 0.0),
    "cardboard-v1": (0.441, 0.156),
    "dk1": (0.22, 0.24),  # Oculus DK1 k = (1.0, 0.22, 0.24): k0 = 1 is our implicit leading term
}


def lens_coefficients(lens: str | tuple[float, float]) -> tuple[float, float]:
    if isinstance(lens, str):
        if lens not in LENS_PRESETS:
            raise FovrayError(f"lens {lens!r} is unknown: allowed {', '.join(LENS_PRESETS)} or k1,k2")
        return LENS_PRESETS[lens]
    ok = isinstance(lens, (tuple, list)) and len(lens) == 2 and all(
        isinstance(k, (int, float)) and not isinstance(k, bool) for k in lens)
    if not ok:
        raise FovrayError(f"lens {lens!r} is not usable: allowed {', '.join(LENS_PRESETS)} or (k1, k2) numbers")
    if not all(0.0 <= k <= 2.0 for k in lens):  # compared before float(): an int may be too large for one
        shown = ", ".join(f"{k:g}" if isinstance(k, float) or abs(k) < 10**15 else f"{str(k)[:8]}..." for k in lens)
        raise FovrayError(f"lens coefficients ({shown}) out of range: allowed 0 <= k1, k2 <= 2 (barrel)")
    k1, k2 = (float(k) for k in lens)
    return k1, k2


