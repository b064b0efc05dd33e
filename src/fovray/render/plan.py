"""What a frame will do, decided once per configuration and testable without Warp: the buffer's
size, alpha (and its MAR fit), the inset's size, which passes run."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

from ..display.transform import DisplaySettings
from ..errors import FovrayError
from ..foveation import (OVERLAP_PX, SHAPES, AcuityFit, annulus_capacity, check_alpha, check_ratio, eye_layout,
                         filter_id, fit_alpha_for_buffer, inset_capacity, inset_side, lens_coefficients, log_max_radius,
                         solve_buffer)
from ..foveation.budget import HiddenArea
from ..foveation.inset import fovea_floor

FOVEA_DEG = 5.0  # the periphery blur starts outside this visual angle from the gaze
MODE_CARTESIAN, MODE_LOGPOLAR = 0, 1  # the kernels' MODE_* constants
MAPS = ("annular", "classic")


@dataclass(frozen=True)
class Foveation:
    """Log-polar foveation settings (DESIGN.md). enabled=False renders the full-resolution reference.
    Frozen and checked when made (a bad value raises FovrayError here, not at the first frame);
    change one with `dataclasses.replace(f, ratio=0.1)`, which checks the result again.

    Defaults are for a headset user: a quarter of the display's rays, alpha chosen from the MAR
    acuity model, a gentle periphery blur against aliasing, and no lens warp (headset runtimes
    apply their own).

    ratio: the ray budget, primary rays per frame (inset + buffer) over the full-resolution
    frame's; the buffer's size follows from it. Planned for the gaze at the display's centre,
    where a frame traces the most; with a headset's hidden area, which no frame traces, the full
    frame is the visible pixels and the plan is for each eye's lens centre (the default gaze,
    which the hidden area surrounds). buffer=(w, h) fixes the shape instead.
    inset: near the gaze one ray per display pixel (the full-resolution image there). With the
    annular map (the default) the log-polar buffer covers only r0 <= r <= exp(L), r0 where its
    innermost column is as dense as the display, and the inverse pass blends inset and buffer
    across OVERLAP_PX beyond r0. map="classic" keeps KFR's map from r = 1 with the texels under
    the inset filled from it; inset=False is KFR (the classic map, every texel traced).
    shape: "isotropic" splits the budget between w (radial) and h (angular) so that periphery
    texels are square (h / w = 2 pi / (L - ln r0) at alpha 1); "display" keeps the display's aspect.
    filter: the inverse pass's reconstruction in (u, v): bilinear, catmull-rom or gaussian.
    """

    enabled: bool = True
    ratio: float = 0.25
    alpha: float | str = "mar"
    blur: float = 1.0  # Gaussian sigma in texels at the buffer's outer edge; 0 = off
    lens: str | tuple[float, float] = "none"
    buffer: tuple[int, int] | None = None  # explicit (w, h) per eye; overrides ratio
    inset: bool = True
    map: str = "annular"  # "annular" or "classic" (with inset=False always classic)
    shape: str = "isotropic"  # "isotropic" or "display"
    filter: str = "bilinear"  # "bilinear", "catmull-rom" or "gaussian"

    def __post_init__(self):
        self.validate()
        for name in ("buffer", "lens"):  # a list from JSON or argparse: a tuple, so the settings hash
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))

    def validate(self) -> None:
        """The checks `__post_init__` runs (kept for callers that check a Foveation they were given)."""
        for name in ("enabled", "inset"):
            if not isinstance(getattr(self, name), bool):
                raise FovrayError(f"{name} {getattr(self, name)!r} is not usable: allowed True or False")
        if self.buffer is not None:
            ok = isinstance(self.buffer, (tuple, list)) and len(self.buffer) == 2
            if not (ok and all(isinstance(v, int) and not isinstance(v, bool) and 2 <= v <= 16384 for v in self.buffer)):
                raise FovrayError(f"log-polar buffer {self.buffer!r} is not usable: allowed (w, h), integers 2..16384")
        else:
            check_ratio(self.ratio)
        if not (isinstance(self.alpha, str) and self.alpha == "mar"):
            if isinstance(self.alpha, (str, bool)):
                raise FovrayError(f"alpha {self.alpha!r} is not usable: allowed a number 1..16 or 'mar'")
            check_alpha(self.alpha)
        if not (isinstance(self.blur, (int, float)) and not isinstance(self.blur, bool)
                and math.isfinite(self.blur) and 0.0 <= self.blur <= 8.0):
            raise FovrayError(f"blur {self.blur!r} is not usable: allowed 0 (off) to 8 texels")
        lens_coefficients(self.lens)
        if self.map not in MAPS:
            raise FovrayError(f"map {self.map!r} is not usable: allowed {', '.join(MAPS)}")
        if self.shape not in SHAPES:
            raise FovrayError(f"shape {self.shape!r} is not usable: allowed {', '.join(SHAPES)}")
        filter_id(self.filter)

    @property
    def annular(self) -> bool:
        return self.enabled and self.inset and self.map == "annular"


@dataclass(frozen=True)
class FoveationPlan:
    width: int  # display, per eye
    height: int
    vfov_deg: float
    mode: int
    cols: int  # buffer per eye (the display with foveation off)
    rows: int
    alpha: float
    mar_fit: AcuityFit | None
    blur: float
    k1: float
    k2: float
    inset_cap: float  # largest inset radius over every gaze (px); 0 = no inset (annular: largest r0)
    fill_cols: int  # buffer columns the inset can cover (0 with the annular map: none lie under it)
    inset_side: int  # inset buffer side (px), 0 = none
    fused: bool  # shading in the trace launch
    taa: bool = False  # temporal anti-aliasing: jittered samples, history in display space
    spp: int = 1  # samples per pixel (stratified, box-filtered): the ground truth for clips
    annular: bool = False  # the buffer covers r0 <= r <= exp(L) only
    filter: int = 0  # inverse pass reconstruction (foveation.FILTERS)
    budget: float | None = None  # requested rays / full_rays (None: an explicit buffer)
    planned_rays: int = 0  # primary rays per eye (the eyes' mean) at the planned gaze (budget plans)
    full_rays: int = 0  # the full-resolution frame's primary rays, both eyes: the visible pixels
    foveation: Foveation | None = field(default=None, compare=False)  # the settings planned for (the sidecar's)
    display: DisplaySettings = DisplaySettings()  # exposure and tone mapper of the display image
    shading: str = "direct"  # "direct" (LambertianShadowPass) or "path" (PathTracePass, or TraceAndPathPass)
    bounces: int = 2  # path: indirect bounces after the primary hit
    path_fused: bool = False  # path: the trace and the path tracer in one launch (TraceAndPathPass)
    path_wavefront: bool = False  # path: the path tracer a launch a step (WavefrontPathPass)
    # temporal accumulation in the log-polar buffer (render/accumulate.py): with TAA, foveated
    accumulate: bool = False
    denoise: bool = False  # the edge-aware a-trous denoiser after the accumulation (render/denoise.py)
    # extra samples per periphery edge texel, the texel's own included (render/edge_samples.py); 0: off
    edge_samples: int = 0
    # with a range: the most samples, which the widest texels get (edge_read_np.edge_count_np); 0:
    # edge_samples for every edge texel
    edge_samples_max: int = 0
    # how the inverse pass reads an edge texel: "mean" (the buffer's colour) or "samples" (each at
    # its own position: render/edge_read.py)
    edge_read: str = "samples"

    @property
    def edge_k_max(self) -> int:
        """The most samples an edge texel takes (the edge layouts' stride; 1 with the pass off)."""
        return max(1, self.edge_samples, self.edge_samples_max)

    @property
    def linear_out(self) -> bool:
        """The inverse pass writes linear colour for a later pass (TAA, supersampling) to encode."""
        return self.taa or self.spp > 1

    @classmethod
    def make(cls, f: Foveation, width: int, height: int, vfov_deg: float, fused: bool = False, taa: bool = False,
             spp: int = 1, intrinsics=None, hidden: HiddenArea | None = None, gazes=None,
             display: DisplaySettings | None = None, accumulate: bool = False,
             denoise: bool = False) -> "FoveationPlan":
        """intrinsics: the (left) eye's pinhole.Intrinsics where they are not a centred frustum of
        vfov_deg (a headset): the MAR fit then uses each pixel's real angle, about the optical axis.
        hidden: both eyes' hidden area (foveation.HiddenArea), which the budget and the ray count
        leave out as the kernels do; None: every display pixel counts. gazes: each eye's gaze (px)
        the budget is planned for, None: the display's centre. accumulate: the buffer-space
        accumulation with TAA (foveated only); denoise: the denoiser (and its accumulation), never
        for a supersampled frame (spp > 1: the converged reference)."""
        f.validate()
        display = DisplaySettings() if display is None else display
        if hidden is not None and not (isinstance(hidden, HiddenArea) and hidden.masks.shape == (2, height, width)):
            raise FovrayError(f"hidden area {hidden!r:.60} is not usable: allowed None or a HiddenArea of two "
                              f"{width} x {height} masks")
        k1, k2 = lens_coefficients(f.lens)
        full = 2 * width * height if hidden is None else hidden.visible_pixels
        if not f.enabled:
            return cls(width, height, float(vfov_deg), MODE_CARTESIAN, width, height, 1.0, None, 0.0, k1, k2,
                       0.0, 0, 0, bool(fused), taa=bool(taa), spp=int(spp), full_rays=full, foveation=f,
                       display=display, denoise=bool(denoise and spp == 1))
        annular, inset = f.annular, f.inset
        centre = (0.5 * width, 0.5 * height)
        mar_fit, planned = None, 0
        gazes = None if gazes is None else tuple((float(x), float(y)) for x, y in gazes)
        reach = 2.0 if filter_id(f.filter) == 0 else 3.0  # texel spacings the inverse pass's taps reach
        alpha = 1.0 if f.alpha == "mar" else float(f.alpha)
        if f.buffer is not None:
            cols, rows = f.buffer
        else:
            b = solve_buffer(width, height, float(f.ratio), f.shape, alpha, annular, inset, reach, hidden, gazes)
            cols, rows, planned = b.w, b.h, b.rays
        if f.alpha == "mar":
            # alpha for this shape, then (with a budget) the shape for that alpha, once
            ratio = f.ratio if f.buffer is None else cols * rows / (width * height)
            axis = centre if intrinsics is None else (intrinsics.cx, intrinsics.cy)
            mar_fit = fit_alpha_for_buffer(width, height, vfov_deg, (int(cols), int(rows)), axis, annular, ratio,
                                           intrinsics=intrinsics)
            alpha = mar_fit.alpha
            if f.buffer is None and alpha != 1.0:
                b = solve_buffer(width, height, float(f.ratio), f.shape, alpha, annular, inset, reach, hidden, gazes)
                cols, rows, planned = b.w, b.h, b.rays
        if annular:
            r_min = fovea_floor(width, height, float(f.ratio) if f.buffer is None else None)
            cap, fill_cols = annulus_capacity(width, height, cols, rows, alpha, r_min), 0
            side = inset_side(cap + OVERLAP_PX) if cap > 0 else 0
        elif inset:
            cap, fill_cols = inset_capacity(width, height, cols, rows, alpha)
            side = inset_side(cap)
        else:
            cap, fill_cols, side = 0.0, 0, 0
        return cls(width, height, float(vfov_deg), MODE_LOGPOLAR, cols, rows, alpha, mar_fit, float(f.blur), k1, k2,
                   cap, fill_cols, side, bool(fused), taa=bool(taa), spp=int(spp), annular=annular and cap > 0, filter=filter_id(f.filter),
                   budget=float(f.ratio) if f.buffer is None else None, planned_rays=planned,
                   full_rays=full, foveation=f, display=display, accumulate=bool(accumulate and taa),
                   denoise=bool(denoise and spp == 1))

    @property
    def logpolar(self) -> bool:
        return self.mode == MODE_LOGPOLAR

    @property
    def ratio(self) -> float:
        """Buffer texels over display pixels (not the ray budget: see `budget`)."""
        return self.cols * self.rows / (self.width * self.height)

    @property
    def extra_reach(self) -> float:
        """Texels the inverse pass's taps reach beyond bilinear's: the 4 x 4 filters' one more."""
        return 0.0 if self.filter == 0 else 1.0

    @property
    def overlap(self) -> float:
        """Width (px) of the band beyond r0 where inset and annulus are blended; 0 without it."""
        return OVERLAP_PX if self.annular else 0.0

    def layout_for(self, L: float) -> tuple[float, float, int]:
        """This frame's (ln r0 of the map, inset radius in px, first traced column) for an eye with
        this L; (0, 0, 0) without an inset."""
        if self.inset_side == 0:
            return 0.0, 0.0, 0
        return _layout_for(self.cols, self.rows, L, self.alpha, self.annular, self.inset_cap, self.fill_cols,
                           fovea_floor(self.width, self.height, self.budget))

    def inset_for(self, L: float) -> tuple[float, int]:
        """This frame's inset radius (px, 0 = none) and first traced column, for an eye with this L.
        With the annular map the radius is r0 + the blend band, and every column is traced."""
        _, r, c0 = self.layout_for(L)
        return r, c0

    def log_r0_for(self, L: float) -> float:
        """ln r0 of this frame's map (0: the classic map, from r = 1 px)."""
        return self.layout_for(L)[0]

    def s_fovea(self, focal_px: float, L: float) -> float:
        """u / w at the fovea's edge, where the periphery blur starts."""
        return self._s_fovea(focal_px, L, self.log_r0_for(L))

    def _s_fovea(self, focal_px: float, L: float, l0: float) -> float:
        r_f = focal_px * math.tan(math.radians(FOVEA_DEG))
        return min(1.0, max(0.0, (math.log(max(r_f, 1.0)) - l0) / (L - l0)) ** self.alpha)

    def eye_frame(self, gaze_px: tuple[float, float], focal_px: float) -> "EyeFrame":
        """One eye's layout this frame for its gaze (display px), the map entered once: what the
        kernels get of this frame's map, and what the sidecar says of it."""
        L = log_max_radius(self.width, self.height, gaze_px)
        l0, r, c0 = self.layout_for(L)
        return EyeFrame(L, l0, r, c0, self._s_fovea(focal_px, L, l0), self.overlap if r > 0 else 0.0)

    def to_json(self, frame) -> dict:
        """The sidecar's "foveation": these settings as planned, and what `frame` (a Frame) did
        with them: its rays, gaze, L and inset."""
        f, p = self.foveation, self
        hidden = frame.hidden_pixels
        d = {
            "enabled": f.enabled,
            "ratio": (p.budget if p.budget is not None else p.ratio) if f.enabled else 1.0,
            "buffer_ratio": p.ratio if f.enabled else 1.0,
            "requested_ratio": f.ratio if f.enabled and f.buffer is None else None,
            "budget": p.budget,
            # what `budget` is a fraction of: the full-resolution frame's primary rays, the display
            # pixels less the hidden area's (equal to the display's pixels without a hidden area)
            "budget_of": "full_frame_rays",
            "full_frame_rays": p.full_rays,
            "budget_rays": p.budget * p.full_rays if p.budget is not None and f.enabled else None,
            "planned_rays": 2 * p.planned_rays if p.budget is not None and f.enabled else None,
            "rays_per_display_pixel": frame.rays["primary"] / (2 * p.width * p.height),
            "rays_over_full_frame": frame.rays["primary"] / p.full_rays,
            "map": ("annular" if p.annular else "classic") if f.enabled else None,
            "shape": f.shape if f.enabled and f.buffer is None else None,
            "filter": f.filter if f.enabled else None,
            "alpha": p.alpha if f.enabled else None,
            "alpha_source": ("mar" if f.alpha == "mar" else "given") if f.enabled else None,
            "buffer": [p.cols, p.rows],
            "L": frame.L,
            "gaze_px": [list(g) for g in frame.gaze_px],
            "lens": {"name": f.lens if isinstance(f.lens, str) else "custom", "k1": p.k1, "k2": p.k2},
            "blur": p.blur,
            "inset": {"enabled": bool(f.enabled and f.inset), "side": p.inset_side,
                      "radius_px": [e.inset_r for e in frame.layouts],
                      "filled_columns": [e.inset_c0 for e in frame.layouts],
                      "r0_px": [math.exp(e.log_r0) if p.annular and e.inset_r > 0 else None for e in frame.layouts],
                      "overlap_px": p.overlap},
        }
        if p.mar_fit is not None:
            d["mar"] = {"min_ratio": p.mar_fit.min_ratio, "violation": p.mar_fit.violation}
        d["hidden_area"] = {"pixels": hidden, "fraction": hidden / (2 * p.width * p.height)}
        return d


@dataclass(frozen=True)
class EyeFrame:
    """One eye's map this frame, from FoveationPlan.eye_frame: what changes with the gaze."""

    L: float  # ln of the largest gaze-to-corner distance (px)
    log_r0: float  # ln r0 of the annular map (0: the classic map, from r = 1 px)
    inset_r: float  # inset radius (px), 0: none
    inset_c0: int  # first buffer column traced (those before it lie under the inset)
    s_fovea: float  # u / w at the fovea's edge, where the periphery blur starts
    overlap: float  # px inside inset_r where inset and buffer blend (0: none)


@functools.lru_cache(maxsize=256)  # a still gaze (bench, fixed gaze) costs nothing per frame
def _layout_for(cols: int, rows: int, L: float, alpha: float, annular: bool, cap: float,
                fill_cols: int, r_min: float = 0.0) -> tuple[float, float, int]:
    l0, r, c0 = eye_layout(cols, rows, L, alpha, annular, True, cap, r_min)
    return l0, r, min(c0, fill_cols)
