"""Measure it: speed and quality over a grid of foveation settings, each against the full-resolution frame.

    settings = sweep_settings([0.5, 0.25, 0.1], [1, 2, 4], blur=1.0, blur_off_too=True)
    result = run_sweep(renderer, settings, gaze=(0.5, 0.5))
    write_sweep(result, "out/")        # sweep.csv, sweep.json, quality/time/eccentricity plots

Every setting is timed as `fovray bench` times it (bench.bench_settings: warm-up, then profiled
and back-to-back frames) and its display image compared, per eye, with the full-resolution frame
(Foveation(enabled=False): same renderer, camera, gaze and lights; DESIGN.md "Measuring quality").
The first row is that reference against itself, a built-in sanity check (PSNR inf, FLIP 0, JOD 10).

Two eyes -> one number: PSNR is averaged in the MSE domain (so one identical eye does not make
the mean infinite), the other metrics arithmetically; both eyes' values are kept (`_left`, `_right`).

FLIP (flip-evaluator), FovVideoVDP (pyfvvdp on torch), the plots (matplotlib) and the progress bar
(tqdm) are optional: without them their columns stay empty, with one line saying what to install.
"""

from __future__ import annotations

import csv
import importlib
import io
import json
import math
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import __version__
from . import metrics as M
from .errors import FovrayError
from .foveation import check_alpha, check_ratio
from .outputs import write_atomic

DEFAULT_FOVEA_DEG = 5.0
DEFAULT_BINS = 20
METRIC_KEYS = ("psnr_fovea", "psnr", "ssim_fovea", "ssim", "flip", "jod")
EYES = ("left", "right")
PASS_COLUMNS = ("gbuffer_ms", "shade_ms", "blur_ms", "inverse_ms")

CSV_COLUMNS = (
    ["label", "foveated", "ratio", "ratio_actual", "alpha", "alpha_source", "blur", "buffer_w", "buffer_h",
     "rays_primary", "rays_shadow", "ms", "fps", "speedup", "ideal_speedup", "share_of_ideal"]
    + list(PASS_COLUMNS)
    + list(METRIC_KEYS)
    + [f"{k}_{eye}" for k in METRIC_KEYS for eye in EYES]
)

# Optional packages: (import names, what they give, install hint).
OPTIONAL = {
    "flip": (("flip_evaluator",), "FLIP skipped", "pip install 'fovray[metrics]'"),
    "jod": (("torch", "pyfvvdp"), "JOD skipped", "pip install 'fovray[jod]'"),
    "plots": (("matplotlib",), "plots skipped", "pip install 'fovray[metrics]'"),
    "progress": (("tqdm",), "progress bar off", "pip install 'fovray[metrics]'"),
}


# ---------------------------------------------------------------------------------------------
# Settings
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepSetting:
    """One foveated configuration of the grid: requested ratio, kernel alpha (or 'mar'), blur sigma."""

    ratio: float
    alpha: float | str
    blur: float

    @property
    def label(self) -> str:
        a = "mar" if isinstance(self.alpha, str) else f"a{self.alpha:g}"
        return f"r{self.ratio:g} {a} b{self.blur:g}"


def _split(text: str, flag: str) -> list[str]:
    if not isinstance(text, str) or not text.strip():
        raise FovrayError(f"{flag} {text!r} is empty: allowed comma-separated values, e.g. 0.5,0.25,0.1")
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise FovrayError(f"{flag} {text!r} has an empty item: allowed comma-separated values, e.g. 0.5,0.25,0.1")
    return items


def _parse_values(text: str, flag: str, name: str, allowed: str, check, words=()) -> list:
    """Comma-separated numbers (or one of `words`), each passing `check`, no duplicates."""
    out: list = []
    for t in _split(text, flag):
        if t.lower() in words:
            v = t.lower()
        else:
            try:
                v = float(t)
            except ValueError:
                raise FovrayError(f"{name} {t!r} in {flag} is not a number: allowed {allowed}") from None
            try:
                check(v)
            except FovrayError:
                raise FovrayError(f"{name} {t!r} in {flag} is out of range: allowed {allowed}") from None
        if v in out:
            raise FovrayError(f"{name} {t!r} appears twice in {flag}: give each value once")
        out.append(v)
    return out


def parse_ratios(text: str) -> list[float]:
    """'0.5,0.25,0.1' -> [0.5, 0.25, 0.1]; each 0 < ratio <= 1, no duplicates."""
    return _parse_values(text, "--ratios", "ratio", "0 < ratio <= 1", check_ratio)


def parse_alphas(text: str) -> list[float | str]:
    """'1,2,4' (or with 'mar') -> [1.0, 2.0, 4.0]; each 1 <= alpha <= 16 or 'mar', no duplicates."""
    return _parse_values(text, "--alphas", "alpha", "1 <= alpha <= 16 or 'mar'", check_alpha, words=("mar",))


def sweep_settings(ratios, alphas, blur: float = 1.0, blur_off_too: bool = False) -> list[SweepSetting]:
    """The grid, ratio-major: ratio x alpha (x blur on/off when asked; 'off' is blur 0)."""
    blurs = [float(blur)] + ([0.0] if blur_off_too and blur > 0 else [])
    return [SweepSetting(float(r), a if isinstance(a, str) else float(a), b) for r in ratios for a in alphas for b in blurs]


# ---------------------------------------------------------------------------------------------
# Optional packages
# ---------------------------------------------------------------------------------------------


def available_optional(notice="stderr", progress: bool = True) -> dict[str, bool]:
    """Which optional parts can run; prints one line for each that cannot (no traceback).
    `notice`: a text file, None (silent) or "stderr" (sys.stderr as it is at call time)."""
    notice = sys.stderr if notice == "stderr" else notice
    have = {}
    for key, (modules, what, hint) in OPTIONAL.items():
        if key == "progress" and not progress:
            have[key] = False  # not wanted: nothing to say
            continue
        reason = None
        for mod in modules:
            try:
                importlib.import_module(mod)
            except ImportError:
                reason = hint
                break
            except Exception as exc:  # a broken install: say why in one line
                reason = f"{mod} failed to import ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}); {hint}"
                break
        have[key] = reason is None
        if reason is not None and notice is not None:
            print(f"fovray: {what}: {reason}", file=notice)
    return have


class _Progress:
    """tqdm on stderr when installed, else nothing (the notice already said so)."""

    def __init__(self, total: int, enabled: bool, use_tqdm: bool):
        self.bar = None
        if enabled and use_tqdm:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc="fovray sweep", unit="setting", file=sys.stderr, leave=False)

    def step(self, label: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(label, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# ---------------------------------------------------------------------------------------------
# Measuring
# ---------------------------------------------------------------------------------------------


def _eye_images(frame, width: int) -> list[np.ndarray]:
    """Frame.image (H, 2W, 3) sRGB uint8 -> [left, right] linear float (H, W, 3)."""
    from .color import srgb_to_linear

    lin = srgb_to_linear(frame.image)
    return [np.ascontiguousarray(lin[:, :width]), np.ascontiguousarray(lin[:, width:])]


def _mean_psnr(values: list[float]) -> float:
    """Two eyes' PSNR averaged in the MSE domain (peak 1): inf only if both eyes are identical."""
    mse = [10.0 ** (-v / 10.0) for v in values]  # inf dB -> 0
    m = sum(mse) / len(mse)
    return math.inf if m == 0.0 else -10.0 * math.log10(m)


def _combine(per_eye: list[dict]) -> dict:
    out = {}
    for k in METRIC_KEYS:
        vals = [e[k] for e in per_eye]
        if any(v is None for v in vals):
            out[k] = None
        elif k.startswith("psnr"):
            out[k] = _mean_psnr(vals)
        else:
            out[k] = float(np.mean(vals))
        for eye, v in zip(EYES, vals):
            out[f"{k}_{eye}"] = v
    return out


class _Reference:
    """The full-resolution frame per eye, with what every comparison needs: fov, gaze, eccentricity."""

    def __init__(self, frame, fovea_deg: float, bins: int):
        r = frame.renderer
        self.width, self.height = r.width, r.height
        self.images = _eye_images(frame, r.width)
        self.fov = [(e.hfov_deg, e.vfov_deg) for e in frame.eyes]
        self.gaze_px = [tuple(map(float, g)) for g in frame.gaze_px]
        self.ecc = [M.eccentricity_deg((r.height, r.width), g, fh, fv) for g, (fh, fv) in zip(self.gaze_px, self.fov)]
        emax = max(float(e.max()) for e in self.ecc)
        self.edges = np.linspace(0.0, max(emax, 1e-6), bins + 1)
        self.counts = [np.histogram(e, self.edges)[0] for e in self.ecc]
        self.fovea_deg = fovea_deg
        for eye, g, f in zip(EYES, self.gaze_px, self.fov):
            if not M.fovea_mask((r.height, r.width), g, f, fovea_deg).any():
                raise FovrayError(f"no {eye}-eye pixel lies within the fovea ({fovea_deg:g} deg) of the gaze: "
                                  "use a larger --fovea-deg or a larger image")

    def compare(self, frame, metrics: tuple[str, ...]) -> tuple[dict, dict]:
        """-> (metric columns, error-vs-eccentricity curve) of a frame against this reference."""
        tests = _eye_images(frame, self.width)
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
        return _combine(per_eye), curve


def _timing_row(renderer, label: str, fov, frames: int, warmup: int, gaze) -> dict:
    from .bench import bench_settings

    return bench_settings(renderer, [(label, fov)], frames=frames, warmup=warmup, gaze=gaze)[0]


def run_sweep(renderer, settings: list[SweepSetting], *, gaze=None, fixate=None, frames: int = 10,
              warmup: int = 2, fovea_deg: float = DEFAULT_FOVEA_DEG, bins: int = DEFAULT_BINS,
              progress: bool = True, notice="stderr", scene_name: str | None = None) -> dict:
    """Time and compare the full-resolution frame and every setting. Returns {"header", "settings"}.

    `gaze` / `fixate` are as for Renderer.render; the gaze is the same for every setting. The
    renderer's own foveation (lens) is kept; ratio, alpha and blur come from each setting.
    """
    from .pipeline import Foveation

    if not settings:
        raise FovrayError("the sweep has no settings: give at least one ratio and one alpha")
    if not (isinstance(frames, int) and 1 <= frames <= 10000):
        raise FovrayError(f"frames {frames!r} is out of range: allowed 1..10000")
    if not (isinstance(warmup, int) and 0 <= warmup <= 1000):
        raise FovrayError(f"warmup {warmup!r} is out of range: allowed 0..1000")
    if not (isinstance(fovea_deg, (int, float)) and math.isfinite(fovea_deg) and 0 < fovea_deg < 90):
        raise FovrayError(f"fovea radius {fovea_deg!r} deg is out of range: allowed 0 < deg < 90")
    if not (isinstance(bins, int) and 1 <= bins <= 1000):
        raise FovrayError(f"bins {bins!r} is out of range: allowed 1..1000 eccentricity bins")
    for s in settings:
        Foveation(ratio=s.ratio, alpha=s.alpha, blur=s.blur).validate()

    have = available_optional(notice, progress)
    metrics = ("psnr", "ssim") + (("flip",) if have["flip"] else ()) + (("jod",) if have["jod"] else ())
    # one normalised gaze for every setting and for the header: a fixation point becomes the gaze it projects to
    eyes = renderer.eyes_for()
    gaze_px = renderer.gaze_pixels(eyes, gaze, fixate)
    gaze_n = [(x / renderer.width, y / renderer.height) for x, y in gaze_px]

    base_fov = renderer.foveation
    bar = _Progress(len(settings) + 1, progress, have["progress"])
    rows = []
    try:
        full = replace(base_fov, enabled=False)
        t = _timing_row(renderer, "full", full, frames, warmup, gaze_n)
        ref_frame = renderer.render(gaze=gaze_n)
        ref = _Reference(ref_frame, float(fovea_deg), bins)
        q, curve = ref.compare(ref_frame, metrics)
        rows.append(_row("full", None, t, q, curve, full_ms=t["frame_ms"]))
        bar.step("full")
        for s in settings:
            fov = replace(base_fov, enabled=True, ratio=s.ratio, alpha=s.alpha, blur=s.blur, buffer=None)
            t = _timing_row(renderer, s.label, fov, frames, warmup, gaze_n)
            frame = renderer.render(gaze=gaze_n)
            q, curve = ref.compare(frame, metrics)
            rows.append(_row(s.label, s, t, q, curve, full_ms=rows[0]["ms"]))
            bar.step(s.label)
    finally:
        bar.close()
        renderer.set_foveation(base_fov)

    r = renderer
    ppd = [M.pixels_per_degree(r.width, fh) for fh, _ in ref.fov]
    header = {
        "fovray": __version__,
        "scene": {**r.scene_summary, "name": scene_name or r.scene_summary.get("name")},
        "device": r.device,
        "bvh": r.bvh["builder"],
        "display": {"per_eye": [r.width, r.height], "image": [2 * r.width, r.height], "preset": r.preset},
        "fov_deg": {"horizontal": ref.fov[0][0], "vertical": ref.fov[0][1]},
        "pixels_per_degree": ppd[0],
        "ipd": r.ipd,
        "lens": base_fov.lens if isinstance(base_fov.lens, str) else list(base_fov.lens),
        "gaze": {"normalised": [list(g) for g in gaze_n], "px": [list(g) for g in ref.gaze_px],
                 "fixate": None if fixate is None else [float(v) for v in fixate]},
        "fovea_deg": float(fovea_deg),
        "frames": frames,
        "warmup": warmup,
        "metrics": list(metrics),
        "skipped": [k for k in ("flip", "jod", "plots") if not have[k]],
        "eye_average": "psnr: in the MSE domain; others: arithmetic mean of the two eyes",
        "eccentricity_bins_deg": {"edges": ref.edges.tolist(),
                                  "centres": ((ref.edges[:-1] + ref.edges[1:]) / 2).tolist(),
                                  "pixels": (ref.counts[0] + ref.counts[1]).tolist()},
        "nonfinite": "in sweep.json, null stands for inf (PSNR of identical images) or NaN (an empty bin)",
    }
    return {"header": header, "settings": rows, "plots_available": have["plots"]}


def _row(label: str, s: SweepSetting | None, t: dict, q: dict, curve: dict, full_ms: float) -> dict:
    foveated = s is not None
    ms = t["frame_ms"]
    ratio = s.ratio if foveated else 1.0
    row = {
        "label": label,
        "foveated": foveated,
        "ratio": ratio,
        "ratio_actual": t["ratio"],
        "alpha": t["alpha"],
        "alpha_source": (("mar" if s.alpha == "mar" else "given") if foveated else None),
        "blur": t["blur"],
        "buffer_w": t["buffer"][0],
        "buffer_h": t["buffer"][1],
        "rays_primary": t["rays"]["primary"],
        "rays_shadow": t["rays"]["shadow"],
        "ms": ms,
        "fps": 1e3 / ms if ms > 0 else None,
        "speedup": full_ms / ms if ms > 0 else None,
        "ideal_speedup": 1.0 / t["ratio"],
        "share_of_ideal": (full_ms / ms) * t["ratio"] if ms > 0 else None,
    }
    for p in PASS_COLUMNS:
        row[p] = t["passes_ms"].get(p[: -len("_ms")])
    row.update(q)
    row["error_vs_eccentricity"] = curve
    return row


# ---------------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------------


OUTPUT_NAMES = ("sweep.csv", "sweep.json", "quality_vs_ratio.png", "time_vs_ratio.png", "error_vs_eccentricity.png")


def output_paths(out_dir, plots: bool = True) -> list[Path]:
    d = Path(out_dir)
    return [d / n for n in OUTPUT_NAMES if plots or not n.endswith(".png")]


def check_out_dir(out_dir, protect=()) -> Path:
    """The output folder (created if missing) and a check that no output is an input file."""
    d = Path(out_dir)
    if d.exists() and not d.is_dir():
        raise FovrayError(f"--out {str(d)!r} is a file: give a folder for sweep.csv, sweep.json and the plots")
    protected = {Path(p).resolve() for p in protect if p}
    for p in output_paths(d):
        if p.resolve() in protected:
            raise FovrayError(f"output {str(p)!r} would overwrite an input file: choose another --out")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FovrayError(f"--out {str(d)!r} cannot be created: {exc.strerror or exc}") from None
    return d


def write_sweep(result: dict, out_dir, protect=()) -> list[Path]:
    """sweep.csv, sweep.json and (with matplotlib) three PNG plots, each written whole. Returns the paths."""
    d = check_out_dir(out_dir, protect)
    rows = result["settings"]
    written = []
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r[k]) for k in CSV_COLUMNS})
    write_atomic(d / "sweep.csv", buf.getvalue().encode())
    written.append(d / "sweep.csv")
    doc = {"header": result["header"], "settings": rows}
    write_atomic(d / "sweep.json", json.dumps(_finite(doc), indent=1, allow_nan=False).encode())
    written.append(d / "sweep.json")
    if result.get("plots_available", True):
        for name, png in plot_pngs(result):
            write_atomic(d / name, png)
            written.append(d / name)
    return written


# ---------------------------------------------------------------------------------------------
# Plots (matplotlib's Agg canvas: no display needed)
# ---------------------------------------------------------------------------------------------


def _series(rows):
    """Foveated rows grouped into lines, one per (alpha, blur), each sorted by ratio.
    alpha 'mar' is one line although its fitted alpha changes with the ratio."""
    groups: dict = {}
    for r in rows:
        if r["foveated"]:
            alpha = "mar" if r["alpha_source"] == "mar" else r["alpha"]
            groups.setdefault((alpha, r["blur"]), []).append(r)
    two_blurs = len({blur for _, blur in groups}) > 1
    out = []
    for (alpha, blur), rs in sorted(groups.items(), key=lambda kv: (kv[0][0] == "mar", kv[0][0] if kv[0][0] != "mar" else 0, -kv[0][1])):
        name = f"alpha {alpha}" if alpha == "mar" else f"alpha {alpha:g}"
        if two_blurs:
            name += f", blur {blur:g}" if blur > 0 else ", no blur"
        out.append((name, blur, sorted(rs, key=lambda r: r["ratio"])))
    return out, two_blurs


def plot_pngs(result: dict) -> list[tuple[str, bytes]]:
    """(file name, PNG bytes) of: quality vs ratio, time vs ratio, error vs eccentricity."""
    # Figure + the Agg canvas directly: no pyplot, so no global backend switch and no display
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    h, rows = result["header"], result["settings"]
    series, two_blurs = _series(rows)
    full = rows[0]
    title = (f"{h['scene']['name']}, 2x{h['display']['per_eye'][0]}x{h['display']['per_eye'][1]}, "
             f"{h['fov_deg']['horizontal']:.0f}x{h['fov_deg']['vertical']:.0f} deg, {h['device']}")
    pngs = []

    def figure(w, h):
        fig = Figure(figsize=(w, h), layout="constrained")
        FigureCanvasAgg(fig)
        return fig

    def png(fig):
        data = io.BytesIO()
        fig.savefig(data, format="png", dpi=110)
        return data.getvalue()

    def style(blur):
        return "-" if (blur > 0 or not two_blurs) else "--"

    ratios = sorted({r["ratio"] for r in rows if r["foveated"]})

    def ratio_axis(ax, upto_full=False):
        """Log ratio axis ticked at the swept ratios, in plain numbers."""
        ax.set_xscale("log")
        ticks = ratios + ([1.0] if upto_full and 1.0 not in ratios else [])
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.minorticks_off()
        ax.set_xlabel("ratio (traced texels / display pixels)")

    # quality vs ratio
    fig = figure(10, 7.5)
    axes = fig.subplots(2, 2)
    panels = [("psnr_fovea", f"PSNR within {h['fovea_deg']:g} deg of the gaze (dB)", None),
              ("psnr", "PSNR, whole frame (dB)", None),
              ("flip", "FLIP (0 = identical)", "flip"),
              ("jod", "FovVideoVDP (JOD, 10 = identical)", "jod")]
    for ax, (key, label, needs) in zip(axes.ravel(), panels):
        ax.set_title(label, fontsize=10)
        ratio_axis(ax)
        if needs and needs not in h["metrics"]:
            ax.text(0.5, 0.5, f"not measured: {needs} package missing", ha="center", va="center",
                    transform=ax.transAxes, color="grey")
            continue
        for name, blur, rs in series:
            pts = [(r["ratio"], r[key]) for r in rs if r[key] is not None and math.isfinite(r[key])]
            if pts:
                x, y = zip(*pts)
                ax.plot(x, y, style(blur), marker="o", label=name)
        if key == "jod":
            ax.axhline(10.0, color="grey", lw=0.8, ls=":")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Quality against the full-resolution frame ({title})", fontsize=11)
    pngs.append(("quality_vs_ratio.png", png(fig)))

    # time vs ratio
    fig = figure(7, 5)
    ax = fig.subplots()
    for name, blur, rs in series:
        ax.plot([r["ratio"] for r in rs], [r["ms"] for r in rs], style(blur), marker="o", label=name)
    if ratios:
        xs = [min(ratios), 1.0]
        ax.plot(xs, [full["ms"] * x for x in xs], "k:", label="ideal (full ms x ratio)")
    ax.axhline(full["ms"], color="grey", lw=0.8, label=f"full resolution ({full['ms']:.3g} ms)")
    ratio_axis(ax, upto_full=True)
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.set_ylabel("frame time (ms, both eyes)")
    ax.set_title(f"Frame time vs ratio ({title})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    pngs.append(("time_vs_ratio.png", png(fig)))

    # error vs eccentricity
    fig = figure(8, 5)
    ax = fig.subplots()
    centres = h["eccentricity_bins_deg"]["centres"]
    for r in rows:
        if not r["foveated"]:
            continue
        y = np.array([np.nan if v is None else v for v in r["error_vs_eccentricity"]["rmse"]], float)
        ax.plot(centres, y, style(r["blur"]), marker=".", label=r["label"])
    ax.axvline(h["fovea_deg"], color="grey", lw=0.8, ls=":", label=f"fovea ({h['fovea_deg']:g} deg)")
    ax.set_xlabel("eccentricity from the gaze (deg)")
    ax.set_ylabel("RMSE of sRGB values (both eyes)")
    ax.set_title(f"Error vs eccentricity ({title})", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2 if len(rows) > 8 else 1)
    pngs.append(("error_vs_eccentricity.png", png(fig)))
    return pngs


def _finite(o):
    """Strict JSON: inf / NaN -> null (the header says so); numpy scalars -> Python numbers."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def format_table(result: dict) -> str:
    h = result["header"]
    lines = [
        f"scene {h['scene']['name']} | display 2x{h['display']['per_eye'][0]}x{h['display']['per_eye'][1]} "
        f"| fov {h['fov_deg']['horizontal']:.1f}x{h['fov_deg']['vertical']:.1f} deg | device {h['device']} "
        f"| fovea {h['fovea_deg']:g} deg",
        f"{'setting':<16} {'buffer':>11} {'alpha':>5} {'ms':>9} {'speedup':>8} {'ideal':>6} "
        f"{'PSNRfov':>8} {'PSNR':>7} {'SSIMfov':>7} {'SSIM':>6} {'FLIP':>6} {'JOD':>5}",
    ]

    def f(v, spec):
        return f"{'-':>{spec.split('.')[0]}}" if v is None else format(v, spec)

    for r in result["settings"]:
        alpha = "-" if r["alpha"] is None else f"{r['alpha']:.2f}"
        lines.append(
            f"{r['label']:<16} {r['buffer_w']:>5}x{r['buffer_h']:<5} {alpha:>5} {r['ms']:9.3f} "
            f"{f(r['speedup'], '7.2f')}x {r['ideal_speedup']:6.2f} {f(r['psnr_fovea'], '8.2f')} "
            f"{f(r['psnr'], '7.2f')} {f(r['ssim_fovea'], '7.4f')} {f(r['ssim'], '6.4f')} "
            f"{f(r['flip'], '6.4f')} {f(r['jod'], '5.2f')}"
        )
    return "\n".join(lines)
