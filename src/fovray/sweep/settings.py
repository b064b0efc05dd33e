"""What a sweep measures: the grid of settings, the scenes, the metrics, the columns of a row."""

from __future__ import annotations

import importlib
import importlib.util
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import FovrayError
from ..foveation import check_alpha, check_ratio
from ..interrupts import held

DEFAULT_FOVEA_DEG = 5.0
DEFAULT_BINS = 20
METRIC_KEYS = ("psnr_fovea", "psnr", "ssim_fovea", "ssim", "flip", "jod")
METRICS = ("psnr", "ssim", "flip", "jod")  # what --metrics may name
EYES = ("left", "right")
BUILTIN = "builtin"  # the scene name of the built-in room on the command line and in a RendererSpec

# Which task a row came from: sorting on "task" gives group-major order, the reference first.
KEY_COLUMNS = ("task", "group", "scene", "gaze_lx", "gaze_ly", "gaze_rx", "gaze_ry")
SETTING_COLUMNS = ("label", "method", "foveated", "inset", "map", "shape", "filter", "ratio", "ratio_actual",
                   "alpha", "alpha_source", "blur", "buffer_w", "buffer_h", "rays_primary", "rays_per_pixel",
                   "rays_shadow", "ms", "fps", "speedup", "ideal_speedup",
                   "share_of_ideal")


def pass_columns() -> tuple[str, ...]:
    """One `<pass>_ms` column per pipeline pass, in the pipeline's order: the one place that names them."""
    from ..render import PASS_NAMES

    return tuple(f"{p}_ms" for p in PASS_NAMES)


def csv_columns() -> list[str]:
    return (list(KEY_COLUMNS) + list(SETTING_COLUMNS) + list(pass_columns()) + list(METRIC_KEYS)
            + [f"{k}_{eye}" for k in METRIC_KEYS for eye in EYES])


def time_columns() -> tuple[str, ...]:
    """Columns measured with a clock: they differ from run to run; every other column is reproducible."""
    return ("ms", "fps", "speedup", "share_of_ideal") + pass_columns()


# ---------------------------------------------------------------------------------------------
# The grid
# ---------------------------------------------------------------------------------------------


# The method axis: each name fixes the Foveation fields that tell the maps apart (README "Foveation").
METHODS = {
    "kfr": dict(inset=False, map="classic", shape="display", filter="bilinear"),  # KFR: every texel traced
    "classic": dict(inset=True, map="classic", shape="display", filter="bilinear"),  # KFR's map, the inset on
    "annular": dict(inset=True, map="annular", shape="display", filter="bilinear"),
    "shaped": dict(inset=True, map="annular", shape="isotropic", filter="bilinear"),  # the default
    "shaped+catmull-rom": dict(inset=True, map="annular", shape="isotropic", filter="catmull-rom"),
    "shaped+gaussian": dict(inset=True, map="annular", shape="isotropic", filter="gaussian"),
}
METHOD_FIELDS = ("inset", "map", "shape", "filter")


def method_fields(method: str | None) -> dict:
    """The Foveation fields a method sets ({} for None: the sweep's own foveation keeps them)."""
    if method is None:
        return {}
    if method not in METHODS:
        raise FovrayError(f"method {method!r} is not usable: allowed {', '.join(METHODS)}")
    return dict(METHODS[method])


@dataclass(frozen=True)
class SweepSetting:
    """One foveated configuration of the grid: requested ratio (the ray budget), kernel alpha (or
    'mar'), blur sigma, and the method (None: inset, map, shape and filter as the sweep's foveation)."""

    ratio: float
    alpha: float | str
    blur: float
    method: str | None = None

    @property
    def label(self) -> str:
        a = "mar" if isinstance(self.alpha, str) else f"a{self.alpha:g}"
        return ("" if self.method is None else f"{self.method} ") + f"r{self.ratio:g} {a} b{self.blur:g}"

    def foveation(self, base):
        """`base` (a Foveation: lens, and without a method inset, map, shape, filter) with this setting."""
        return replace(base, enabled=True, ratio=self.ratio, alpha=self.alpha, blur=self.blur, buffer=None,
                       **method_fields(self.method))


def split_list(text: str, flag: str, example: str = "0.5,0.25,0.1") -> list[str]:
    """Comma-separated items of `flag`, stripped; an empty list or item is a one-line error."""
    if not isinstance(text, str) or not text.strip():
        raise FovrayError(f"{flag} {text!r} is empty: allowed comma-separated values, e.g. {example}")
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise FovrayError(f"{flag} {text!r} has an empty item: allowed comma-separated values, e.g. {example}")
    return items


def _parse_values(text: str, flag: str, name: str, allowed: str, check, words=()) -> list:
    """Comma-separated numbers (or one of `words`), each passing `check`, no duplicates."""
    out: list = []
    for t in split_list(text, flag):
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


def parse_metrics(text: str) -> tuple[str, ...]:
    """'psnr,ssim' -> ('psnr', 'ssim'): a subset of psnr, ssim, flip, jod, in that order."""
    items = [t.lower() for t in split_list(text, "--metrics", "psnr,ssim")]
    for t in items:
        if t not in METRICS:
            raise FovrayError(f"metric {t!r} in --metrics is unknown: allowed {', '.join(METRICS)}")
        if items.count(t) > 1:
            raise FovrayError(f"metric {t!r} appears twice in --metrics: give each metric once")
    return tuple(m for m in METRICS if m in items)


def parse_methods(text: str) -> list[str]:
    """'kfr,shaped' -> ['kfr', 'shaped']: names of METHODS (any case), no duplicates, in the order given."""
    out = []
    for t in split_list(text, "--methods", "kfr,annular,shaped"):
        m = t.lower()
        if m not in METHODS:
            raise FovrayError(f"method {t!r} in --methods is not usable: allowed {', '.join(METHODS)}")
        if m in out:
            raise FovrayError(f"method {t!r} appears twice in --methods: give each method once")
        out.append(m)
    return out


def parse_scenes(text: str | None) -> list[str]:
    """The sweep's scenes: a comma-separated list of scene paths or 'builtin' (None: the built-in room alone).
    'default' is the built-in room too, as for `fovray render`."""
    if text is None:
        return [BUILTIN]
    out, keys = [], []
    for t in split_list(text, "scene", "builtin,../shared/scenes/cornell_box"):
        t = BUILTIN if t.lower() in (BUILTIN, "default") else t
        key = scene_key(t)  # resolves the path: once an item
        if key in keys:
            first = out[keys.index(key)]
            raise FovrayError(f"scene {t!r} appears twice{'' if first == t else f' (as {first!r})'}: give each scene once")
        out.append(t)
        keys.append(key)
    return out


def scene_key(t: str) -> str:
    """The file a sweep's scene names: a folder and its scene.json, or two spellings of a path, are one scene."""
    if t == BUILTIN:
        return t
    p = Path(t)
    return str((p / "scene.json" if p.is_dir() else p).resolve())


def sweep_settings(ratios, alphas, blur: float = 1.0, blur_off_too: bool = False, methods=None) -> list[SweepSetting]:
    """The grid, method-major then ratio-major: (method x) ratio x alpha (x blur on/off when asked;
    'off' is blur 0). `methods`: names of METHODS, or None for the sweep's own foveation alone."""
    blurs = [float(blur)] + ([0.0] if blur_off_too and blur > 0 else [])
    for m in methods or ():
        method_fields(m)
    return [SweepSetting(float(r), a if isinstance(a, str) else float(a), b, m)
            for m in (methods or [None]) for r in ratios for a in alphas for b in blurs]


# ---------------------------------------------------------------------------------------------
# Optional packages
# ---------------------------------------------------------------------------------------------

# (import names, what they give, install hint)
OPTIONAL = {
    "flip": (("flip_evaluator",), "FLIP skipped", "pip install 'fovray[metrics]'"),
    "jod": (("torch", "pyfvvdp"), "JOD skipped", "pip install 'fovray[jod]'"),
    "plots": (("matplotlib",), "plots skipped", "pip install 'fovray[metrics]'"),
    "progress": (("tqdm",), "progress bar off", "pip install 'fovray[metrics]'"),
    "parquet": (("pyarrow",), "rows.parquet and --resume off", "pip install 'fovray[cluster]'"),
}


def available_optional(notice="stderr", progress: bool = True, metrics: tuple[str, ...] | None = None) -> dict[str, bool]:
    """Which optional parts can run; prints one line for each that cannot (no traceback).
    `notice`: a text file, None (silent) or "stderr" (sys.stderr as it is at call time).
    `metrics`: the metrics asked for (None: all that are installed); one asked for and missing is an error."""
    notice = sys.stderr if notice == "stderr" else notice
    have = {}
    for key, (modules, what, hint) in OPTIONAL.items():
        if (key == "progress" and not progress) or (metrics is not None and key in METRICS and key not in metrics):
            have[key] = False  # not wanted: nothing to say
            continue
        reason = None
        for mod in modules:
            # find_spec, not an import: importing torch takes seconds and swallows a Ctrl-C that
            # lands meanwhile; the metric imports it when it first runs
            try:
                found = importlib.util.find_spec(mod) is not None
            except (ImportError, ValueError):
                found = False
            if not found:
                reason = hint
                break
            try:
                if mod not in ("torch", "pyfvvdp"):
                    with held():  # a Ctrl-C meanwhile arrives after the import, not inside its handlers
                        importlib.import_module(mod)
            except ImportError:
                reason = hint
                break
            except Exception as exc:  # a broken install: say why in one line
                reason = f"{mod} failed to import ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}); {hint}"
                break
        have[key] = reason is None
        if reason is not None and metrics is not None and key in metrics:
            raise FovrayError(f"metric {key!r} in --metrics is not installed: {reason}")
        if reason is not None and notice is not None:
            print(f"fovray: {what}: {reason}", file=notice)
    return have


def chosen_metrics(have: dict[str, bool], metrics: tuple[str, ...] | None = None) -> tuple[str, ...]:
    """The metrics to compute: those asked for (PSNR and SSIM always), or every installed one."""
    wanted = METRICS if metrics is None else metrics
    return tuple(m for m in METRICS if m in ("psnr", "ssim") or (m in wanted and have.get(m)))
