"""Image-quality metrics: a foveated render against its full-resolution reference.

Every image is a float array (H, W, 3) of *linear* RGB in [0, 1], as the renderer writes it.
Values are checked (same shape, finite) and clipped to [0, 1], as a display would show them.
What each metric sees:

- ``psnr``, ``ssim``, ``error_vs_eccentricity``: sRGB-encoded values (the pixels a display is sent),
  peak 1. SSIM runs on the luma of those values (BT.709 weights on R'G'B').
- ``flip``: LDR-FLIP on linear RGB (``inputsRGB=False``; the same result as feeding it sRGB-encoded
  pixels with ``inputsRGB=True``), at the display's pixels per degree.
- ``fvvdp_jod``: FovVideoVDP on sRGB-encoded values, through pyfvvdp's photometric display model.

Pixel coordinates: ``gaze_px = (x, y)``, x rightwards, y downwards, origin at the top-left corner of
the image, so pixel (row i, column j) has its centre at (j + 0.5, i + 0.5) and the image centre is
(W / 2, H / 2). Angles come from a pinhole display with the given horizontal and vertical FOV.

FLIP (``flip-evaluator``) and FovVideoVDP (``pyfvvdp``, on PyTorch) are optional and imported only
when used; without them those metrics raise a one-line ``FovrayError`` and ``compare`` reports them
as missing.
"""

from __future__ import annotations

import math
import operator
import warnings
from collections.abc import Sequence

import numpy as np

from .color import linear_to_srgb
from .display import pinhole
from .errors import FovrayError
from .display.pinhole import Intrinsics

# Wang, Bovik, Sheikh & Simoncelli 2004: 11x11 Gaussian window, sigma 1.5, K1 0.01, K2 0.03, L 1.
SSIM_SIGMA = 1.5
SSIM_RADIUS = 5
SSIM_K1 = 0.01
SSIM_K2 = 0.03
LUMA_709 = (0.2126, 0.7152, 0.0722)

METRICS = ("psnr", "ssim", "flip", "jod")

_FLIP_MISSING = "metric 'flip' needs the optional package flip-evaluator: pip install 'fovray[metrics]'"
_JOD_MISSING = (
    "metric 'jod' needs the optional package pyfvvdp (on PyTorch): pip install 'fovray[jod]'"
)


# ---------------------------------------------------------------- input checks


def _image(x, name: str) -> np.ndarray:
    a = np.asarray(x)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] < 1 or a.shape[1] < 1:
        raise FovrayError(f"{name} has shape {a.shape}; expected (H, W, 3) linear RGB")
    if not np.issubdtype(a.dtype, np.floating):
        raise FovrayError(f"{name} has dtype {a.dtype}; expected float linear RGB in [0, 1]")
    bad = int(np.count_nonzero(~np.isfinite(a)))
    if bad:
        raise FovrayError(f"{name} has {bad} NaN or infinite values; expected finite linear RGB in [0, 1]")
    return np.clip(a.astype(np.float64), 0.0, 1.0)


def _pair(ref, test) -> tuple[np.ndarray, np.ndarray]:
    r = _image(ref, "ref")
    t = _image(test, "test")
    if r.shape != t.shape:
        raise FovrayError(f"ref has shape {r.shape} but test has {t.shape}; they must match")
    return r, t


def _mask(mask, hw: tuple[int, int]) -> np.ndarray | None:
    if mask is None:
        return None
    m = np.asarray(mask)
    if m.shape != hw or m.dtype != np.bool_:
        raise FovrayError(f"mask has shape {m.shape} and dtype {m.dtype}; expected a bool array of shape {hw}")
    if not m.any():
        raise FovrayError("mask selects no pixels; it must select at least one")
    return m


def _positive(value, name: str, upper: float | None = None) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FovrayError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v) or v <= 0 or (upper is not None and v >= upper):
        allowed = f"in (0, {upper:g})" if upper is not None else "finite and > 0"
        raise FovrayError(f"{name} = {value!r}; must be {allowed}")
    return v


def _gaze(gaze_px) -> tuple[float, float]:
    try:
        g = np.asarray(gaze_px, dtype=np.float64)
    except (TypeError, ValueError):
        raise FovrayError(f"gaze_px = {gaze_px!r}; expected (x, y) in pixels") from None
    if g.shape != (2,) or not np.all(np.isfinite(g)):
        raise FovrayError(f"gaze_px = {gaze_px!r}; expected two finite numbers (x, y) in pixels")
    return float(g[0]), float(g[1])


def _shape_hw(shape) -> tuple[int, int]:
    try:
        h, w = int(shape[0]), int(shape[1])
    except (TypeError, ValueError, IndexError):
        raise FovrayError(f"shape = {shape!r}; expected (H, W) or (H, W, 3)") from None
    if h < 1 or w < 1:
        raise FovrayError(f"shape = {shape!r}; H and W must be >= 1")
    return h, w


def _fov_pair(fov, name: str = "fov") -> tuple[float, float]:
    try:
        h, v = fov
    except (TypeError, ValueError):
        raise FovrayError(f"{name} = {fov!r}; expected (horizontal, vertical) degrees") from None
    return _positive(h, f"{name} horizontal", 180.0), _positive(v, f"{name} vertical", 180.0)


# ---------------------------------------------------------------- colour


def _luma(srgb: np.ndarray) -> np.ndarray:
    return srgb @ np.asarray(LUMA_709)


# ---------------------------------------------------------------- PSNR / SSIM


def psnr(a, b, mask=None) -> float:
    """PSNR in dB of sRGB-encoded values (peak 1), over all three channels; inf for identical images.

    ``mask`` (bool (H, W)) restricts the mean squared error to the selected pixels.
    """
    a, b = _pair(a, b)
    m = _mask(mask, a.shape[:2])
    se = np.mean((linear_to_srgb(a) - linear_to_srgb(b)) ** 2, axis=2)
    mse = float(se[m].mean() if m is not None else se.mean())
    return math.inf if mse == 0.0 else 10.0 * math.log10(1.0 / mse)


def _gauss_kernel(sigma: float = SSIM_SIGMA, radius: int = SSIM_RADIUS) -> np.ndarray:
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def _blur(img: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Separable 2-D filter of an (H, W) image with symmetric edges: output keeps the input size."""
    r = len(k) // 2
    h, w = img.shape
    p = np.pad(img, r, mode="symmetric")
    rows = sum(k[i] * p[i : i + h, :] for i in range(len(k)))
    return sum(k[i] * rows[:, i : i + w] for i in range(len(k)))


def ssim_map(a, b) -> np.ndarray:
    """Per-pixel SSIM (H, W) of the sRGB luma of two linear images (Gaussian window, Wang et al. 2004)."""
    a, b = _pair(a, b)
    x = _luma(linear_to_srgb(a))
    y = _luma(linear_to_srgb(b))
    k = _gauss_kernel()
    c1 = (SSIM_K1 * 1.0) ** 2
    c2 = (SSIM_K2 * 1.0) ** 2
    mx, my = _blur(x, k), _blur(y, k)
    vx = _blur(x * x, k) - mx * mx
    vy = _blur(y * y, k) - my * my
    cxy = _blur(x * y, k) - mx * my
    return ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))


def ssim(a, b, mask=None) -> float:
    """Mean SSIM (1 for identical images); ``mask`` averages the SSIM map over the selected pixels only."""
    s = ssim_map(a, b)
    m = _mask(mask, s.shape)
    return float(s[m].mean() if m is not None else s.mean())


# ---------------------------------------------------------------- display geometry


def eccentricity_deg(shape, gaze_px, fov_deg_h: float, fov_deg_v: float) -> np.ndarray:
    """Visual angle (degrees, (H, W)) between the ray through each pixel centre and the ray through
    the gaze, for a centred pinhole display of these fields of view (`eccentricity_map` for any)."""
    h, w = _shape_hw(shape)
    th = math.tan(math.radians(_positive(fov_deg_h, "fov_deg_h", 180.0)) / 2)
    tv = math.tan(math.radians(_positive(fov_deg_v, "fov_deg_v", 180.0)) / 2)
    return eccentricity_map(Intrinsics(w, h, 0.5 * w / th, 0.5 * h / tv, 0.5 * w, 0.5 * h), gaze_px)


def eccentricity_map(k: Intrinsics, gaze_px) -> np.ndarray:
    """Visual angle (degrees, (H, W)) from the gaze ray for an eye of intrinsics k (display/pinhole.py):
    symmetric or a headset's asymmetric frustum. atan2(|cross|, dot): exact at all angles."""
    gx, gy = _gaze(gaze_px)
    x, y = np.meshgrid(np.arange(k.width) + 0.5, np.arange(k.height) + 0.5)
    d = pinhole.camera_directions(x, y, k)
    g = pinhole.camera_directions(np.array(gx), np.array(gy), k)
    dot = d @ g
    cross = np.linalg.norm(np.cross(d, g), axis=-1)
    return np.degrees(np.arctan2(cross, dot))


def fovea_mask(shape, gaze_px, fov, radius_deg: float = 5.0) -> np.ndarray:
    """Bool (H, W): pixels within ``radius_deg`` of the gaze; ``fov`` = (horizontal, vertical) degrees."""
    fh, fv = _fov_pair(fov)
    r = _positive(radius_deg, "radius_deg")
    return eccentricity_deg(shape, gaze_px, fh, fv) <= r


def pixels_per_degree(width_px: int, fov_deg_h: float) -> float:
    """Pixels per degree at the centre of a pinhole display: the focal length in pixels times pi / 180."""
    w = _positive(width_px, "width_px")
    f_px = (w / 2.0) / math.tan(math.radians(_positive(fov_deg_h, "fov_deg_h", 180.0)) / 2)
    return f_px * math.pi / 180.0


# ---------------------------------------------------------------- error vs eccentricity


def error_vs_eccentricity(ref, test, ecc_deg, bins=10) -> tuple[np.ndarray, np.ndarray]:
    """RMSE of sRGB-encoded values per eccentricity bin.

    ``ecc_deg`` is (H, W) (e.g. from ``eccentricity_deg``); ``bins`` is a count of equal bins over
    [0, max eccentricity] or an increasing sequence of edges (as ``numpy.histogram``; the last edge
    is inclusive). Returns (bin centres, rmse); bins with no pixels give NaN.
    """
    r, t = _pair(ref, test)
    e = np.asarray(ecc_deg, dtype=np.float64)
    if e.shape != r.shape[:2]:
        raise FovrayError(f"ecc_deg has shape {e.shape}; expected {r.shape[:2]}")
    if not np.all(np.isfinite(e)):
        raise FovrayError("ecc_deg has NaN or infinite values")
    if np.ndim(bins) == 0:
        try:
            n = operator.index(bins)
        except TypeError:
            n = 0
        if n < 1:
            raise FovrayError(f"bins = {bins!r}; expected a count >= 1 or increasing edges")
        edges = np.linspace(0.0, max(float(e.max()), 1e-9), n + 1)
    else:
        edges = np.asarray(bins, dtype=np.float64)
        if edges.ndim != 1 or edges.size < 2 or not np.all(np.isfinite(edges)) or np.any(np.diff(edges) <= 0):
            raise FovrayError(f"bins = {bins!r}; edges must be at least two finite, strictly increasing values")
    se = np.mean((linear_to_srgb(r) - linear_to_srgb(t)) ** 2, axis=2)
    sums, _ = np.histogram(e, edges, weights=se)
    counts, _ = np.histogram(e, edges)
    with np.errstate(invalid="ignore", divide="ignore"):
        rmse = np.sqrt(np.where(counts > 0, sums / np.maximum(counts, 1), np.nan))
    return (edges[:-1] + edges[1:]) / 2.0, rmse


# ---------------------------------------------------------------- optional metrics


def _flip_module():
    try:
        import flip_evaluator
    except ImportError:
        raise FovrayError(_FLIP_MISSING) from None
    return flip_evaluator


def _fvvdp_module():
    # Importing torch takes seconds, and a Ctrl-C that lands meanwhile is lost: hold SIGINT back
    # during the import, so that it arrives (as KeyboardInterrupt) right after.
    from .interrupts import held

    with held():
        try:
            import pyfvvdp
            import torch
        except ImportError:
            raise FovrayError(_JOD_MISSING) from None
    return pyfvvdp, torch


def flip(ref, test, ppd: float) -> float:
    """Mean LDR-FLIP error (0 = identical, 1 = worst) at ``ppd`` pixels per degree; needs flip-evaluator.

    FLIP is not symmetric: ``ref`` is the full-resolution reference, ``test`` the foveated frame.
    """
    r, t = _pair(ref, test)
    ppd = _positive(ppd, "ppd")  # flip_evaluator would sys.exit() on a bad value
    fe = _flip_module()
    _, mean, _ = fe.evaluate(
        np.ascontiguousarray(r, dtype=np.float32),
        np.ascontiguousarray(t, dtype=np.float32),
        "LDR",
        inputsRGB=False,
        applyMagma=False,
        computeMeanError=True,
        parameters={"ppd": ppd},
    )
    return float(mean)


def fvvdp_jod(ref, test, gaze_px, display: str = "standard_hmd", fov_deg=None, geometry=None, device=None) -> float:
    """Foveated FovVideoVDP quality in JOD (10 = indistinguishable) of a single frame; needs pyfvvdp.

    ``display`` names one of pyfvvdp's display models (its photometry: peak luminance, contrast,
    ambient light; ``standard_hmd`` is a 100 cd/m^2 headset). The angular size of the image comes from:

    - ``fov_deg``: the horizontal FOV of this image (a number, or (horizontal, vertical) of which the
      horizontal is used: pyfvvdp assumes square pixels), so pixels per degree match the render;
    - or ``geometry``: a ``pyfvvdp.fvvdp_display_geometry`` of your own;
    - or neither: the named display's geometry (``standard_hmd``: 1440 x 1600, 110 deg diagonal),
      whose resolution need not be the image's, so prefer ``fov_deg`` for renders.

    The fixation point is ``gaze_px`` (pixel centres at +0.5, see the module doc). ``device`` is a
    torch device; None lets pyfvvdp pick (CUDA when available).
    """
    r, t = _pair(ref, test)
    gx, gy = _gaze(gaze_px)
    if fov_deg is not None and geometry is not None:
        raise FovrayError("pass fov_deg or geometry to fvvdp_jod, not both")
    fov_h = None
    if fov_deg is not None:
        fov_h = _positive(fov_deg, "fov_deg", 180.0) if np.ndim(fov_deg) == 0 else _fov_pair(fov_deg, "fov_deg")[0]
    if not isinstance(display, str):
        raise FovrayError(f"display = {display!r}; expected a pyfvvdp display model name such as 'standard_hmd'")
    pyfvvdp, torch = _fvvdp_module()
    h, w = r.shape[:2]
    if fov_h is not None:
        geometry = pyfvvdp.fvvdp_display_geometry((w, h), fov_horizontal=fov_h)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # pyfvvdp's own use of old scipy names
            metric = pyfvvdp.fvvdp(
                display_name=display, display_geometry=geometry, foveated=True, quiet=True, device=device
            )
    except RuntimeError as exc:  # unknown display name
        raise FovrayError(f"display = {display!r}: {str(exc).splitlines()[0]}") from None
    # pyfvvdp's fixation point counts pixel centres from 0 (it adds 0.5 itself).
    fixation = torch.tensor([gx - 0.5, gy - 0.5], dtype=torch.float32)
    enc = [torch.from_numpy(linear_to_srgb(x).astype(np.float32)) for x in (t, r)]
    with torch.no_grad():
        q, _ = metric.predict(enc[0], enc[1], dim_order="HWC", fixation_point=fixation)
    return float(q)


# ---------------------------------------------------------------- all at once


def compare(ref, test, gaze_px, fov_deg_hv, fovea_deg: float = 5.0, metrics: Sequence[str] = METRICS) -> dict:
    """Every requested metric of a foveated frame against its reference, in one dict.

    Keys: ``psnr_fovea, psnr, ssim_fovea, ssim, flip, jod`` (None when not requested or when the
    optional package is missing) and ``missing``: one message per metric whose package is missing.
    The fovea is the disc within ``fovea_deg`` of the gaze; FLIP uses the centre pixels per degree
    of ``fov_deg_hv``; JOD uses pyfvvdp's ``standard_hmd`` photometry at this image's FOV.
    """
    r, t = _pair(ref, test)
    fh, fv = _fov_pair(fov_deg_hv, "fov_deg_hv")
    wanted = (metrics,) if isinstance(metrics, str) else tuple(metrics)
    unknown = [m for m in wanted if m not in METRICS]
    if unknown:
        raise FovrayError(f"unknown metric(s) {unknown}; allowed: {', '.join(METRICS)}")
    out: dict = {"psnr_fovea": None, "psnr": None, "ssim_fovea": None, "ssim": None, "flip": None, "jod": None}
    missing: list[str] = []
    fovea = None
    if "psnr" in wanted or "ssim" in wanted:
        fovea = fovea_mask(r.shape, gaze_px, (fh, fv), fovea_deg)
        if not fovea.any():
            raise FovrayError(f"no pixel lies within fovea_deg = {fovea_deg} of gaze_px = {tuple(gaze_px)}")
    if "psnr" in wanted:
        out["psnr"] = psnr(r, t)
        out["psnr_fovea"] = psnr(r, t, fovea)
    if "ssim" in wanted:
        s = ssim_map(r, t)
        out["ssim"] = float(s.mean())
        out["ssim_fovea"] = float(s[fovea].mean())
    if "flip" in wanted:
        try:
            _flip_module()
        except FovrayError as exc:
            missing.append(str(exc))
        else:
            out["flip"] = flip(r, t, pixels_per_degree(r.shape[1], fh))
    if "jod" in wanted:
        try:
            _fvvdp_module()
        except FovrayError as exc:
            missing.append(str(exc))
        else:
            out["jod"] = fvvdp_jod(r, t, gaze_px, fov_deg=(fh, fv))
    out["missing"] = missing
    return out
