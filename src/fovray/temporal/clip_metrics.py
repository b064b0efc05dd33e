"""Quality of a clip against its ground-truth clip, by eccentricity band (DESIGN.md "Measuring quality").

Frames are uint8 sRGB display images (H, W, 3) (a stereo frame is both eyes side by side), so the
errors are in sRGB levels (0..255), the values a display is sent. For each band of eccentricity
(degrees from the frame's gaze, through the eye's own pinhole):

- temporal error: mean |(T_t - T_t-1) - (G_t - G_t-1)| over the band's pixels (of frame t) and
  frames t >= 1, channels averaged: the flicker the ground truth does not have;
- added flicker: mean max(|T_t - T_t-1| - |G_t - G_t-1|, 0), the same pixels and frames: change the
  ground truth lacks, one-sided. The temporal error also counts change the clip *misses*, so a
  clip that resolves less than the ground truth scores on it even when perfectly stable (the
  ground truth blurred by a 1 px Gaussian does, BENCHMARKS.md); added flicker barely does;
- static error: mean |T_t - G_t| over the band's pixels and every frame;
- fovea PSNR: per frame over the pixels within `fovea_deg` (peak 255, three channels), the mean of
  the frames' dB (inf only when every frame's fovea is identical).

Pixels a mask marks invalid (a headset's hidden area: never traced, black in both) count nowhere.
FovVideoVDP (pyfvvdp, optional) rates one eye's clip as a video, foveated on the per-frame gaze.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..display import pinhole
from ..errors import FovrayError

BAND_EDGES = (0.0, 5.0, 10.0, 20.0, 40.0, math.inf)
BAND_NAMES = ("0_5", "5_10", "10_20", "20_40", "40_plus")
BEYOND_DEG = 10.0  # the periphery the targets speak of: every band from here out, pooled
JOD_MISSING = "video JOD needs the optional packages torch and pyfvvdp: pip install 'fovray[jod]'"


def eccentricity_map(k: pinhole.Intrinsics, gaze_px) -> np.ndarray:
    """Degrees (H, W) between each pixel centre's ray and the gaze ray of an eye of intrinsics k."""
    x, y = np.meshgrid(np.arange(k.width) + 0.5, np.arange(k.height) + 0.5)
    d = pinhole.camera_directions(x, y, k)
    g = pinhole.camera_directions(np.array(float(gaze_px[0])), np.array(float(gaze_px[1])), k)
    cross = np.linalg.norm(np.cross(d, g), axis=-1)
    return np.degrees(np.arctan2(cross, d @ g))


def frame_eccentricity(eyes, gaze_px) -> np.ndarray:
    """(H, 2W) degrees for a stereo frame: each eye's half from its own intrinsics and gaze."""
    return np.concatenate([eccentricity_map(e.k, g) for e, g in zip(eyes, gaze_px)], axis=1)


def band_index(ecc: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Band of each pixel (0..len(BAND_NAMES)-1), -1 where `valid` is False."""
    b = np.searchsorted(np.asarray(BAND_EDGES[1:-1]), ecc, side="right").astype(np.int64)
    if valid is not None:
        b[~valid] = -1
    return b


def _frame(x, name: str) -> np.ndarray:
    a = np.asarray(x)
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
        raise FovrayError(f"{name} of shape {a.shape} and dtype {a.dtype} is not usable: allowed (H, W, 3) uint8 sRGB")
    return a.astype(np.int16)


class ClipErrors:
    """Accumulates a clip's errors against the ground truth one frame at a time (`add`), so no clip
    need be held whole; `result()` gives the per-band means."""

    def __init__(self, fovea_deg: float = 5.0):
        if not (isinstance(fovea_deg, (int, float)) and math.isfinite(fovea_deg) and fovea_deg > 0):
            raise FovrayError(f"fovea_deg {fovea_deg!r} is not usable: allowed a number of degrees > 0")
        self.fovea_deg = float(fovea_deg)
        n = len(BAND_NAMES)
        self.t_sum, self.t_n = np.zeros(n), np.zeros(n)
        self.s_sum, self.s_n = np.zeros(n), np.zeros(n)
        self.f_sum = np.zeros(n)  # added flicker: over the temporal error's pixels (t_n)
        self.psnr: list[float] = []
        self.prev: tuple[np.ndarray, np.ndarray] | None = None
        self.frames = 0

    def zones(self, ecc, valid=None) -> tuple[np.ndarray, np.ndarray]:
        """(band int8, fovea bool) of a frame's eccentricity map: what `add` needs of it, 2 bytes a
        pixel (a sweep keeps one per ground-truth frame)."""
        e = np.asarray(ecc, dtype=np.float64)
        b = band_index(e, None if valid is None else np.asarray(valid, bool))
        return b.astype(np.int8), (b >= 0) & (e <= self.fovea_deg)

    def add(self, test, truth, ecc, valid=None) -> None:
        """One frame: `ecc` is its eccentricity map (H, W) degrees, or `zones(ecc, valid)` of it."""
        t, g = _frame(test, "test frame"), _frame(truth, "ground-truth frame")
        b, fovea = ecc if isinstance(ecc, tuple) else self.zones(ecc, valid)
        if t.shape != g.shape or b.shape != t.shape[:2]:
            raise FovrayError(f"test frame {t.shape}, ground truth {g.shape} and eccentricity {b.shape} "
                              "are not usable together: allowed the same (H, W)")
        if self.prev is not None and self.prev[0].shape != t.shape:
            raise FovrayError(f"frame {self.frames} of shape {t.shape} is not usable: allowed {self.prev[0].shape}, "
                              "the clip's first frame's")
        b = b.astype(np.int64)
        keep = b >= 0
        n = len(BAND_NAMES)
        static = np.abs(t - g).mean(axis=2)
        self.s_sum += np.bincount(b[keep], static[keep], n)
        self.s_n += np.bincount(b[keep], None, n)
        if self.prev is not None:
            pt, pg = self.prev
            dt, dg = t - pt, g - pg
            flicker = np.abs(dt - dg).mean(axis=2)
            added = np.maximum(np.abs(dt) - np.abs(dg), 0).mean(axis=2)
            self.t_sum += np.bincount(b[keep], flicker[keep], n)
            self.f_sum += np.bincount(b[keep], added[keep], n)
            self.t_n += np.bincount(b[keep], None, n)
        if fovea.any():
            mse = float(((t[fovea] - g[fovea]).astype(np.float64) ** 2).mean()) / 255.0**2
            self.psnr.append(math.inf if mse == 0 else -10.0 * math.log10(mse))
        self.prev = (t, g)
        self.frames += 1

    def result(self) -> dict:
        """temporal / added_flicker / static: {band: mean levels or None where no pixel}, plus
        'beyond_10' pooled over the bands beyond 10 deg; fovea_psnr: mean dB (None with no fovea
        pixel); frames."""
        far = np.asarray(BAND_EDGES[:-1]) >= BEYOND_DEG

        def per_band(s, n):
            out = {name: (float(s[i] / n[i]) if n[i] else None) for i, name in enumerate(BAND_NAMES)}
            out["beyond_10"] = float(s[far].sum() / n[far].sum()) if n[far].sum() else None
            return out

        psnr = None if not self.psnr else (math.inf if all(math.isinf(p) for p in self.psnr)
                                           else float(np.mean(self.psnr)))
        return {"temporal": per_band(self.t_sum, self.t_n), "added_flicker": per_band(self.f_sum, self.t_n),
                "static": per_band(self.s_sum, self.s_n),
                "fovea_psnr": psnr, "frames": self.frames}


def jod_available() -> str | None:
    """None when FovVideoVDP can run, else the reason it cannot."""
    try:
        import pyfvvdp  # noqa: F401
        import torch  # noqa: F401
    except ImportError:
        return JOD_MISSING
    return None


def video_jod(truth, test, fixation_px, fps: float, fov_deg_h: float, display: str = "standard_hmd",
              device=None) -> float:
    """FovVideoVDP JOD (10: indistinguishable) of one eye's clip: truth and test (N, H, W, 3) uint8 sRGB,
    fixation_px (N, 2) the gaze per frame (pixel centres at +0.5), `fps` frames per second, the
    eye's horizontal field of view (pyfvvdp assumes square pixels) and one of pyfvvdp's bundled
    display models for the photometry (no download). `device`: a torch device, None lets pyfvvdp
    pick (CUDA when available)."""
    if jod_available():
        raise FovrayError(JOD_MISSING)
    import pyfvvdp
    import torch

    r, t = np.asarray(truth), np.asarray(test)
    if r.shape != t.shape or r.ndim != 4 or r.shape[3] != 3 or r.dtype != np.uint8 or t.dtype != np.uint8:
        raise FovrayError(f"clips of shapes {r.shape} and {t.shape} are not usable: allowed the same (N, H, W, 3) uint8")
    fix = np.asarray(fixation_px, dtype=np.float64)
    if fix.shape != (r.shape[0], 2) or not np.all(np.isfinite(fix)):
        raise FovrayError(f"fixation of shape {fix.shape} is not usable: allowed ({r.shape[0]}, 2) finite pixels")
    n, h, w = r.shape[:3]
    geometry = pyfvvdp.fvvdp_display_geometry((w, h), fov_horizontal=float(fov_deg_h))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pyfvvdp's own use of deprecated torch/scipy names
        metric = pyfvvdp.fvvdp(display_name=display, display_geometry=geometry, foveated=True, quiet=True,
                               device=device)
        # pyfvvdp counts pixel centres from 0 (it adds 0.5 itself)
        fixation = torch.tensor(fix - 0.5, dtype=torch.float32)
        with torch.no_grad():
            q, _ = metric.predict(t, r, dim_order="FHWC", frames_per_second=float(fps) if n > 1 else 0,
                                  fixation_point=fixation if n > 1 else fixation[0])
    return float(q)
