"""Issue 31's table: added flicker per band for the periphery's clips, display-space TAA against
the log-polar buffer's accumulation (render/accumulate.py).

    PYTHONPATH=src python benchmarks/periphery_flicker.py OUT.json SCENE_DIR[:TARGET] ...
        [--width W] [--frames 24] [--path pan] [--ratio 0.25] [--gt-spp 16] [--device cuda]
        [--saccades SEED] [--variant KEY=VALUE[,KEY=VALUE]] ... [--no-base] [--jod]

Per scene (a scene folder, optionally with the gaze target to fixate; else the lens centres):
the ground truth (full resolution, gt-spp stratified samples) of the `--path` clip at Quest 3's
field of view, then ratio R without TAA, ratio R + display TAA alone (TaaSettings(accumulate=
False): today's TAA), ratio R + the buffer's accumulation with the grid's jitter over the whole
texel (TaaSettings(buffer_jitter_px=0): before its bound), the accumulation (the default), and
full + TAA. Per clip: added flicker and temporal error per eccentricity band, static error
beyond 10 deg, fovea PSNR (as `fovray sweep --motion`; FovVideoVDP's JOD of the left eye with
--jod) and the accumulation pass's mean ms. Rows go to OUT.json as they come; the table is
printed as markdown. Each --variant adds an accumulation clip with those TaaSettings fields
(e.g. `buffer_jitter_px=2`; `acc.NAME=VALUE`: an AccumulationSettings field, e.g.
`acc.cell_clip=silhouettes`; `edge.samples=K`: Renderer(edge_samples=K), the periphery's edge
texels supersampled, with the edge texels' share and the primary rays in the row (`edge.samples=4-9`:
a range, K growing with the texel's size, `edge.pitch=X` its display pixels a sample); `edge.read=mean`:
the inverse pass reads their mean at the texel's centre (else each sample at its own position:
render/edge_read.py), `edge.sigma=X` its Gaussian in texels, `edge.over=1` the samples' detail
over the (accumulated) texel (0, the default: in its place); `edge.contrast=X`,
`edge.plane=X`: its edge test's thresholds, -1 flags every texel; `taa=off`: the clip without TAA); --no-base runs the variants alone.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

import numpy as np

from fovray.motion import FixedGaze, Fixation, load_path, saccade_trace
from fovray.render import Renderer, init_warp
from fovray.render.accumulate import AccumulationSettings
from fovray.render import edge_read, edge_read_np, edge_samples
from fovray.render.edge_samples import edge_share
from fovray.render.taa import TaaSettings
from fovray.scene import load_scene
from fovray.motion import render_clip
from fovray.outputs import json_bytes, write_atomic
from fovray.temporal import ClipErrors, frame_eccentricity, video_jod

EDGE_DEFAULTS = (edge_samples.EDGE_CONTRAST, edge_samples.EDGE_PLANE_TOL)
READ_DEFAULTS = (edge_read.EDGE_READ_SIGMA, edge_read.EDGE_READ_OVER_BUFFER, edge_read_np.EDGE_SAMPLE_PITCH)
BANDS = ("0_5", "5_10", "10_20", "20_40", "40_plus")


def clips(ratio: float, variants=(), base: bool = True):
    """(label, ratio or None for full, taa, TaaSettings)."""
    out = [(f"ratio {ratio:g}, no TAA", ratio, False, TaaSettings()),
           (f"ratio {ratio:g} + old TAA", ratio, True, TaaSettings(accumulate=False)),
           (f"ratio {ratio:g} + accumulation, whole-texel jitter", ratio, True, TaaSettings(buffer_jitter_px=0.0)),
           (f"ratio {ratio:g} + accumulation", ratio, True, TaaSettings()), ("full + TAA", None, True, TaaSettings())]
    out = out if base else []
    for v in variants:
        items = [item.partition("=") for item in v.split(",")]
        edge = next((x for k, _, x in items if k == "edge.samples"), "0")  # K, or KMIN-KMAX: a range
        edge = tuple(map(int, edge.split("-"))) if "-" in edge else int(edge)
        read = next((x for k, _, x in items if k == "edge.read"), "samples")
        taa_on = next((x for k, _, x in items if k == "taa"), "on") != "off"
        thresholds = {k[5:]: float(x) for k, _, x in items if k in ("edge.contrast", "edge.plane", "edge.sigma",
                                                                     "edge.over", "edge.pitch")}
        items = [(k, x) for k, _, x in items if not (k.startswith("edge.") or k == "taa")]
        kw = {k: (x if k.startswith("acc.") and k[4:] in STRINGS else float(x)) for k, x in items}
        acc = {k[4:]: (bool(x) if k[4:] in BOOLEANS else x) for k, x in kw.items() if k.startswith("acc.")}
        taa = TaaSettings(**{k: x for k, x in kw.items() if not k.startswith("acc.")})
        what = "accumulation" if taa_on else "no TAA"
        out.append((f"ratio {ratio:g} + {what}, {v}", ratio, taa_on,
                    (taa, AccumulationSettings(**acc), (edge, thresholds, read))))
    return out


BOOLEANS = ("resample", "sharp_history")
STRINGS = ("cell_clip",)


def run_scene(spec: str, a, write) -> None:
    folder, _, target = spec.partition(":")
    scene = load_scene(folder)
    r = Renderer(scene, preset="quest3", width=a.width, device=a.device, notice=None)
    path = load_path(a.path, r.head, scene.diagonal)
    times = np.arange(a.frames) / 90.0
    if a.saccades is not None:  # the saccade trace: the grid jumps with the gaze
        gaze = saccade_trace(a.saccades, a.frames / 90.0 + 0.1, vfov_deg=r.vfov_deg, width=r.width, height=r.height)
    else:
        gaze = Fixation.on_target(scene, target) if target else FixedGaze(None)
    valid = None if r.hidden_mask is None else ~r.hidden_mask
    base = r.foveation
    full = dataclasses.replace(base, enabled=False)
    truth, zones, zoner, fix = [], [], ClipErrors(5.0), []

    def keep_truth(i, frame, image, ms):
        truth.append(np.array(image, copy=True))
        fix.append(np.asarray(frame.gaze_px, dtype=np.float64))
        zones.append(zoner.zones(frame_eccentricity(frame.eyes, frame.gaze_px), valid))

    t0 = time.monotonic()
    render_clip(r, path, gaze, times, {"foveation": full, "taa": False, "spp": a.gt_spp}, keep_truth)
    gt_s = time.monotonic() - t0
    hfov = r.eyes_for(path.at(0.0))[0].hfov_deg
    for label, ratio, taa, settings in clips(a.ratio, a.variant, not a.no_base):
        # bound when the block below configures (the plan reads taa_settings, the TAA pass its state)
        settings, acc, (edge, thresholds, read) = (settings if isinstance(settings, tuple)
                                                   else (settings, AccumulationSettings(), (0, {}, "samples")))
        r.taa_settings = r.temporal.settings = settings
        r.accumulation = acc
        # a probe of the edge test's thresholds: the pass reads the module's constants when it binds
        edge_samples.EDGE_CONTRAST = thresholds.get("contrast", EDGE_DEFAULTS[0])
        edge_samples.EDGE_PLANE_TOL = thresholds.get("plane", EDGE_DEFAULTS[1])
        edge_read.EDGE_READ_SIGMA = thresholds.get("sigma", READ_DEFAULTS[0])
        edge_read.EDGE_READ_OVER_BUFFER = bool(thresholds.get("over", READ_DEFAULTS[1]))
        edge_read_np.EDGE_SAMPLE_PITCH = thresholds.get("pitch", READ_DEFAULTS[2])
        r.set_edge_samples(edge, read)
        shares = []
        fov = full if ratio is None else dataclasses.replace(base, enabled=True, ratio=ratio)
        e, ms, images, rays = ClipErrors(5.0), [], [], []

        def measure(i, frame, image, t_ms):
            e.add(image, truth[i], zones[i])
            ms.append(frame.timings_ms.get("accumulate", 0.0))
            if edge:  # the share of the periphery's texels that traced the extra rays
                shares.append(edge_share(r.read_buffer("edge_rays").numpy(), r.read_buffer("material").numpy(),
                                         [lay.inset_c0 for lay in frame.layouts], r.plan.cols))
                rays.append(frame.rays["primary"])
            if a.jod:
                images.append(np.array(image[:, :r.width], copy=True))  # the left eye

        # a no-TAA clip first, so that the TAA clip's block reconfigures with its settings
        with r.settings(taa=not taa):
            render_clip(r, path, gaze, times, {"foveation": fov, "taa": taa, "spp": 1}, measure)
        r.set_edge_samples(0, "samples")
        q = e.result()
        jod = None
        if a.jod:
            jod = video_jod(np.stack([t[:, :r.width] for t in truth]), np.stack(images), np.stack(fix)[:, 0], 90.0,
                            hfov, device="cpu")
        write({"scene": os.path.basename(folder.rstrip("/")), "clip": label, "width": r.plan.width,
               "height": r.plan.height, "frames": a.frames, "device": str(r.device), "gt_seconds": gt_s,
               **{f"added_flicker_{b}": q["added_flicker"][b] for b in BANDS},
               **{f"temporal_{b}": q["temporal"][b] for b in BANDS},
               "static_beyond_10": q["static"]["beyond_10"], "fovea_psnr": q["fovea_psnr"],
               "accumulate_ms": float(np.mean(ms[1:])) if len(ms) > 1 else 0.0, "jod_left": jod,
               "edge_samples": list(edge) if isinstance(edge, tuple) else edge, "edge_read": read if edge else None,
               "edge_pitch": edge_read_np.EDGE_SAMPLE_PITCH if isinstance(edge, tuple) else None,
               "edge_share": float(np.mean(shares)) if shares else None,
               "primary_rays": float(np.mean(rays)) if rays else None})


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out")
    p.add_argument("scenes", nargs="+")
    p.add_argument("--width", type=int)
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--path", default="pan")
    p.add_argument("--ratio", type=float, default=0.25)
    p.add_argument("--gt-spp", type=int, default=16)
    p.add_argument("--device", default="auto")
    p.add_argument("--saccades", type=int, metavar="SEED", help="gaze from a synthetic saccade trace (else the target)")
    p.add_argument("--variant", action="append", default=[], metavar="KEY=VALUE[,KEY=VALUE]",
                   help="an accumulation clip with these TaaSettings fields (repeatable)")
    p.add_argument("--no-base", action="store_true", help="the variants' clips alone")
    p.add_argument("--jod", action="store_true", help="FovVideoVDP JOD of the left eye's clip (pyfvvdp, on the CPU)")
    a = p.parse_args()
    init_warp(silence_native=True)
    doc = {"rows": []}
    print("| scene | clip | flicker 20-40 | flicker 40+ | temporal 20-40 | temporal 40+ | static >10 | "
          "fovea dB | accumulate ms | JOD left | edge share |")
    print("|---|---|---|---|---|---|---|---|---|---|---|", flush=True)

    def write(row: dict) -> None:
        doc["rows"].append(row)
        write_atomic(Path(a.out), json_bytes(doc))

        def f(k):
            v = row[k]
            return "-" if v is None else f"{v:.3f}"
        print(f"| {row['scene']} | {row['clip']} | {f('added_flicker_20_40')} | {f('added_flicker_40_plus')} | "
              f"{f('temporal_20_40')} | {f('temporal_40_plus')} | {f('static_beyond_10')} | {f('fovea_psnr')} | "
              f"{row['accumulate_ms']:.2f} | {f('jod_left')} | {f('edge_share')} |", flush=True)

    for spec in a.scenes:
        run_scene(spec, a, write)


if __name__ == "__main__":
    main()
