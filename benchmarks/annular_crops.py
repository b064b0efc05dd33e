"""Before/after crops of an edge region beyond 20 deg (issue 12): the previous default (another
checkout's Foveation(ratio=0.25)) against the annular, shaped default at the same primary rays,
and the full-resolution frame. Writes <out>/annular_before.png, annular_after.png, annular_reference.png.

    PYTHONPATH=src python benchmarks/annular_crops.py --baseline /path/to/old/src --out docs/images
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

SCENE = "../shared/scenes/modern_living_room_wig42"


def render(scene_path, width, height, ratio, out_npy):
    from fovray.render import Foveation, Renderer
    from fovray.scene import load_scene

    r = Renderer(load_scene(scene_path), preset="quest3", width=width, height=height, device="cpu", notice=None,
                 foveation=Foveation(ratio=ratio) if ratio > 0 else Foveation(enabled=False))
    f = r.render()
    np.save(out_npy, f.image)
    return {"rays": f.rays["primary"], "gaze": f.gaze_px[0], "vfov": r.vfov_deg}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, help="src folder of the checkout whose default is 'before'")
    ap.add_argument("--scene", default=SCENE)
    ap.add_argument("--width", type=int, default=1032)
    ap.add_argument("--height", type=int, default=1104)
    ap.add_argument("--crop", default="160x112", help="crop size WxH in display pixels (shown at 2x)")
    ap.add_argument("--out", default="docs/images")
    ap.add_argument("--ecc", default="20,30", help="eccentricity range (deg) the crop must lie in")
    ap.add_argument("--at", help="crop's top-left 'x,y' in left-eye pixels instead of the strongest-edge window")
    ap.add_argument("--render", nargs=2, help=argparse.SUPPRESS)  # subprocess: RATIO OUT.npy
    args = ap.parse_args(argv)
    if args.render:
        print(json.dumps(render(args.scene, args.width, args.height, float(args.render[0]), args.render[1])))
        return 0
    from PIL import Image

    from fovray import metrics
    from fovray.metrics import psnr
    from fovray.color import srgb_to_linear

    tmp = Path(tempfile.mkdtemp())
    cmd = [sys.executable, __file__, "--baseline", args.baseline, "--scene", args.scene, "--width", str(args.width),
           "--height", str(args.height), "--render", "0.25", str(tmp / "before.npy")]
    done = subprocess.run(cmd, env={"PYTHONPATH": args.baseline, "PATH": "/usr/bin:/bin"}, check=True,
                          stdout=subprocess.PIPE, text=True)
    before = json.loads(done.stdout.strip().splitlines()[-1])
    budget = before["rays"] / (2 * args.width * args.height)
    after = render(args.scene, args.width, args.height, budget, tmp / "after.npy")
    render(args.scene, args.width, args.height, 0.0, tmp / "full.npy")
    imgs = {k: np.load(tmp / f"{k}.npy")[:, : args.width] for k in ("before", "after", "full")}
    cw, ch = (int(v) for v in args.crop.split("x"))
    fh = math.degrees(2 * math.atan(args.width / args.height * math.tan(math.radians(before["vfov"]) / 2)))
    ecc = metrics.eccentricity_deg((args.height, args.width), before["gaze"], fh, before["vfov"])
    ref = imgs["full"].astype(float).mean(-1)
    grad = np.abs(np.diff(ref, axis=0))[:, :-1] + np.abs(np.diff(ref, axis=1))[:-1, :]
    best, where = -1.0, None
    lo, hi = (float(v) for v in args.ecc.split(","))
    for y in range(0, args.height - ch, 16):  # the window with most edge energy lying wholly in the range
        for x in range(0, args.width - cw, 16):
            e_win = ecc[y : y + ch, x : x + cw]
            if e_win.min() > lo and e_win.max() < hi:
                e = np.count_nonzero(grad[y : y + ch - 1, x : x + cw - 1] > 24.0)  # strong edges, not texture
                if e > best:
                    best, where = e, (x, y)
    x, y = (int(v) for v in args.at.split(",")) if args.at else where
    out = Path(args.out)
    for name, key in (("annular_before", "before"), ("annular_after", "after"), ("annular_reference", "full")):
        crop = imgs[key][y : y + ch, x : x + cw]
        Image.fromarray(np.repeat(np.repeat(crop, 2, 0), 2, 1)).save(out / f"{name}.png", optimize=True)
    lin = {k: srgb_to_linear(v[y : y + ch, x : x + cw]) for k, v in imgs.items()}
    print(f"crop {cw}x{ch} at ({x}, {y}) of the left eye, eccentricity {ecc[y:y + ch, x:x + cw].min():.1f}.."
          f"{ecc[y:y + ch, x:x + cw].max():.1f} deg; rays/display before {budget:.4f}, after "
          f"{after['rays'] / (2 * args.width * args.height):.4f}; crop PSNR before {psnr(lin['full'], lin['before']):.2f} dB, "
          f"after {psnr(lin['full'], lin['after']):.2f} dB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
