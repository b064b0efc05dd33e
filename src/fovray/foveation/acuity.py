"""Acuity: the linear MAR model (Guenter et al. 2012) and the alpha it asks for, for the classic
and the annular log-polar map."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .inset import annulus_radius
from .logpolar import buffer_size, buffer_to_display, log_max_radius

# ---------------------------------------------------------------------------------------------
# Acuity: linear MAR (Guenter et al. 2012) and the alpha it asks for
# ---------------------------------------------------------------------------------------------

MAR_OMEGA0_DEG = 1.0 / 48.0
MAR_SLOPE = 0.022  # the safe end of 0.022..0.034


def mar_deg(ecc_deg, slope: float = MAR_SLOPE, omega0: float = MAR_OMEGA0_DEG):
    """Minimum angle of resolution in degrees at eccentricity `ecc_deg`."""
    return slope * np.asarray(ecc_deg) + omega0


def _rays(x, y, width: int, height: int, tan_half_v: float, k=None):
    """Unit camera-space directions through display points: the eye's own intrinsics `k`
    (pinhole.Intrinsics: a headset's asymmetric frustum) or a centred one with square pixels."""
    if k is None:
        from ..display.pinhole import Intrinsics

        f = 0.5 * height / tan_half_v
        k = Intrinsics(width, height, f, f, 0.5 * width, 0.5 * height)
    from ..display.pinhole import camera_directions

    return camera_directions(np.asarray(x, float), np.asarray(y, float), k)


def _angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


@dataclass
class AcuityFit:
    alpha: float  # alpha with the smallest worst-case spacing / allowed ratio
    min_ratio: float  # smallest ratio at which that alpha keeps spacing under max(MAR/2, pixel)
    violation: float  # worst spacing / allowed at the requested ratio (<= 1 meets the model)


def sampling_violation(width, height, vfov_deg, ratio, alpha, gaze, slope=MAR_SLOPE, samples=96,
                       buffer=None, log_r0: float = 0.0, intrinsics=None) -> float:
    """Worst (sample spacing / allowed spacing) over the display for one log-polar map.

    Spacing is the visual angle between neighbouring texels' rays (radial and angular); allowed is
    max(MAR(e) / 2, the display pixel's own angle): below a pixel there is nothing to resolve.
    buffer: an explicit (w, h) instead of the display-aspect buffer of `ratio`; log_r0: the
    annular map's ln r0 (its buffer covers only r >= r0); intrinsics: the eye's own projection
    (a headset's pixels per degree vary across its target), else a centred one of vfov_deg.
    """
    w, h = buffer if buffer is not None else buffer_size(width, height, ratio)
    L = log_max_radius(width, height, gaze)
    tan_half_v = math.tan(math.radians(vfov_deg) / 2)
    # sample texel centres across the whole buffer, u dense near the centre where alpha matters
    us = (np.linspace(0.0, 1.0, samples) ** 2) * (w - 1) + 0.5
    vs = np.linspace(0.5, h - 0.5, samples)
    U, V = np.meshgrid(us, vs)
    x0, y0 = buffer_to_display(U, V, w, h, L, alpha, gaze, log_r0)
    xu, yu = buffer_to_display(U + 1.0, V, w, h, L, alpha, gaze, log_r0)
    xv, yv = buffer_to_display(U, V + 1.0, w, h, L, alpha, gaze, log_r0)
    inside = (x0 >= 0) & (x0 <= width) & (y0 >= 0) & (y0 <= height)
    d0 = _rays(x0, y0, width, height, tan_half_v, intrinsics)
    spacing = np.maximum(_angle_deg(d0, _rays(xu, yu, width, height, tan_half_v, intrinsics)),
                         _angle_deg(d0, _rays(xv, yv, width, height, tan_half_v, intrinsics)))
    dg = _rays(np.array(gaze[0]), np.array(gaze[1]), width, height, tan_half_v, intrinsics)
    ecc = _angle_deg(d0, dg)
    pixel = _angle_deg(d0, _rays(x0 + 1.0, y0, width, height, tan_half_v, intrinsics))
    allowed = np.maximum(mar_deg(ecc, slope) / 2.0, pixel)
    v = spacing / allowed
    # a display far narrower than tall (or wide) can leave no sample inside: then all of them count
    return float(np.max(v[inside] if inside.any() else v))


def fit_alpha_to_acuity(width, height, vfov_deg, ratio, gaze, slope=MAR_SLOPE) -> AcuityFit:
    """Pick alpha from the MAR model: the alpha whose worst-case violation is smallest.

    On headsets the worst case is the periphery's angular spacing (set by h, not alpha), so a
    plateau of alphas ties (Quest 3: 1.5 to 2.5); the smallest keeps the fovea densest, which
    matters most where the model cannot be met (small or desktop-sized images).

    Spacing scales as 1 / sqrt(ratio), so an alpha meeting the model at ratio 1 with worst
    violation V meets it down to ratio V^2: that is the smallest ratio reported.
    """
    alphas = np.arange(1.0, 8.001, 0.25)
    v1 = [sampling_violation(width, height, vfov_deg, 1.0, a, gaze, slope) for a in alphas]
    best = float(alphas[int(np.argmin(v1))])
    min_ratio = min(1.0, float(np.min(v1)) ** 2)
    return AcuityFit(best, min_ratio, sampling_violation(width, height, vfov_deg, ratio, best, gaze, slope))


@functools.lru_cache(maxsize=64)  # a viewer or sweep returning to a setting pays nothing
def fit_alpha_for_buffer(width, height, vfov_deg, buffer, gaze, annular: bool, ratio: float,
                         slope=MAR_SLOPE, intrinsics=None) -> AcuityFit:
    """The MAR fit for a given buffer shape, classic or annular map: the alpha (1..8) with the
    smallest worst-case violation, the annulus's r0 following each alpha (annulus_radius).

    The annular map starts at r0, where the display is already sampled once per pixel; alpha > 1
    there stretches the innermost columns radially, which the violation sees, and shrinks r0: only
    alphas that keep an annulus (r0 > 0) are candidates for it, unless none does.
    min_ratio scales the budget by the violation squared (spacing ~ 1 / sqrt(ratio)).
    """
    w, h = buffer
    L = log_max_radius(width, height, gaze)
    alphas = np.arange(1.0, 8.001, 0.25)
    vs, keeps = [], []
    for a in alphas:
        r0 = annulus_radius(w, h, L, float(a)) if annular else 0.0
        keeps.append(r0 > 0 or not annular)
        vs.append(sampling_violation(width, height, vfov_deg, ratio, float(a), gaze, slope, buffer=buffer,
                                     log_r0=math.log(r0) if r0 > 0 else 0.0, intrinsics=intrinsics))
    vs = np.array(vs)
    if any(keeps):
        vs[~np.array(keeps)] = np.inf
    i = int(np.argmin(vs))
    return AcuityFit(float(alphas[i]), min(1.0, ratio * float(vs[i]) ** 2), float(vs[i]))
