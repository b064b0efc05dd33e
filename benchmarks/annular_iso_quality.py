"""Iso-quality of the log-polar maps (issue 12): frame and fovea PSNR (and FLIP if installed) against
the full-resolution frame, per method and ray budget, and the rays each method needs to reach given
PSNRs. Prints a Markdown table; --json writes every row.

    PYTHONPATH=src python benchmarks/annular_iso_quality.py --width 1032 --height 1104 \\
        --scenes ../shared/scenes/modern_living_room_wig42,../shared/scenes/grey_white_room_wig42

Methods: KFR (classic map, no inset, display-aspect buffer), annular (display aspect), annular +
shaped (isotropic), and the shaped annulus with each filter; `--baseline SRC` also runs another
checkout's default (e.g. the code before the annular map) at its own ratios, in a subprocess.
`fovray sweep --methods kfr,classic,annular,shaped,... --metrics psnr,jod` measures the same methods
within one checkout with FovVideoVDP too, and writes their iso-quality table (iso.csv, iso.json).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys

import numpy as np

METHODS = {
    "KFR": dict(inset=False, shape="display"),
    "annular": dict(shape="display"),
    "annular+shaped": dict(),
    "shaped+catmull-rom": dict(filter="catmull-rom"),
    "shaped+gaussian": dict(filter="gaussian"),
}


def gazes(scene):
    out = [("centre", {})]
    if scene.gaze_targets:
        t = scene.gaze_targets[0]
        out.append((t.name, {"fixate": t.position}))
    return out


def measure(ref_img, img, gaze_px, width, height, vfov):
    from fovray import metrics
    from fovray.color import srgb_to_linear

    fh = math.degrees(2 * math.atan(width / height * math.tan(math.radians(vfov) / 2)))
    ref, test = srgb_to_linear(ref_img), srgb_to_linear(img)
    fovea = np.concatenate([metrics.fovea_mask((height, width), g, (fh, vfov)) for g in gaze_px], axis=1)
    row = {"psnr": metrics.psnr(ref, test), "psnr_fovea": metrics.psnr(ref, test, fovea)}
    try:
        row["flip"] = metrics.flip(ref[:, :width], test[:, :width], metrics.pixels_per_degree(width, fh))
    except Exception:  # flip-evaluator not installed: FovrayError; report without it
        row["flip"] = None
    return row


def run(args, baseline: bool):
    from fovray.render import Foveation, Renderer
    from fovray.scene import load_scene

    rows = []
    for path in args.scenes.split(","):
        scene = load_scene(path)
        r = Renderer(scene, preset="quest3", width=args.width, height=args.height, device="cpu", notice=None,
                     foveation=Foveation(enabled=False))
        for gname, gaze in gazes(scene):
            ref = r.render(**gaze).image.copy()
            settings = ([("today", r_, Foveation(ratio=r_)) for r_ in args.baseline_ratios] if baseline else
                        [(m, b, Foveation(ratio=b, **METHODS[m])) for m in args.methods for b in args.budgets])
            for method, budget, fov in settings:
                with r.settings(foveation=fov):
                    f = r.render(**gaze)
                    row = {"scene": scene.name, "gaze": gname, "method": method, "budget": budget,
                           "rays": f.rays["primary"], "ray_ratio": f.rays["primary"] / (2 * args.width * args.height),
                           "buffer": [r.plan.cols, r.plan.rows], "alpha": r.plan.alpha}
                    row.update(measure(ref, f.image, f.gaze_px, args.width, args.height, r.vfov_deg))
                    rows.append(row)
                    print(json.dumps(row), file=sys.stderr, flush=True)
    return rows


def rays_to_reach(points, target):
    """Interpolated in log(rays) between the two budgets that bracket the target PSNR; None if none do."""
    pts = sorted(points)
    for (r0, p0), (r1, p1) in zip(pts, pts[1:]):
        if p0 < target <= p1:
            t = (target - p0) / (p1 - p0)
            return math.exp(math.log(r0) + t * (math.log(r1) - math.log(r0)))
    return pts[0][0] if pts and pts[0][1] >= target else None


def table(rows, targets):
    out = ["| scene | gaze | method | rays / display | buffer | alpha | frame PSNR | fovea PSNR | FLIP |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for x in rows:
        flip = f"{x['flip']:.4f}" if x.get("flip") is not None else "-"
        out.append(f"| {x['scene']} | {x['gaze']} | {x['method']} | {x['ray_ratio']:.3f} | {x['buffer'][0]}x{x['buffer'][1]} "
                   f"| {x['alpha']:g} | {x['psnr']:.2f} | {x['psnr_fovea']:.2f} | {flip} |")
    out += ["", "| scene | gaze | method | " + " | ".join(f"rays / display for {t:g} dB" for t in targets) + " |",
            "| --- | --- | --- | " + " | ".join("---" for _ in targets) + " |"]
    keys = sorted({(x["scene"], x["gaze"], x["method"]) for x in rows}, key=lambda k: (k[0], k[1], k[2]))
    for k in keys:
        pts = [(x["ray_ratio"], x["psnr"]) for x in rows if (x["scene"], x["gaze"], x["method"]) == k]
        cells = [rays_to_reach(pts, t) for t in targets]
        out.append(f"| {k[0]} | {k[1]} | {k[2]} | " + " | ".join("-" if c is None else f"{c:.3f}" for c in cells) + " |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=1032)
    ap.add_argument("--height", type=int, default=1104)
    ap.add_argument("--scenes", default="../shared/scenes/modern_living_room_wig42,../shared/scenes/grey_white_room_wig42")
    ap.add_argument("--budgets", default="0.08,0.12,0.18,0.25,0.35")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated, of " + ", ".join(METHODS))
    ap.add_argument("--baseline", help="src folder of another checkout: its default Foveation(ratio=) as 'today'")
    ap.add_argument("--baseline-ratios", default="0.1,0.18,0.25,0.35,0.5")
    ap.add_argument("--targets", default="30,32,34")
    ap.add_argument("--json", help="write every row here")
    ap.add_argument("--from-json", help="print the tables of an earlier --json run instead of rendering")
    ap.add_argument("--only-baseline", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    args.budgets = [float(b) for b in args.budgets.split(",")]
    args.methods = args.methods.split(",")
    for m in args.methods:
        if m not in METHODS:
            ap.error(f"method {m!r} is unknown: allowed {', '.join(METHODS)}")
    args.baseline_ratios = [float(b) for b in args.baseline_ratios.split(",")]
    if args.only_baseline:  # the subprocess: the other checkout's code, its rows as JSON on stdout
        print(json.dumps(run(args, baseline=True)))
        return 0
    targets = [float(t) for t in args.targets.split(",")]
    if args.from_json:
        with open(args.from_json) as fh:
            print(table(json.load(fh), targets))
        return 0
    rows = []
    if args.baseline:
        cmd = [sys.executable, __file__, "--only-baseline", "--width", str(args.width), "--height", str(args.height),
               "--scenes", args.scenes, "--baseline-ratios", ",".join(map(str, args.baseline_ratios))]
        done = subprocess.run(cmd, env={"PYTHONPATH": args.baseline, "PATH": "/usr/bin:/bin"}, check=True,
                              stdout=subprocess.PIPE, text=True)
        rows += json.loads(done.stdout.strip().splitlines()[-1])
    rows += run(args, baseline=False)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    print(table(rows, targets))
    return 0


if __name__ == "__main__":
    sys.exit(main())
