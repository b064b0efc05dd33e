"""The log-polar buffer's a-trous passes (DenoiseSettings.buffer_iterations) by ring of the display:
what fewer passes leave of the 1-spp noise, with no reference to converge.

The foveated path frame (ratio 0.25, alpha mar, 2 bounces, denoised) of a still head and gaze is
drawn for HISTORY frames, then FRAMES more; a pixel's standard deviation over those FRAMES is the
noise the denoiser left (the scene, camera and gaze do not move, so nothing else changes a pixel),
and their mean is held against the default's (5 passes) mean: what the filter's reach changes.
Rings are in units of the inset's radius r_i around each eye's gaze: the inset (within r_i less
its 3-px blend band), the inset's boundary (from there to 1.5 r_i: the blend band and the buffer's
first texels, about a display pixel each), the middle
(1.5-3 r_i) and the far periphery (> 3 r_i). Linear display colour (the tone-mapped sRGB image,
decoded); figures are RMS over a ring's pixels, both eyes.

    PYTHONPATH=src python benchmarks/denoise_reach.py ../shared/scenes/grey_white_room_wig42 --width 258 \
        --iterations 5,4,3 --device cpu
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

RINGS = (("inset", 0.0, None), ("boundary", None, 1.5), ("middle", 1.5, 3.0), ("far", 3.0, 1e9))
BAND_PX = 3.0  # foveation.inset.OVERLAP_PX: the inset and the buffer blend over its last 3 px


def frames(scene, width: int, n: int, history: int, count: int, device: str):
    from fovray.color import srgb_to_linear
    from fovray.render import Foveation, Renderer
    from fovray.render.denoise import DenoiseSettings

    r = Renderer(scene, width=width, preset="quest3", device=device, notice=None, shading="path", bounces=2,
                 foveation=Foveation(ratio=0.25, alpha="mar", blur=1.0),
                 denoise_settings=DenoiseSettings(buffer_iterations=n))
    for _ in range(history):
        r.render()
    out = []
    for _ in range(count):
        f = r.render()
        out.append(srgb_to_linear(f.image))
    return np.stack(out), f.gaze_px, [e.inset_r for e in f.layouts], r.width


def rings(shape, gaze_px, inset_r, width: int) -> np.ndarray:
    """(H, 2W) the ring index of each pixel: its distance from its eye's gaze over the inset's radius."""
    h, w2 = shape
    y, x = np.mgrid[0:h, 0:w2] + 0.5
    eye = (x >= width).astype(int)
    gx = np.where(eye == 0, gaze_px[0][0], gaze_px[1][0] + width)
    gy = np.where(eye == 0, gaze_px[0][1], gaze_px[1][1])
    r_i = np.where(eye == 0, inset_r[0], inset_r[1])
    d = np.hypot(x - gx, y - gy) / r_i
    inner = 1.0 - BAND_PX / r_i  # the inset alone within it
    idx = np.full(shape, -1)
    for i, (_, lo, hi) in enumerate(RINGS):
        lo = inner if lo is None else lo
        hi = inner if hi is None else hi
        idx[(d >= lo) & (d < hi)] = i
    return idx


def main(argv=None) -> int:
    from fovray.scene import load_scene

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scene")
    p.add_argument("--width", type=int, default=258)
    p.add_argument("--iterations", default="5,4,3", help="buffer_iterations to compare; the first is the baseline")
    p.add_argument("--history", type=int, default=8)
    p.add_argument("--frames", type=int, default=6)
    p.add_argument("--device", default="cpu")
    a = p.parse_args(argv)
    scene = load_scene(a.scene)
    base = None
    print(f"{a.scene} {a.width} px per eye, history {a.history}, {a.frames} frames; RMS linear colour by ring "
          "(inset < r_i - 3 px, boundary to 1.5 r_i, middle 1.5-3, far > 3)")
    print("iters | noise left: " + " ".join(f"{n:>8s}" for n, _, _ in RINGS)
          + " | mean vs first: " + " ".join(f"{n:>8s}" for n, _, _ in RINGS) + " | s")
    for n in (int(v) for v in a.iterations.split(",")):
        t = time.perf_counter()
        imgs, gaze, inset_r, width = frames(scene, a.width, n, a.history, a.frames, a.device)
        idx = rings(imgs.shape[1:3], gaze, inset_r, width)
        sd = imgs.std(0, ddof=1).mean(-1)
        mean = imgs.mean(0)
        base = mean if base is None else base
        dm = np.abs(mean - base).mean(-1)
        noise = [np.sqrt((sd[idx == i] ** 2).mean()) for i in range(len(RINGS))]
        moved = [np.sqrt((dm[idx == i] ** 2).mean()) for i in range(len(RINGS))]
        print(f"{n:5d} | {'':12s}" + " ".join(f"{v:8.5f}" for v in noise) + f" | {'':15s}"
              + " ".join(f"{v:8.5f}" for v in moved) + f" | {time.perf_counter() - t:.0f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
