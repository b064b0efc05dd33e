"""Iso-quality: the rays each method needs to reach a quality target, read off a sweep's rows.

For each series (a method, with its alpha and blur) and each (scene, gaze) group, the rows at the
swept ray budgets give points (rays per display pixel, metric). The rays for a target are
interpolated linearly in log(rays) between the two budgets that bracket it, at the first crossing
from the fewest rays up: with points (x0, m0), (x1, m1), m0 < target <= m1,

    rays = exp(ln x0 + (target - m0) / (m1 - m0) * (ln x1 - ln x0)).

"at most": reached by a budget that does not bracket it, so those rays are an upper bound: the
fewest rays swept, or a budget whose frame is identical to the reference (PSNR inf) right after one
that misses; "not reached": no swept budget reaches it. Over the groups: the mean of the rays needed (an upper bound where a group
is "at most"; none where one is not reached) and, beside it, the worst group (the most rays).
Rays per display pixel are a frame's primary rays over both eyes' display pixels (2 W H).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

from ..errors import FovrayError
from .settings import METHODS, split_list

# what --iso-targets may name: (higher is better, the metric it needs, allowed values, check)
TARGET_METRICS = {
    "jod": (True, "jod", "0 < jod <= 10", lambda v: 0.0 < v <= 10.0),
    "psnr": (True, "psnr", "0 < psnr < 200 (dB)", lambda v: 0.0 < v < 200.0),
    "psnr_fovea": (True, "psnr", "0 < psnr_fovea < 200 (dB)", lambda v: 0.0 < v < 200.0),
    "ssim": (True, "ssim", "0 < ssim <= 1", lambda v: 0.0 < v <= 1.0),
    "ssim_fovea": (True, "ssim", "0 < ssim_fovea <= 1", lambda v: 0.0 < v <= 1.0),
    "flip": (False, "flip", "0 <= flip < 1 (lower is better)", lambda v: 0.0 <= v < 1.0),
}
DEFAULT_TARGETS = "jod=9.5,jod=9.7,psnr=33"
REACHED, AT_MOST, NOT_REACHED = "reached", "at most", "not reached"
ISO_COLUMNS = ("series", "method", "over", "scene", "group", "metric", "target", "rays_per_pixel", "status", "reached",
               "of")
NOTE = ("rays_per_pixel: primary rays over both eyes' display pixels, interpolated in log(rays) between the "
        "two swept budgets that bracket the target (the first crossing from the fewest rays); status "
        "'at most': reached by rays_per_pixel, a budget that does not bracket it (the fewest swept, or "
        "one whose frame equals the reference): an upper bound; "
        "'not reached': no swept budget reaches it. over 'mean': the groups' mean (none unless every "
        "group reaches it; reached / of: how many do); 'worst': the group needing the most rays")


@dataclass(frozen=True)
class IsoTarget:
    metric: str  # a key of TARGET_METRICS (a row's column)
    value: float

    @property
    def higher_is_better(self) -> bool:
        return TARGET_METRICS[self.metric][0]

    @property
    def needs(self) -> str:
        """The --metrics name that measures it."""
        return TARGET_METRICS[self.metric][1]

    @property
    def label(self) -> str:
        unit = " dB" if self.metric.startswith("psnr") else ""
        return f"{self.metric.upper().replace('_FOVEA', ' fovea')} {self.value:g}{unit}"

    @property
    def text(self) -> str:
        return f"{self.metric}={self.value:g}"


def parse_iso_targets(text: str) -> list[IsoTarget]:
    """'jod=9.5,jod=9.7,psnr=33' -> IsoTargets, in the order given, no duplicates."""
    allowed = ", ".join(TARGET_METRICS)
    out: list[IsoTarget] = []
    for t in split_list(text, "--iso-targets", DEFAULT_TARGETS):
        name, eq, value = t.partition("=")
        name = name.strip().lower()
        if not eq:
            raise FovrayError(f"iso target {t!r} in --iso-targets is not usable: allowed METRIC=VALUE, METRIC one of "
                              f"{allowed}, e.g. jod=9.5")
        if name not in TARGET_METRICS:
            raise FovrayError(f"iso target metric {name!r} in --iso-targets is not usable: allowed {allowed}")
        rule, check = TARGET_METRICS[name][2], TARGET_METRICS[name][3]
        try:
            v = float(value)
        except ValueError:
            raise FovrayError(f"iso target value {value.strip()!r} of {name} in --iso-targets is not a number: "
                              f"allowed {rule}") from None
        if not (math.isfinite(v) and check(v)):
            raise FovrayError(f"iso target value {value.strip()!r} of {name} in --iso-targets is out of range: "
                              f"allowed {rule}")
        target = IsoTarget(name, v)
        if target in out:
            raise FovrayError(f"iso target {t!r} appears twice in --iso-targets: give each target once")
        out.append(target)
    return out


def check_targets(targets: list[IsoTarget], metrics: tuple[str, ...]) -> None:
    """Every target's metric is among those the sweep measures (`metrics`, as chosen_metrics gives)."""
    for t in targets:
        if t.needs not in metrics:
            raise FovrayError(f"iso target {t.text} is not usable: this sweep does not measure {t.needs} "
                              f"(measured: {', '.join(metrics)}); add it to --metrics, installed")


def measured_targets(targets: list[IsoTarget], metrics: tuple[str, ...]) -> list[IsoTarget]:
    """The targets whose metric is measured (the defaults, where an optional metric is not installed)."""
    return [t for t in targets if t.needs in metrics]


# ---------------------------------------------------------------------------------------------
# Rays to reach a target
# ---------------------------------------------------------------------------------------------


def rays_to_reach(points, target: float, higher_is_better: bool = True) -> tuple[float | None, str]:
    """-> (rays, status) for `points`, (rays, metric value) pairs at the swept budgets (None or NaN
    values are left out). See the module doc; (None, NOT_REACHED) also when no point is left."""
    sign = 1.0 if higher_is_better else -1.0
    pts = sorted((float(x), sign * float(v)) for x, v in points
                 if x is not None and x > 0 and v is not None and not math.isnan(v))
    goal = sign * float(target)
    for i, (x, v) in enumerate(pts):
        if v >= goal:
            if i == 0 or math.isinf(v):  # not bracketed: reached by these rays, maybe with fewer
                return x, (REACHED if v == goal else AT_MOST)
            x0, v0 = pts[i - 1]
            t = (goal - v0) / (v - v0)
            return math.exp(math.log(x0) + t * (math.log(x) - math.log(x0))), REACHED
    return None, NOT_REACHED


def _series_key(row: dict) -> tuple:
    alpha = "mar" if row.get("alpha_source") == "mar" else f"a{row['alpha']:g}"
    return (row.get("method") or "", alpha, float(row["blur"]))


def series_names(rows: list[dict]) -> dict:
    """Series key -> name: the method, with alpha and blur where the sweep varies them."""
    keys = sorted({_series_key(r) for r in rows}, key=lambda k: (k[0], k[1], -k[2]))
    varies = [len({k[i] for k in keys}) > 1 for i in range(3)]
    names = {}
    for m, a, b in keys:
        parts = ([m] if m else []) + ([a] if varies[1] or not m else []) + ([f"b{b:g}"] if varies[2] or not m else [])
        names[(m, a, b)] = " ".join(parts)
    return names


def _scene_names(result: dict) -> dict:
    """Group -> its scene's name (with the group where one scene is swept at several gazes)."""
    headers = result.get("groups", [result["header"]])
    names = {h["group"]: str(h["scene"]["name"]) for h in headers}
    counts: dict = {}
    for n in names.values():
        counts[n] = counts.get(n, 0) + 1
    return {g: (n if counts[n] == 1 else f"{n} ({g})") for g, n in names.items()}


def _method_order(key: tuple) -> tuple:
    order = list(METHODS)
    return (order.index(key[0]) if key[0] in order else -1, key[1], -key[2])


def iso_table(result: dict, targets: list[IsoTarget]) -> dict:
    """The iso-quality table of a sweep's result (run_sweep's): {"targets", "series", "scenes",
    "rows" (long form, ISO_COLUMNS), "points" (per series and group, what the plot draws), "note"}."""
    rows = [r for r in result["settings"] if r["foveated"]]
    scenes = _scene_names(result)
    names = series_names(rows)
    keys = sorted(names, key=_method_order)
    out_rows, points = [], []
    for key in keys:
        name = names[key]
        mine = [r for r in rows if _series_key(r) == key]
        per_target: dict = {t: [] for t in targets}
        for g in scenes:
            rs = sorted((r for r in mine if r["group"] == g), key=lambda r: r["rays_per_pixel"])
            if not rs:
                continue
            points.append({"series": name, "group": g, "scene": scenes[g],
                           "rays_per_pixel": [r["rays_per_pixel"] for r in rs],
                           **{m: [r.get(m) for r in rs] for m in dict.fromkeys(t.metric for t in targets)}})
            for t in targets:
                x, status = rays_to_reach([(r["rays_per_pixel"], r.get(t.metric)) for r in rs], t.value,
                                          t.higher_is_better)
                per_target[t].append((g, x, status))
                out_rows.append(_iso_row(name, key[0], "scene", scenes[g], g, t, x, status))
        for t in targets:
            got = per_target[t]
            if not got:
                continue
            missing = [c for c in got if c[2] == NOT_REACHED]
            if missing:
                mean, mean_status, worst = None, NOT_REACHED, missing[0]
            else:
                mean = sum(c[1] for c in got) / len(got)
                mean_status = AT_MOST if any(c[2] == AT_MOST for c in got) else REACHED
                worst = max(got, key=lambda c: c[1])
            out_rows.append({**_iso_row(name, key[0], "mean", "", "", t, mean, mean_status),
                             "reached": len(got) - len(missing), "of": len(got)})
            out_rows.append(_iso_row(name, key[0], "worst", scenes[worst[0]], worst[0], t, worst[1], worst[2]))
    return {"targets": [{"metric": t.metric, "value": t.value, "label": t.label,
                         "higher_is_better": t.higher_is_better} for t in targets],
            "series": [names[k] for k in keys], "scenes": list(scenes.values()), "rows": out_rows,
            "points": points, "note": NOTE}


def _iso_row(series, method, over, scene, group, t: IsoTarget, x, status) -> dict:
    return {"series": series, "method": method or None, "over": over, "scene": scene, "group": group,
            "metric": t.metric, "target": t.value, "rays_per_pixel": x, "status": status}


# ---------------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------------


def cell(row: dict) -> str:
    """'0.123', '<=0.060' (reached by those rays: an upper bound) or '-' (not reached); a mean that is
    not reached says how many groups reach it ('- (4/6)')."""
    x = row["rays_per_pixel"]
    if x is None:
        return f"- ({row['reached']}/{row['of']})" if row.get("of", 0) > 1 else "-"
    return f"<={x:.3f}" if row["status"] == AT_MOST else f"{x:.3f}"


def format_iso(iso: dict) -> str:
    """Markdown: per series the mean and the worst scene for each target, then per scene."""
    targets = [(t["metric"], t["value"], t["label"]) for t in iso["targets"]]
    by = {(r["series"], r["over"], r["scene"] if r["over"] == "scene" else "", r["metric"], r["target"]): r
          for r in iso["rows"]}
    head = ["series"] + [f"{lab} {w}" for _, _, lab in targets for w in ("mean", "worst")]
    lines = ["Rays per display pixel to reach each target (mean over scenes; worst scene beside it; "
             "- : not reached in the swept budgets, (k/n): k of n scenes reach it; <= : reached by those "
             "rays, maybe with fewer):", "",
             "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for s in iso["series"]:
        cells = [s]
        for m, v, _ in targets:
            mean, worst = by.get((s, "mean", "", m, v)), by.get((s, "worst", "", m, v))
            cells.append(cell(mean) if mean else "")
            cells.append(f"{cell(worst)} ({worst['scene']})" if worst else "")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "| scene | series | " + " | ".join(lab for _, _, lab in targets) + " |",
              "|" + " --- |" * (2 + len(targets))]
    for scene in iso["scenes"]:
        for s in iso["series"]:
            cells = [by.get((s, "scene", scene, m, v)) for m, v, _ in targets]
            if any(cells):
                lines.append(f"| {scene} | {s} | " + " | ".join(cell(c) if c else "" for c in cells) + " |")
    return "\n".join(lines)


def iso_csv(iso: dict) -> bytes:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=ISO_COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in iso["rows"]:
        w.writerow({k: ("" if r.get(k) is None else r[k]) for k in ISO_COLUMNS})
    return buf.getvalue().encode()

