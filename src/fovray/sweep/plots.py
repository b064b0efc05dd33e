"""The sweep's plots: quality and frame time against the ratio, error against eccentricity, iso-quality.

matplotlib's Agg canvas is used directly (no pyplot): no global backend switch, no display needed.
"""

from __future__ import annotations

import io
import math

import numpy as np


def _series(rows):
    """Foveated rows grouped into lines, one per (method, alpha, blur), each sorted by ratio.
    alpha 'mar' is one line although its fitted alpha changes with the ratio."""
    groups: dict = {}
    for r in rows:
        if r["foveated"]:
            alpha = "mar" if r["alpha_source"] == "mar" else r["alpha"]
            groups.setdefault((r.get("method") or "", alpha, r["blur"]), []).append(r)
    two_blurs = len({blur for _, _, blur in groups}) > 1
    out = []
    order = sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] == "mar",
                                                  kv[0][1] if kv[0][1] != "mar" else 0, -kv[0][2]))
    for (method, alpha, blur), rs in order:
        name = f"alpha {alpha}" if alpha == "mar" else f"alpha {alpha:g}"
        if method:
            name = f"{method}, {name}"
        if two_blurs:
            name += f", blur {blur:g}" if blur > 0 else ", no blur"
        out.append((name, blur, sorted(rs, key=lambda r: r["ratio"])))
    return out, two_blurs


def _figure(w, h):
    # Figure + the Agg canvas directly: no pyplot, so no global backend switch and no display
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> bytes:
    data = io.BytesIO()
    fig.savefig(data, format="png", dpi=110)
    return data.getvalue()


def iso_png(iso: dict, header: dict) -> bytes:
    """Each target's metric against rays per display pixel: a line per series (the mean over the
    scenes at each budget, the scenes themselves thin), the targets dotted."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    metrics = list(dict.fromkeys(t["metric"] for t in iso["targets"]))
    fig = _figure(5.5 * len(metrics), 4.5)
    axes = fig.subplots(1, len(metrics), squeeze=False)[0]
    colours = {s: f"C{i % 10}" for i, s in enumerate(iso["series"])}
    for ax, m in zip(axes, metrics):
        for s in iso["series"]:
            mine = [p for p in iso["points"] if p["series"] == s]
            for p in mine:
                ax.plot(p["rays_per_pixel"], [np.nan if v is None else v for v in p[m]], "-", color=colours[s],
                        lw=0.6, alpha=0.35)
            n = min((len(p["rays_per_pixel"]) for p in mine), default=0)
            if n:  # the mean over the scenes at each budget (same number of budgets everywhere)
                xs = np.mean([p["rays_per_pixel"][:n] for p in mine], axis=0)
                ys = np.mean([[np.nan if v is None else v for v in p[m][:n]] for p in mine], axis=0)
                ax.plot(xs, ys, "-", marker="o", color=colours[s], label=s)
        for t in iso["targets"]:
            if t["metric"] == m:
                ax.axhline(t["value"], color="grey", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 3.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("rays per display pixel (primary rays / 2 W H)")
        ax.set_ylabel({"jod": "FovVideoVDP (JOD)", "psnr": "PSNR, whole frame (dB)",
                       "psnr_fovea": "PSNR, fovea (dB)"}.get(m, m.upper()))
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle(f"Iso-quality over {len(iso['scenes'])} scene(s), 2x{header['display']['per_eye'][0]}x"
                 f"{header['display']['per_eye'][1]}, {header['device']} (thin: each scene; bold: their mean)",
                 fontsize=10)
    return _png(fig)


INF_NOTE = "^ at the top: identical to full resolution there (PSNR inf, e.g. alpha 1), drawn capped"


def quality_points(rows, key) -> tuple[list[tuple[float, float]], list[float]]:
    """(ratio, value) of the finite values, and the ratios whose value is +inf (an image identical
    to the reference where it is measured: PSNR's inf), which a plot draws capped, with a note."""
    pts, identical = [], []
    for r in rows:
        v = r[key]
        if v is None:
            continue
        if math.isfinite(v):
            pts.append((r["ratio"], v))
        elif v > 0:
            identical.append(r["ratio"])
    return pts, identical


def plot_pngs(result: dict) -> list[tuple[str, bytes]]:
    """(file name, PNG bytes) of: quality vs ratio, time vs ratio, error vs eccentricity."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    h, rows = result["header"], result["settings"]
    series, two_blurs = _series(rows)
    full = rows[0]
    title = (f"{h['scene']['name']}, 2x{h['display']['per_eye'][0]}x{h['display']['per_eye'][1]}, "
             f"{h['fov_deg']['horizontal']:.0f}x{h['fov_deg']['vertical']:.0f} deg, {h['device']}")
    pngs = []

    figure, png = _figure, _png
    def style(blur):
        return "-" if (blur > 0 or not two_blurs) else "--"

    ratios = sorted({r["ratio"] for r in rows if r["foveated"]})

    def ratio_axis(ax, upto_full=False):
        """Log ratio axis ticked at the swept ratios, in plain numbers."""
        ax.set_xscale("log")
        ticks = ratios + ([1.0] if upto_full and 1.0 not in ratios else [])
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.minorticks_off()
        ax.set_xlabel("ratio (ray budget: primary rays / the full frame's)")

    # quality vs ratio
    fig = figure(10, 7.5)
    axes = fig.subplots(2, 2)
    panels = [("psnr_fovea", f"PSNR within {h['fovea_deg']:g} deg of the gaze (dB)", None),
              ("psnr", "PSNR, whole frame (dB)", None),
              ("flip", "FLIP (0 = identical)", "flip"),
              ("jod", "FovVideoVDP (JOD, 10 = identical)", "jod")]
    for ax, (key, label, needs) in zip(axes.ravel(), panels):
        ax.set_title(label, fontsize=10)
        if needs and needs not in h["metrics"]:  # an empty panel: no axes to misread
            ax.set_xticks([])
            ax.set_yticks([])
            ax.text(0.5, 0.5, f"not measured: {needs} package missing", ha="center", va="center",
                    transform=ax.transAxes, color="grey")
            continue
        ratio_axis(ax)
        capped, finite = [], False
        for name, blur, rs in series:
            pts, identical = quality_points(rs, key)
            if pts:
                finite = True
                x, y = zip(*pts)
                line = ax.plot(x, y, style(blur), marker="o", label=name)[0]
            else:
                line = ax.plot([], [], style(blur), marker="o", label=name)[0]
            capped += [(x, line.get_color()) for x in identical]
        if capped:  # an image identical to the reference has an infinite PSNR: shown at the top, said so
            top = ax.get_ylim()[1] if finite else 60.0
            ax.plot([x for x, _ in capped], [top] * len(capped), ls="none", marker="^", ms=9, clip_on=False,
                    markeredgecolor="k", color=capped[0][1])
            ax.text(0.02, 0.02, INF_NOTE, transform=ax.transAxes, fontsize=7, color="dimgrey", va="bottom")
        if key == "jod":
            ax.axhline(10.0, color="grey", lw=0.8, ls=":")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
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
    # labels at 1, 2, 5 x 10^k: every decade the times span is labelled, above 100 ms too
    ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())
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
