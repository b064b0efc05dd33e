"""Markdown tables for BENCHMARKS.md from what benchmarks/gpu_session.py brings back.

    python benchmarks/report.py DIR > DIR/report.md

DIR holds any of gpu_batch_defaults.json, gpu_batch_variants.json, gpu_peers.json,
scaling_display.json, scaling_triangles.json, gpu_probe.json and ncu_<tag>_{details,raw}.csv
(or .csv.gz: docs/runs/ keeps large profiler pages gzipped).
"""

from __future__ import annotations

import csv
import gzip
import json
import sys
from pathlib import Path

PASSES = {"gbuffer": "G-buffer", "shade": "shade", "gbuffer+shade": "G-buffer + shade", "fill": "fill",
          "blur": "blur", "inverse": "inverse", "taa": "TAA", "resolve+taa": "resolve + TAA"}


def _rays(x):
    p, s = x["rays"].get("primary"), x["rays"].get("shadow")
    return "-" if p is None else f"{p / 1e6:.2f} M + {s / 1e6:.2f} M"


def run_table(run: dict) -> str:
    rows = run["rows"]
    shown = [p for p in PASSES if any(p in x["passes_ms"] for x in rows)]
    uniform = any("uniform_equivalent" in x for x in rows)
    head = ("| setting | buffer | alpha | inset px | primary + shadow rays | rays / full |"
            + "".join(f" {PASSES[p]} |" for p in shown)
            + " frame ms (events) | wall | latency | speedup | share of ideal |" + (" same rays, uniform |" if uniform else ""))
    out = [head, "|" + " --- |" * (head.count("|") - 1)]
    for x in rows:
        alpha = "-" if x["alpha"] is None else f"{x['alpha']:.3g}"
        inset = x.get("inset_px")
        inset = f"{inset[0]:.0f}" if inset and inset[0] > 0 else "-"
        rf = x.get("ray_fraction")
        ln = (f"| {x['label']} | {x['buffer'][0]} x {x['buffer'][1]} | {alpha} | {inset} | {_rays(x)} | "
              f"{'-' if rf is None else f'{rf:.3f}'} |")
        ln += "".join(f" {x['passes_ms'][p]:.3f} |" if p in x["passes_ms"] else " - |" for p in shown)
        ln += (f" **{x['frame_ms']:.3f}** | {x['frame_wall_ms']:.3f} | {x['latency_ms']:.3f} | "
               f"{x.get('speedup', 1):.2f}x | {x.get('share_of_ideal', 1):.2f} |")
        if uniform:
            u = x.get("uniform_equivalent")
            ln += f" {u['frame_ms']:.3f} ms |" if u else " - |"
        out.append(ln)
    return "\n".join(out)


def batch(d: dict) -> str:
    parts = [f"GPU: {d['gpu']}; {d['frames']} timed frames per setting after {d.get('warmup', 5)} warm-up\n"]
    for run in d["runs"]:
        h = run["header"]
        opts = ", ".join(f"{k}={v}" for k, v in h.get("options", {}).items()) or "defaults"
        parts.append(f"#### {h['name']}: {h['scene']} ({h['triangles']:,} triangles), {h['display']}, "
                     f"{h['vfov_deg']:g} deg, {opts}\n\n{run_table(run)}\n")
    if "best_variant" in d:
        parts.append(f"best variant: {d['best_variant']}; sums of frame ms: {d.get('variant_sums_ms')}\n")
    if "checks" in d:
        parts.append(f"checks: {d['checks']}\n")
    return "\n".join(parts)


def variants(d: dict) -> str:
    out = ["| variant | full | ratio 0.25 | ratio 0.1 | sum |", "| --- | --- | --- | --- | --- |"]
    for run in d["runs"]:
        h = run["header"]
        if "bvh" in h["name"] or not h["name"].startswith("quest3_room_"):
            continue
        ms = {x["label"]: x["frame_ms"] for x in run["rows"]}
        out.append(f"| {h['name'].replace('quest3_room_', '')} | {ms.get('full', 0):.3f} | {ms.get('ratio 0.25', 0):.3f} | "
                   f"{ms.get('ratio 0.1', 0):.3f} | {sum(ms.values()):.3f} |")
    return "\n".join(out)


def peers(d: dict) -> str:
    f = d["fovray_full"]
    p = f["passes_ms"]
    out = [f"{d['scene']} ({d['triangles']:,} triangles), {d['display']}, {d['vfov_deg']:g} deg, GPU {d['gpu']}\n",
           "| tracer | device | primary ms | primary kernel ms | shadow ms | shadow kernel ms | primary rays | shadow rays | "
           "primary Mrays/s | agreement | depth rel. err. max / median |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
           f"| fovray full frame (G-buffer pass / shade pass) | {d.get('device', 'cpu')} | {p.get('gbuffer', 0):.3f} | - | {p.get('shade', 0):.3f} | - | "
           f"{f['rays']['primary']:,} | {f['rays']['shadow']:,} | {f['rays']['primary'] / p.get('gbuffer', 1) / 1e3:.1f} | - | - |"]
    for r in d["peers"]:
        k = (lambda v: "-" if v is None else f"{v:.3f}")
        err = "-" if r["depth_rel_err_max"] is None else f"{r['depth_rel_err_max']:.1e} / {r['depth_rel_err_median']:.1e}"
        out.append(f"| {r['package']} | {r['device']} | {r['primary_ms']:.3f} | {k(r['primary_kernel_ms'])} | "
                   f"{r['shadow_ms']:.3f} | {k(r['shadow_kernel_ms'])} | {r['rays']['primary']:,} | {r['rays']['shadow']:,} | "
                   f"{r['rays']['primary'] / r['primary_ms'] / 1e3:.1f} | {100 * r['agreement']:.4f} % | {err} |")
    for k in ("skipped", "failed"):
        if d.get(k):
            out.append(f"\n{k}: {d[k]}")
    return "\n".join(out)


NCU_KEYS = ("Duration", "Registers Per Thread", "Theoretical Occupancy", "Achieved Occupancy", "Achieved Active Warps Per SM",
            "Compute (SM) Throughput", "Memory Throughput", "L1/TEX Hit Rate", "L2 Hit Rate", "DRAM Throughput",
            "Warp Cycles Per Issued Instruction", "Issue Slots Busy", "No Eligible", "Avg. Active Threads Per Warp",
            "Avg. Not Predicated Off Threads Per Warp", "Local Memory Spilling Requests", "Block Limit Registers")


def _lines(path: Path) -> list[str]:
    """A profiler page's lines, gzipped or not, without Nsight's "==" banner lines."""
    with (gzip.open(path, "rt") if path.suffix == ".gz" else open(path)) as f:
        return [ln for ln in f if not ln.startswith("==")]


def _page(dirpath: Path, tag: str, page: str) -> Path | None:
    for name in (f"ncu_{tag}_{page}.csv", f"ncu_{tag}_{page}.csv.gz"):
        if (dirpath / name).exists():
            return dirpath / name
    return None


def ncu(dirpath: Path) -> str:
    out = []
    tags = sorted({p.name[4:p.name.index("_details.csv")] for p in dirpath.glob("ncu_*_details.csv*")})
    for tag in tags:
        rows = [r for r in csv.DictReader(_lines(_page(dirpath, tag, "details")))]
        kernels = list(dict.fromkeys(r["Kernel Name"] for r in rows))
        out.append(f"#### ncu {tag}\n")
        out.append("| metric | " + " | ".join(k.split("_")[0] + "_" + k.split("_")[1] if "_" in k else k for k in kernels) + " |")
        out.append("| --- |" + " --- |" * len(kernels))
        for key in NCU_KEYS:
            vals = []
            for k in kernels:
                m = [r for r in rows if r["Kernel Name"] == k and r["Metric Name"] == key]
                vals.append(f"{m[0]['Metric Value']} {m[0]['Metric Unit']}".strip() if m else "-")
            if any(v != "-" for v in vals):
                out.append(f"| {key} | " + " | ".join(vals) + " |")
        raw = _page(dirpath, tag, "raw")
        if raw is not None:
            lines = _lines(raw)
            rr = list(csv.reader(lines))
            if len(rr) >= 3:
                names = rr[0]
                for row in rr[2:]:
                    kname = row[names.index("Kernel Name")] if "Kernel Name" in names else "?"
                    stalls = []
                    for n, v in zip(names, row):
                        if "issue_stalled" in n and n.endswith("_per_warp_active.pct"):
                            try:
                                stalls.append((float(v.replace(",", "")), n))
                            except ValueError:
                                pass
                    stalls.sort(reverse=True)
                    if stalls:
                        top = ", ".join(f"{n.split('issue_stalled_')[1].split('_per_warp')[0]} {v:.1f} %" for v, n in stalls[:6])
                        out.append(f"\n{kname.split('_cuda')[0]}: warp stalls (share of active warp cycles): {top}")
        out.append("")
    return "\n".join(out)


def scaling(d: dict) -> str:
    out = [f"GPU: {d['gpu']}\n", "| run | scene | triangles | display (both eyes) | vfov | full ms | ratio 0.25 ms | speedup | ratio 0.1 ms | speedup |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for run in d["runs"]:
        h = run["header"]
        ms = {x["label"]: x for x in run["rows"]}
        c = (lambda lab: (f"{ms[lab]['frame_ms']:.3f} | {ms[lab]['speedup']:.2f}x" if lab in ms else "- | -"))
        out.append(f"| {h['name']} | {h['scene']} | {h['triangles']:,} | {h['display'][0]} x {h['display'][1]} | {h['vfov_deg']:g} | "
                   f"{ms['full']['frame_ms']:.3f} | {c('ratio 0.25')} | {c('ratio 0.1')} |")
    return "\n".join(out)


def main(dirpath: Path) -> None:
    for name, fn in (("gpu_batch_defaults.json", batch), ("gpu_batch_variants.json", None), ("gpu_peers.json", peers),
                     ("scaling_display.json", scaling), ("scaling_triangles.json", scaling)):
        p = dirpath / name
        if p.exists():
            d = json.load(open(p))
            print(f"### {name}\n")
            if name == "gpu_batch_variants.json":
                print(variants(d) + "\n")
                print(batch(d))
            else:
                print(fn(d) + "\n")
    print(ncu(dirpath))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
