"""Scoring one frame: timing as `fovray bench` times it, quality per eye against the reference frame.

Two eyes -> one number: PSNR is averaged in the MSE domain (so one identical eye does not make
the mean infinite), the other metrics arithmetically; both eyes' values are kept (`_left`, `_right`).
"""

from __future__ import annotations

import math

import numpy as np

from .. import metrics as M
from ..errors import FovrayError
from .settings import EYES, METRIC_KEYS, SweepSetting, pass_columns


def eye_images(image: np.ndarray, width: int) -> list[np.ndarray]:
    """Frame.image (H, 2W, 3) sRGB uint8 -> [left, right] linear float (H, W, 3)."""
    from ..color import srgb_to_linear

    lin = srgb_to_linear(image)
    return [np.ascontiguousarray(lin[:, :width]), np.ascontiguousarray(lin[:, width:])]


def mean_psnr(values: list[float]) -> float:
    """Two eyes' PSNR averaged in the MSE domain (peak 1): inf only if both eyes are identical."""
    mse = [10.0 ** (-v / 10.0) for v in values]  # inf dB -> 0
    m = sum(mse) / len(mse)
    return math.inf if m == 0.0 else -10.0 * math.log10(m)


def combine_eyes(per_eye: list[dict]) -> dict:
    out = {}
    for k in METRIC_KEYS:
        vals = [e[k] for e in per_eye]
        if any(v is None for v in vals):
            out[k] = None
        elif k.startswith("psnr"):
            out[k] = mean_psnr(vals)
        else:
            out[k] = float(np.mean(vals))
        for eye, v in zip(EYES, vals):
            out[f"{k}_{eye}"] = v
    return out


class Reference:
    """The full-resolution frame per eye, with what every comparison needs: fov, gaze, eccentricity.

    Built from the reference frame's sRGB image (what a reference task hands its settings' tasks),
    so any process can rebuild it exactly."""

    def __init__(self, image: np.ndarray, gaze_px, fov, fovea_deg: float, bins: int):
        height, width2 = image.shape[:2]
        self.width, self.height = width2 // 2, height
        self.images = eye_images(image, self.width)
        self.fov = [tuple(map(float, f)) for f in fov]
        self.gaze_px = [tuple(map(float, g)) for g in gaze_px]
        shape = (self.height, self.width)
        self.ecc = [M.eccentricity_deg(shape, g, fh, fv) for g, (fh, fv) in zip(self.gaze_px, self.fov)]
        emax = max(float(e.max()) for e in self.ecc)
        self.edges = np.linspace(0.0, max(emax, 1e-6), bins + 1)
        self.counts = [np.histogram(e, self.edges)[0] for e in self.ecc]
        self.fovea_deg = fovea_deg
        for eye, g, f in zip(EYES, self.gaze_px, self.fov):
            if not M.fovea_mask(shape, g, f, fovea_deg).any():
                raise FovrayError(f"no {eye}-eye pixel lies within the fovea ({fovea_deg:g} deg) of the gaze: "
                                  "use a larger --fovea-deg or a larger image")

    def compare(self, image: np.ndarray, metrics: tuple[str, ...]) -> tuple[dict, dict]:
        """-> (metric columns, error-vs-eccentricity curve) of a frame's image against this reference."""
        tests = eye_images(image, self.width)
        per_eye, rmse_eye = [], []
        for i in range(2):
            c = M.compare(self.images[i], tests[i], self.gaze_px[i], self.fov[i], self.fovea_deg, metrics)
            per_eye.append(c)
            _, rmse = M.error_vs_eccentricity(self.images[i], tests[i], self.ecc[i], self.edges)
            rmse_eye.append(rmse)
        # pool the eyes per bin, weighting each eye's mean squared error by its pixel count
        c0, c1 = self.counts
        se = np.nan_to_num(rmse_eye[0] ** 2) * c0 + np.nan_to_num(rmse_eye[1] ** 2) * c1
        n = c0 + c1
        with np.errstate(invalid="ignore", divide="ignore"):
            pooled = np.where(n > 0, np.sqrt(se / np.maximum(n, 1)), np.nan)
        curve = {"rmse": pooled.tolist(), "rmse_left": rmse_eye[0].tolist(), "rmse_right": rmse_eye[1].tolist()}
        return combine_eyes(per_eye), curve

    def eccentricity_bins(self) -> dict:
        return {"edges": self.edges.tolist(), "centres": ((self.edges[:-1] + self.edges[1:]) / 2).tolist(),
                "pixels": (self.counts[0] + self.counts[1]).tolist()}


def timing(renderer, label: str, fov, frames: int, warmup: int, gaze) -> dict:
    """One `fovray bench` row of this foveation (warm-up, profiled frames, back-to-back frames).
    The renderer is left with `fov` set, ready for the frame that is compared."""
    from ..bench import bench_settings

    row = bench_settings(renderer, [(label, fov)], frames=frames, warmup=warmup, gaze=gaze)[0]
    if renderer.foveation is not fov:
        renderer.set_foveation(fov)
    return row


def make_row(label: str, s: SweepSetting | None, t: dict, q: dict, curve: dict, full_ms: float, fov,
             display_px: int) -> dict:
    """A row of the table from a bench row `t`, metric columns `q` and the eccentricity curve.
    `fov`: the Foveation measured; `display_px`: both eyes' display pixels."""
    foveated = s is not None
    ms = t["frame_ms"]
    row = {
        "label": label,
        "method": s.method if foveated else None,
        "foveated": foveated,
        "inset": fov.inset if foveated else None,
        "map": fov.map if foveated else None,
        "shape": fov.shape if foveated else None,
        "filter": fov.filter if foveated else None,
        "ratio": s.ratio if foveated else 1.0,
        "ratio_actual": t["ratio"],
        "alpha": t["alpha"],
        "alpha_source": (("mar" if s.alpha == "mar" else "given") if foveated else None),
        "blur": t["blur"],
        "buffer_w": t["buffer"][0],
        "buffer_h": t["buffer"][1],
        "rays_primary": t["rays"]["primary"],
        "rays_per_pixel": t["rays"]["primary"] / display_px,
        "rays_shadow": t["rays"]["shadow"],
        "ms": ms,
        "fps": 1e3 / ms if ms > 0 else None,
        "speedup": full_ms / ms if ms > 0 else None,
        "ideal_speedup": 1.0 / t["ratio"],
        "share_of_ideal": (full_ms / ms) * t["ratio"] if ms > 0 else None,
    }
    for p in pass_columns():
        row[p] = t["passes_ms"].get(p[: -len("_ms")])
    row.update(q)
    row["error_vs_eccentricity"] = curve
    return row
