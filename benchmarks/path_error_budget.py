"""Where a path-traced scene's foveated error goes (issue 30; docs/path_measurement.md, "Where the
grey room's error goes"): JOD and PSNR against the sweep's converged reference of

- the full-resolution and the foveated 1-spp denoised frames after --history frames (the sweep's);
- the same after --long-history frames (is it noise the history has not averaged yet?);
- both at --clean-spp samples without the denoiser or the blur (noise-free, box-filtered texels:
  what the foveation costs by itself);
- another --ref-spp frame with independent samples (the reference's own noise floor);
- the foveated frame with the full frame's pixels pasted within R px of the gaze (inset or buffer?).

    PYTHONPATH=src python benchmarks/path_error_budget.py ../shared/scenes/grey_white_room_wig42 --width 96

On the CPU at 96 px the grey room takes about 3 minutes (the two references dominate).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--ratio", type=float, default=0.25)
    ap.add_argument("--history", type=int, default=8)
    ap.add_argument("--long-history", type=int, default=48)
    ap.add_argument("--ref-spp", type=int, default=256)
    ap.add_argument("--clean-spp", type=int, default=64)
    ap.add_argument("--radii", default="16,32", help="px about the gaze pasted from the full frame")
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args(argv)

    from fovray.render import Foveation, Renderer
    from fovray.scene import load_scene
    from fovray.sweep.measure import Reference
    from fovray.sweep.tasks import compared_frame

    scene = load_scene(args.scene)
    make = dict(width=args.width, preset="quest3", device=args.device, notice=None, shading="path", bounces=2)
    r = Renderer(scene, foveation=Foveation(ratio=args.ratio, alpha="mar"), denoise=True, **make)
    clean = Renderer(scene, foveation=Foveation(enabled=False), denoise=False, **make)
    base = r.foveation
    full, fov = replace(base, enabled=False), replace(base, blur=0.0)
    gaze_px = r.gaze_pixels(r.eyes_for(), None, None)
    gaze = [(float(x) / r.width, float(y) / r.height) for x, y in gaze_px]

    def denoised(f, history):
        r.set_foveation(f)
        frame = compared_frame(r, history, gaze)
        return np.array(frame.image), frame

    def converged(renderer, f, spp, sequence):
        renderer.set_foveation(f)
        renderer.reset_history()
        with renderer.settings(spp=spp):
            renderer.temporal.sequence = sequence
            return np.array(renderer.render(gaze=gaze).image)

    img_full, frame = denoised(full, args.history)
    eye_fov = [(e.hfov_deg, e.vfov_deg) for e in frame.eyes]
    gpx = [tuple(map(float, g)) for g in frame.gaze_px]
    # the sweep's reference: frame history + 1 of ref_spp samples, past every index a compared frame used
    ref = Reference(converged(clean, full, args.ref_spp, args.long_history + 1), gpx, eye_fov, 5.0, 10)
    images = {
        "full, denoised": img_full,
        f"{args.ratio:g}, denoised": denoised(base, args.history)[0],
        f"full, denoised, {args.long_history} frames": denoised(full, args.long_history)[0],
        f"{args.ratio:g}, denoised, {args.long_history} frames": denoised(base, args.long_history)[0],
        f"full, {args.clean_spp} spp": converged(clean, full, args.clean_spp, 10 * args.long_history),
        f"{args.ratio:g}, {args.clean_spp} spp": converged(clean, fov, args.clean_spp, 10 * args.long_history),
        f"another {args.ref_spp} spp": converged(clean, full, args.ref_spp, 20 * args.long_history),
    }
    h, w2 = img_full.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w2]
    w = w2 // 2
    gx = np.where(xx < w, gpx[0][0], gpx[1][0] + w)
    gy = np.where(xx < w, gpx[0][1], gpx[1][1])
    dist = np.hypot(xx + 0.5 - gx, yy + 0.5 - gy)
    for radius in (float(v) for v in args.radii.split(",")):
        near = (dist < radius)[..., None]
        images[f"{args.ratio:g}, full within {radius:g} px"] = np.where(near, img_full,
                                                                      images[f"{args.ratio:g}, denoised"])
    out = {}
    for name, img in images.items():
        q = ref.compare(img, ("psnr", "jod"))[0]
        out[name] = {"jod": round(float(q["jod"]), 3), "psnr": round(float(q["psnr"]), 2)}
        print(f"{name:40s} JOD {q['jod']:.3f}  PSNR {q['psnr']:.2f}", flush=True)
    return out


if __name__ == "__main__":
    print(json.dumps(main()))
