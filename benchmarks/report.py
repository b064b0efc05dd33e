"""Markdown tables for BENCHMARKS.md from a gpu_batch.py JSON:  python benchmarks/report.py RUN.json"""

import json
import sys

PASSES = {"gbuffer": "G-buffer", "shade": "shade", "gbuffer+shade": "G-buffer + shade (fused)", "fill": "fill",
          "blur": "blur", "inverse": "inverse"}


def table(run: dict, uniform: bool = False, passes: bool = True) -> str:
    head = "| setting | buffer | alpha | inset px | primary + shadow rays | rays / full |"
    shown = [p for p in PASSES if any(p in r["passes_ms"] for r in run["rows"])] if passes else []
    head += "".join(f" {PASSES[p]} |" for p in shown)
    head += " frame ms | speedup | ideal | share of ideal |" + (" same rays, uniform |" if uniform else "")
    lines = [head, "|" + " --- |" * (head.count("|") - 1)]
    for r in run["rows"]:
        rays = r["rays"]
        alpha = "-" if r["alpha"] is None else f"{r['alpha']:g}"
        inset = r.get("inset_px")
        inset = f"{inset[0]:.0f}" if inset and inset[0] > 0 else "-"
        line = (f"| {r['label']} | {r['buffer'][0]} x {r['buffer'][1]} | {alpha} | {inset} | "
                f"{rays['primary'] / 1e6:.2f} M + {rays['shadow'] / 1e6:.2f} M | {r.get('ray_fraction', 1):.3f} |")
        line += "".join(f" {r['passes_ms'][p]:.3f} |" if p in r["passes_ms"] else " - |" for p in shown)
        line += f" {r['frame_ms']:.2f} | {r.get('speedup', 1):.2f}x | {r.get('ideal', 1):.1f} | {r.get('share_of_ideal', 1):.2f} |"
        if uniform:
            u = r.get("uniform_equivalent")
            line += f" {u['frame_ms']:.2f} ms |" if u else " - |"
        lines.append(line)
    return "\n".join(lines)


def main(path: str) -> None:
    d = json.load(open(path))
    print(f"GPU: {d['gpu']}; {d['frames']} timed frames per setting\n")
    for run in d["runs"]:
        h = run["header"]
        print(f"### {h['name']}: {h['scene']}, {h['display']}, vfov {h['vfov_deg']:g} deg, bvh {h['bvh']}, "
              f"tile {h['tile'][0]}x{h['tile'][1]}{', fixate ' + str(h['fixate']) if h.get('fixate') else ''}\n")
        print(table(run, uniform=any("uniform_equivalent" in r for r in run["rows"])) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])
