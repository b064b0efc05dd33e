"""The foveal inset: one ray per display pixel about the gaze, where the log-polar buffer would
be denser than the display.

Two ways to share the display with the buffer:
- classic map (KFR's, r0 = 1): the buffer still spans the inset; the inset radius is where its
  texels stop being at most 1 px apart (`inset_radius`), the texels under it are filled from the
  inset (InsetFill).
- annular map: the buffer starts at r0 (`annulus_radius`): r0 is chosen so that the buffer's
  innermost column is as dense as the display (spacing 1 px), so density is continuous across
  r0; the inset traces r < r0 + OVERLAP_PX and the inverse pass blends the two over the band
  [r0, r0 + OVERLAP_PX].
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .logpolar import TWO_PI, log_max_radius, texel_spacing


INSET_MIN_RADIUS = 2.0  # px; a smaller inset saves nothing
INSET_MARGIN = 2.0  # px traced beyond the radius: the inset's bilinear taps at its edge


def inset_radius(w: int, h: int, L: float, alpha: float) -> float:
    """Radius (display px about the gaze) inside which the log-polar buffer samples at least once
    per pixel both ways: the outermost texel column whose spacing is <= 1 px. Inside it texels
    outnumber pixels (at alpha 1 and ratio 0.1 on a Quest 3, 61 % of the buffer lies there), so
    a Cartesian inset of one ray per pixel replaces them. 0 when no column is that dense."""
    u = np.arange(w) + 0.5
    radial, angular = texel_spacing(u, w, h, L, alpha)
    dense = np.nonzero(np.maximum(radial, angular) <= 1.0)[0]
    if dense.size == 0:
        return 0.0
    r = float(np.exp(L * (u[dense[-1]] / w) ** (1.0 / alpha)))
    return r if r >= INSET_MIN_RADIUS else 0.0


def inset_first_column(radius: float, w: int, L: float, alpha: float) -> int:
    """First buffer column still traced with an inset of `radius`: display points beyond the
    radius sample columns >= u(radius) - 1 bilinearly; two more columns of slack."""
    if radius <= 0.0:
        return 0
    u = w * (max(math.log(radius), 0.0) / L) ** alpha
    return max(0, int(math.floor(u)) - 2)


def inset_capacity(width: int, height: int, w: int, h: int, alpha: float) -> tuple[float, int]:
    """Largest inset radius and first column over every gaze on the display (L runs from the
    centre's ln(half diagonal) to a corner's ln(diagonal)): sizes the inset buffers once."""
    Ls = np.linspace(log_max_radius(width, height, (0.5 * width, 0.5 * height)), log_max_radius(width, height, (0, 0)), 17)
    r = max(inset_radius(w, h, L, alpha) for L in Ls)
    r = r + 1.0 if r > 0 else 0.0  # + 1 px: for L between the samples
    return r, max(inset_first_column(r, w, L, alpha) for L in Ls)


def inset_side(radius: float) -> int:
    """Side (px) of the square inset buffer about floor(gaze) that holds every pixel centre within
    radius + INSET_MARGIN."""
    return 2 * math.ceil(radius + INSET_MARGIN + 2.0) if radius > 0 else 0



OVERLAP_PX = 3.0  # px beyond r0 where the inset and the annulus are blended (no seam)
# The fovea the annulus never starts inside: 5 % of the display's diagonal about the gaze, as the
# seed promises it full resolution ("indistinguishable at the center") for every alpha. r0 from
# density alone shrinks fast with alpha (alpha 2, ratio 0.5, half a Quest 3: 9 px, the fovea then
# 25.8 dB, issue 31), and vanishes from alpha 3 on.
FOVEA_DIAGONAL = 0.05


def fovea_radius(width: int, height: int) -> float:
    """The radius (px) r0 is at least (FOVEA_DIAGONAL of the display's diagonal)."""
    return FOVEA_DIAGONAL * math.hypot(width, height)


def fovea_floor(width: int, height: int, ratio: float | None = None) -> float:
    """The r_min plans use: fovea_radius, or 0 where the inset it asks for (with its blend band
    and margin) would take more than half of a `ratio` budget's rays (displays of a few dozen
    pixels, where no budget pays for it). ratio None: an explicit buffer, no budget to keep."""
    r = fovea_radius(width, height)
    if ratio is not None and math.pi * (r + OVERLAP_PX + INSET_MARGIN) ** 2 > 0.5 * ratio * width * height:
        return 0.0
    return r


def annulus_r0(w: int, h: int, L: float, alpha: float, r_min: float = 0.0) -> float:
    """r0 of a frame: annulus_radius (the innermost column as dense as the display), but for
    alpha > 1 at least r_min (the fovea: fovea_radius) and below half the largest radius (the
    annulus never empty). Beyond r_min the innermost columns may then be coarser than the display:
    alpha asked for it. At alpha 1 the density's r0 is left alone (it covers the fovea at the
    budgets the solver reaches, and the plans pinned in tests/foveation/test_budget_hidden.py stay)."""
    r0 = annulus_radius(w, h, L, alpha)
    if alpha > 1.0 and r_min > r0:
        r0 = min(r_min, 0.5 * math.exp(L))
    return r0 if r0 >= INSET_MIN_RADIUS else 0.0


def innermost_spacing(w: int, h: int, L: float, alpha: float, log_r0: float) -> float:
    """max(texel_spacing(0.5, ...)) of the innermost column, in scalar floats: annulus_radius asks
    it about 100 times per new L, and a moving gaze has a new L every frame, where numpy's per-call
    cost made it most of the frame's host time (tests/foveation check the two agree)."""
    s = max(0.5 / w, 1e-12)
    r = math.exp(log_r0 + (L - log_r0) * s ** (1.0 / alpha))
    return max(r * (L - log_r0) / (alpha * w) * s ** (1.0 / alpha - 1.0), r * TWO_PI / h)


@functools.lru_cache(maxsize=1024)
def annulus_radius(w: int, h: int, L: float, alpha: float) -> float:
    """r0 of the annular map: the largest radius at which the buffer's innermost column (u = 0.5)
    is at most 1 px apart both ways, radially and in angle. For alpha 1 and a conformal buffer
    (h / w = 2 pi / (L - ln r0)) that is r0 ~ h / (2 pi). 0 when even r0 = INSET_MIN_RADIUS is
    coarser than the display (then the classic map, without an inset, is used). r0 stays below
    half the largest radius so that the annulus is never empty."""

    def spacing(l0: float) -> float:
        return innermost_spacing(w, h, L, alpha, l0)

    lo, hi = math.log(INSET_MIN_RADIUS), L - math.log(2.0)
    if hi <= lo or spacing(lo) > 1.0:
        return 0.0
    grid = np.linspace(lo, hi, 65)
    ok = np.maximum(*texel_spacing(0.5, w, h, L, alpha, grid)) <= 1.0  # the grid in one numpy call
    last = int(np.nonzero(ok)[0][-1])  # the spacing need not be monotone near hi: take the outermost
    if last == len(grid) - 1:
        return float(math.exp(hi))
    a, b = float(grid[last]), float(grid[last + 1])
    for _ in range(40):
        m = 0.5 * (a + b)
        a, b = (m, b) if spacing(m) <= 1.0 else (a, m)
    return float(math.exp(a))


def annulus_capacity(width: int, height: int, w: int, h: int, alpha: float, r_min: float = 0.0) -> float:
    """Largest r0 over every gaze on the display (smallest L, the centre, gives the largest), + 1 px
    for L between the samples: sizes the inset buffer once. 0: no annulus."""
    Ls = np.linspace(log_max_radius(width, height, (0.5 * width, 0.5 * height)), log_max_radius(width, height, (0, 0)), 17)
    r = max(annulus_r0(w, h, float(L), alpha, r_min) for L in Ls)
    return r + 1.0 if r > 0 else 0.0
