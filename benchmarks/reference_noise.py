"""How converged is a path-traced reference? Two full-resolution frames of N samples each, with
independent samples, scored against each other (JOD, PSNR, fovea PSNR), for each N: a reference
whose own noise keeps a second copy below a target can not tell whether a frame meets it
(issue 30's "at least 9.0 JOD against the converged reference"; docs/path_measurement.md,
"What limits the Cornell box").

    PYTHONPATH=src python benchmarks/reference_noise.py ../shared/scenes/cornell_box --width 128 --spp 256,1024
    PYTHONPATH=src python benchmarks/reference_noise.py ../shared/scenes/cornell_box --width 128 --spp 256 --light-dy -0.05

A converging estimator gains about 6 dB of PSNR each time N grows 4x. `--light-dy` moves every
point and spot light by DY metres along the scene's up axis, in memory (the scene's files are
only read): the experiment that tells a light placed against a surface from other causes.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--spp", default="256,1024", help="samples per pixel of each pair, comma-separated")
    ap.add_argument("--bounces", type=int, default=2)
    ap.add_argument("--light-dy", type=float, default=0.0, help="metres along up for every point and spot light")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--json", help="write the figures here too")
    args = ap.parse_args(argv)

    from fovray.render import Foveation, Renderer
    from fovray.scene import load_scene
    from fovray.sweep.measure import Reference

    scene = load_scene(args.scene)
    if args.light_dy:
        up = np.asarray(scene.up, dtype=float)
        lights = [replace(li, position=tuple(float(v) for v in np.asarray(li.position) + args.light_dy * up))
                  if li.position is not None else li for li in scene.lights]
        scene = replace(scene, lights=lights)
    r = Renderer(scene, foveation=Foveation(enabled=False), denoise=False, width=args.width, preset="quest3",
                 device=args.device, notice=None, shading="path", bounces=args.bounces)

    def frame(spp: int, sequence: int):
        r.reset_history()
        with r.settings(spp=spp):
            r.temporal.sequence = sequence  # far apart: the two frames share no sample index
            f = r.render()
            return np.array(f.image), [(e.hfov_deg, e.vfov_deg) for e in f.eyes], [tuple(map(float, g)) for g in f.gaze_px]

    out = {"scene": scene.name, "width": args.width, "bounces": args.bounces, "light_dy": args.light_dy, "pairs": {}}
    for n in (int(s) for s in args.spp.split(",")):
        t0 = time.perf_counter()
        a, fov, gaze = frame(n, 1)
        b, _, _ = frame(n, 1 + 4 * n)
        q, _ = Reference(a, gaze, fov, 5.0, 10).compare(b, ("psnr", "jod"))
        row = {k: round(float(q[k]), 3) for k in ("jod", "psnr", "psnr_fovea")}
        out["pairs"][n] = row
        print(f"{scene.name} {args.width} px, light dy {args.light_dy:+g} m, two {n}-spp frames: JOD {row['jod']:.2f}, "
              f"PSNR {row['psnr']:.2f} dB, fovea {row['psnr_fovea']:.2f} dB ({time.perf_counter() - t0:.0f} s)", flush=True)
    if args.json:
        from pathlib import Path

        from fovray.outputs import json_bytes, write_atomic
        write_atomic(Path(args.json), json_bytes(out))
    return out


if __name__ == "__main__":
    main()
