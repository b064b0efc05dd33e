"""The motion sweep's files: motion_sweep.csv, motion_sweep.json and three plots, written as a set.

The set is written into a fresh hidden folder beside the output folder and swapped in by renames,
so a reader sees the old set or the new one, never a mix, and an error leaves the old set alone.
The output folder holds only these files: one holding anything else is refused, not replaced.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import secrets
import shutil
from pathlib import Path

from ..errors import FovrayError
from ..outputs import TEMP_STEM, write_atomic
from .clip_metrics import BAND_EDGES, BAND_NAMES
from .motion_sweep import CSV_COLUMNS

PLOTS = ("motion_jod_vs_ratio.png", "motion_temporal_vs_ratio.png", "motion_temporal_vs_eccentricity.png")
OUTPUT_NAMES = ("motion_sweep.csv", "motion_sweep.json", *PLOTS)


def check_motion_out(out_dir, protect=()) -> Path:
    """The output folder after checking it can take the set (call before rendering to fail fast)."""
    d = Path(out_dir)
    if d.exists() and not d.is_dir():
        raise FovrayError(f"motion output {str(d)!r} is a file: allowed a folder (new, or holding only "
                          f"{', '.join(OUTPUT_NAMES)})")
    if d.is_dir():
        other = sorted(p.name for p in d.iterdir() if p.name not in OUTPUT_NAMES)
        if other:
            raise FovrayError(f"motion output folder {str(d)!r} holds {other[0]!r}, which the sweep would replace: "
                              f"allowed a new folder or one holding only {', '.join(OUTPUT_NAMES)}")
    if not d.absolute().parent.is_dir():
        raise FovrayError(f"motion output folder {str(d)!r} is not usable: its parent folder does not exist")
    protected = {Path(p).resolve() for p in protect if p}
    for name in OUTPUT_NAMES:
        if (d / name).resolve() in protected:
            raise FovrayError(f"output {str(d / name)!r} would overwrite an input file: choose another folder")
    return d


def _finite(o):
    """JSON has no inf/NaN: infinities become the strings 'inf'/'-inf', NaN None."""
    if isinstance(o, float):
        if math.isnan(o):
            return None
        return o if math.isfinite(o) else ("inf" if o > 0 else "-inf")
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    return o


def csv_text(result: dict) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in result["rows"]:
        w.writerow({k: ("" if r.get(k) is None else r[k]) for k in CSV_COLUMNS})
    return buf.getvalue()


def write_motion_sweep(result: dict, out_dir, protect=(), plots: bool = True) -> list[Path]:
    """Write the set into `out_dir` (replacing an earlier set there); returns the paths written.
    Plots need matplotlib; without it (or with plots=False) only the CSV and JSON are written."""
    d = check_motion_out(out_dir, protect)
    files = [("motion_sweep.csv", csv_text(result).encode()),
             ("motion_sweep.json", json.dumps(_finite(result), indent=1, allow_nan=False).encode())]
    if plots:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            plots = False
    if plots:
        files += plot_pngs(result)
    parent = d.absolute().parent
    stem = d.name[:TEMP_STEM]
    tmp = parent / f".{stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    old = parent / f".{stem}.{os.getpid()}.{secrets.token_hex(4)}.old"
    try:
        tmp.mkdir()
        for name, data in files:
            write_atomic(tmp / name, data)
        if d.exists():
            os.rename(d, old)
        os.rename(tmp, d)
    except OSError as exc:
        if old.exists() and not d.exists():
            os.rename(old, d)
        raise FovrayError(f"motion output folder {str(d)!r} could not be written: {exc.strerror or exc}") from None
    finally:
        for p in (tmp, old):
            if p.exists():
                shutil.rmtree(p)
    return [d / name for name, _ in files]


# ---- plots (matplotlib's Agg canvas through Figure: no display, no global state) ----------------


def _png(fig) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def _by_taa(rows, key):
    """{taa: ([ratio], [value])} over the foveated rows, and {taa: value} of the full-resolution rows."""
    lines, full = {False: ([], []), True: ([], [])}, {}
    for r in rows:
        v = r.get(key)
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            continue
        if r["ratio"] is None:
            full[r["taa"]] = v
        else:
            lines[r["taa"]][0].append(r["ratio"])
            lines[r["taa"]][1].append(v)
    return lines, full


def _against_ratio(result, key, ylabel, title) -> bytes:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.6, 3.8))
    ax = fig.add_subplot()
    lines, full = _by_taa(result["rows"], key)
    for taa, colour in ((False, "tab:red"), (True, "tab:blue")):
        xs, ys = lines[taa]
        order = sorted(range(len(xs)), key=xs.__getitem__)
        label = "TAA on" if taa else "TAA off"
        ax.plot([xs[i] for i in order], [ys[i] for i in order], "o-", color=colour, label=f"foveated, {label}")
        if taa in full:
            ax.axhline(full[taa], color=colour, ls="--", lw=1, label=f"full resolution 1 spp, {label}")
    ax.set_xscale("log")
    ticks = sorted(set(lines[False][0]) | set(lines[True][0]))
    if ticks:
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.minorticks_off()
    ax.set_xlabel("ratio (ray budget: primary rays / the full frame's)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _png(fig)


def plot_pngs(result: dict) -> list[tuple[str, bytes]]:
    from matplotlib.figure import Figure

    h, g = result["header"], result["ground_truth"]
    sub = f"{h.get('scene', '')} {h.get('path', '')}, {h['frames']} frames at {h['fps']:g} fps, vs {g['spp']} spp"
    out = []
    if h.get("jod_skipped"):
        fig = Figure(figsize=(5.6, 3.8))
        fig.text(0.5, 0.5, f"JOD skipped: {h['jod_skipped']}", ha="center", va="center", wrap=True, fontsize=8)
        out.append((PLOTS[0], _png(fig)))
    else:
        out.append((PLOTS[0], _against_ratio(result, "jod", "FovVideoVDP (JOD)", f"video quality\n{sub}")))
    out.append((PLOTS[1], _against_ratio(result, "temporal_beyond_10", "temporal error beyond 10 deg (sRGB levels)",
                                         f"flicker the ground truth lacks\n{sub}")))
    fig = Figure(figsize=(6.4, 4.0))
    ax = fig.add_subplot()
    mids = [(a + (b if math.isfinite(b) else a + 10)) / 2 for a, b in zip(BAND_EDGES, BAND_EDGES[1:])]
    for r in result["rows"]:
        ys = [r.get(f"temporal_{b}") for b in BAND_NAMES]
        pts = [(x, y) for x, y in zip(mids, ys) if y is not None]
        if pts:
            ax.plot(*zip(*pts), "o-" if r["taa"] else "s--", label=r["setting"], lw=1.2)
    ax.set_xticks(mids, ["0-5", "5-10", "10-20", "20-40", "40+"])
    ax.set_xlabel("eccentricity band (deg)")
    ax.set_ylabel("temporal error (sRGB levels)")
    ax.set_title(f"temporal error by eccentricity\n{sub}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    out.append((PLOTS[2], _png(fig)))
    return out
