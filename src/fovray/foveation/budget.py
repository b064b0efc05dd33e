"""A ray budget, not a buffer ratio: the log-polar buffer's size and shape from the primary rays a
frame may trace (inset + buffer), and the texel shape that suits the periphery.

`ratio` = primary rays per frame / the full-resolution frame's primary rays: the display's pixels,
less those in a headset's hidden area (which no frame traces). The buffer that meets it is solved
for the gaze at the display's centre, where the inset is whole and largest: buffers are allocated
once, and any other gaze traces fewer rays (more of the buffer falls off the display). With a
hidden area it is solved for each eye's lens centre (the default gaze, which the hidden area
surrounds); a gaze nearer the display's centre then traces somewhat more.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass

import numpy as np

from ..errors import FovrayError
from .inset import INSET_MARGIN, OVERLAP_PX, annulus_r0, fovea_floor, inset_first_column, inset_radius
from .logpolar import TWO_PI, log_max_radius, texel_spacing

SHAPES = ("isotropic", "display")


def isotropic_aspect(L: float, log_r0: float, alpha: float) -> float:
    """h / w for texels as square as the map allows over the periphery.

    A texel at s = u / w is 2 pi alpha w s^(1 - 1/alpha) / (h (L - l0)) times longer in angle than
    radially; the geometric mean of that over the buffer's columns (s uniform in 0..1) is 1 when
    h / w = 2 pi alpha / (L - l0) * exp(1/alpha - 1). For alpha 1 this is the conformal condition
    h / w = 2 pi / (L - l0), square everywhere."""
    return TWO_PI * alpha / (L - log_r0) * math.exp(1.0 / alpha - 1.0)


def texel_aspect(u, w: int, h: int, L: float, alpha: float, log_r0: float = 0.0):
    """Angular over radial spacing of the texels at column u (1: square)."""
    radial, angular = texel_spacing(u, w, h, L, alpha, log_r0)
    return angular / radial


def eye_layout(w: int, h: int, L: float, alpha: float, annular: bool, inset: bool,
               cap: float = math.inf, r_min: float = 0.0) -> tuple[float, float, int]:
    """One eye's (ln r0 of the map, inset radius in px, first traced buffer column) for a frame with
    this L. The inset radius is what the inset serves: the annulus's r0 plus the blend band; or, for
    the classic map, where its texels are at most 1 px apart (those before the first column are
    filled from the inset). `cap`: the largest radius the allocated inset holds. No inset: (0, 0, 0)."""
    if not inset:
        return 0.0, 0.0, 0
    if annular:
        r0 = min(annulus_r0(w, h, L, alpha, r_min), cap)  # r_min: the fovea (inset.fovea_radius)
        return (math.log(r0), r0 + OVERLAP_PX, 0) if r0 > 0 else (0.0, 0.0, 0)
    r = min(inset_radius(w, h, L, alpha), cap)
    c0 = inset_first_column(r, w, L, alpha)
    if math.pi * (r + INSET_MARGIN) ** 2 >= c0 * h:  # it would trace as many rays as it saves
        return 0.0, 0.0, 0
    return 0.0, r, c0


class HiddenArea:
    """The eyes' hidden-area masks, (eyes, H, W) bool, True where the lens shows nothing (the
    kernels' `hidden`, one eye per block of W columns): equal and hashed by content, so that the
    plans solved for them are cached like any other."""

    __slots__ = ("masks", "_key")

    def __init__(self, masks):
        m = np.array(masks, dtype=bool, copy=True)
        if m.ndim == 2:
            m = m[None]
        if m.ndim != 3 or 0 in m.shape:
            raise FovrayError(f"hidden-area masks of shape {m.shape} are not usable: allowed (eyes, H, W)")
        m.flags.writeable = False
        self.masks = m
        self._key = (m.shape, hashlib.sha1(np.packbits(m).tobytes()).hexdigest())

    @classmethod
    def from_display(cls, mask, width: int) -> "HiddenArea":
        """From the (H, 2W) mask of both eyes side by side (left eye on the left)."""
        m = np.asarray(mask)
        return cls(np.stack([m[:, i * width:(i + 1) * width] for i in range(m.shape[1] // width)]))

    @property
    def eyes(self) -> int:
        return self.masks.shape[0]

    @property
    def visible_pixels(self) -> int:
        """Pixels the lens shows, all eyes: the full-resolution frame's primary rays."""
        return int(self.masks.size - np.count_nonzero(self.masks))

    def __eq__(self, other) -> bool:
        return isinstance(other, HiddenArea) and self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)


def visible_at(hidden: np.ndarray, x, y) -> np.ndarray:
    """Is display point (x, y) outside the hidden area? The pixel under it, clamped to the display
    (numpy twin of render/texels.py's visible_at; hidden: one eye's (H, W) mask)."""
    H, W = hidden.shape
    # clamping before truncation is the kernel's floor-then-clamp: both give 0 below 0
    ix = np.clip(x, 0, W - 1).astype(np.intp)
    iy = np.clip(y, 0, H - 1).astype(np.intp)
    iy *= W
    return ~np.take(hidden.ravel(), iy + ix)


def visible_near(hidden: np.ndarray, x, y, r) -> np.ndarray:
    """Does a visible pixel lie within about r of (x, y): the point or one of the eight around it
    at radius r (numpy twin of render/texels.py's visible_near)."""
    x, y, r = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(y, np.float64), np.asarray(r, np.float64))
    out = visible_at(hidden, x, y)
    rest = np.flatnonzero(~out)  # only points in a hidden pixel look around (few)
    out.ravel()[rest] = _visible_around(hidden, x.ravel()[rest], y.ravel()[rest], r.ravel()[rest])
    return out


def _visible_around(hidden: np.ndarray, x, y, r) -> np.ndarray:
    """Is one of the eight points at radius r around (x, y) (flat arrays) visible?"""
    near = np.zeros(np.shape(x), dtype=bool)
    for k in range(8):
        a = 0.25 * math.pi * k
        near |= visible_at(hidden, x + r * math.cos(a), y + r * math.sin(a))
    return near


def clear_radius(hidden: np.ndarray, gaze) -> float:
    """The distance from the gaze to the nearest hidden pixel or display edge: a display point
    nearer the gaze lies in a visible pixel of the display."""
    H, W = hidden.shape
    edge = min(gaze[0], W - gaze[0], gaze[1], H - gaze[1])
    iy, ix = np.nonzero(hidden)
    if ix.size == 0:
        return max(0.0, edge)
    dx = np.maximum(np.maximum(ix - gaze[0], gaze[0] - (ix + 1)), 0.0)  # to the pixel's square
    dy = np.maximum(np.maximum(iy - gaze[1], gaze[1] - (iy + 1)), 0.0)
    return max(0.0, min(edge, float(np.sqrt(np.min(dx * dx + dy * dy)))))


def traced_rays(width: int, height: int, w: int, h: int, L: float, alpha: float, gaze,
                log_r0: float = 0.0, inset_r: float = 0.0, c0: int = 0, reach: float = 2.0,
                hidden: np.ndarray | None = None, clear_r: float | None = None) -> int:
    """Primary rays one eye traces, by the kernels' own rules (texels.py): buffer texels from column
    c0 on whose display point, grown by `reach` texel spacings + 1 px (2 for bilinear, 3 for the
    4 x 4 filters), touches the display; inset pixels within inset_r + INSET_MARGIN of the gaze.
    hidden: the eye's (H, W) hidden-area mask (None: every pixel is visible); with it a buffer
    texel is traced only where a visible pixel lies within that margin (visible_near), an inset
    pixel only where it is visible. clear_r: `clear_radius(hidden, gaze)` where the caller has it
    (columns inside it are whole)."""
    u = np.arange(c0, w) + 0.5
    r = np.exp(log_r0 + (L - log_r0) * (u / w) ** (1.0 / alpha))
    n = 0
    if u.size and hidden is not None:
        # columns whose circle lies inside the clear radius are traced whole: count them by rows
        clear_r = clear_radius(hidden, gaze) if clear_r is None else clear_r
        k = int(np.searchsorted(r, clear_r - 1e-6))  # r grows with the column
        n, u, r = k * h, u[k:], r[k:]
    if u.size:
        radial, angular = texel_spacing(u, w, h, L, alpha, log_r0)
        m = reach * np.maximum(radial, angular) + 1.0
        theta = TWO_PI * (np.arange(h) + 0.5) / h
        x = gaze[0] + np.cos(theta)[:, None] * r
        y = gaze[1] + np.sin(theta)[:, None] * r
        on = (x > -m) & (x < width + m) & (y > -m) & (y < height + m)
        if hidden is None:
            n = int(np.count_nonzero(on))
        else:
            n += int(np.count_nonzero(visible_near(hidden, x[on], y[on], np.broadcast_to(m, x.shape)[on])))
    if inset_r > 0:
        rr = inset_r + INSET_MARGIN
        xs = np.arange(max(0, math.floor(gaze[0] - rr)), min(width, math.ceil(gaze[0] + rr) + 1)) + 0.5
        ys = np.arange(max(0, math.floor(gaze[1] - rr)), min(height, math.ceil(gaze[1] + rr) + 1)) + 0.5
        d2 = (xs[None, :] - gaze[0]) ** 2 + (ys[:, None] - gaze[1]) ** 2
        inside = d2 < rr * rr
        if hidden is not None:
            inside &= visible_at(hidden, xs[None, :], ys[:, None])
        n += int(np.count_nonzero(inside))
    return n


@dataclass(frozen=True)
class BufferChoice:
    w: int
    h: int
    rays: int  # primary rays per eye at the planned gaze (the eyes' mean, rounded)
    eye_rays: tuple[int, ...] = ()  # each eye's, where a hidden area makes them differ


@functools.lru_cache(maxsize=64)
def solve_buffer(width: int, height: int, ratio: float, shape: str, alpha: float, annular: bool,
                 inset: bool, reach: float = 2.0, hidden: HiddenArea | None = None,
                 gazes: tuple[tuple[float, float], ...] | None = None) -> BufferChoice:
    """The buffer whose frame traces ratio x the full-resolution frame's primary rays per eye (gaze
    at the centre): the w (bisection over integers) whose count is nearest the budget, h following
    from the shape: the display's aspect, or `isotropic_aspect` with the r0 that (w, h) gives (a
    fixed point, a few iterations). Off by at most about one column's rays from the budget, where
    reachable. hidden: the eyes' hidden area, or None: the full frame traces W * H rays per eye,
    with it only the visible pixels, and the count (each eye's, by its mask, averaged over the
    eyes: their masks are usually mirror images but need not be) skips what the kernels skip.
    gazes: each eye's gaze (px) to plan for instead of the display's centre (the shape follows the
    first eye's L)."""
    masks = [None] if hidden is None else list(hidden.masks)
    gazes = tuple(tuple(map(float, g)) for g in gazes) if gazes else ((0.5 * width, 0.5 * height),) * len(masks)
    if len(gazes) != len(masks):
        raise FovrayError(f"gazes {gazes!r} are not usable: allowed one (x, y) per eye ({len(masks)})")
    Ls = [log_max_radius(width, height, g) for g in gazes]
    L = Ls[0]
    if hidden is not None and hidden.masks.shape[1:] != (height, width):
        raise FovrayError(f"hidden-area masks of shape {hidden.masks.shape[1:]} are not usable: "
                          f"allowed the display's ({height}, {width})")
    budget = ratio * (width * height if hidden is None else hidden.visible_pixels / hidden.eyes)

    clear = [None if m is None else clear_radius(m, g) for m, g in zip(masks, gazes)]
    fovea = fovea_floor(width, height, ratio)  # r0 never inside it: the budget pays for that inset

    def count(w: int, h: int) -> tuple[int, ...]:
        return tuple(traced_rays(width, height, w, h, Li, alpha, g, *eye_layout(w, h, Li, alpha, annular, inset, r_min=fovea),
                                 reach,
                                 m, cr) for m, g, Li, cr in zip(masks, gazes, Ls, clear))

    def mean(counts: tuple[int, ...]) -> float:
        return sum(counts) / len(counts)

    def shaped(w: int) -> tuple[int, tuple[float, float, int]]:
        if shape == "display":
            h = max(2, round(w * height / width))
            return h, eye_layout(w, h, L, alpha, annular, inset, r_min=fovea)
        lay = (0.0, 0.0, 0)
        h = 2
        for _ in range(6):
            h_new = min(16384, max(2, round(w * isotropic_aspect(L, lay[0], alpha))))
            if h_new == h and _ > 0:
                break
            h = h_new
            lay = eye_layout(w, h, L, alpha, annular, inset, r_min=fovea)
        return h, lay

    @functools.cache
    def rays(w: int) -> tuple[int, float]:
        h, _ = shaped(w)
        return h, mean(count(w, h))

    lo, hi = 2, 2
    while hi < 16384 and rays(hi)[1] < budget:
        lo, hi = hi, min(16384, 2 * hi)
    while hi - lo > 1:  # rays(lo) < budget <= rays(hi), or lo = hi - 1 at the ends
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if rays(mid)[1] < budget else (lo, mid)
    best = min((lo, hi), key=lambda w: abs(rays(w)[1] - budget))
    h, _ = rays(best)

    @functools.cache
    def counts_h(hh: int) -> tuple[int, ...]:
        return count(best, hh)

    def rays_h(hh: int) -> float:
        return mean(counts_h(hh))

    # a step of w moves the count by about a column and h with it: trim h by up to 8 rows (the
    # count grows with h: bisect for the rows that bracket the budget)
    lo, hi = max(2, h - 8), min(16384, h + 8)
    if rays_h(lo) >= budget:
        hi = lo
    elif rays_h(hi) < budget:
        lo = hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if rays_h(mid) < budget else (lo, mid)
    h = min((lo, hi), key=lambda hh: (abs(rays_h(hh) - budget), abs(hh - h)))
    c = counts_h(h)
    return BufferChoice(best, h, round(mean(c)), c if hidden is not None else ())
