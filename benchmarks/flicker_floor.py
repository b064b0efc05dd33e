"""What the temporal error scores on a clip that never flickers: the ground truth blurred.

    PYTHONPATH=src python benchmarks/flicker_floor.py SCENE_DIR [--width 258] [--frames 24]

Renders issue 11's clip (the `pan` path, fixation on the red vase, Quest 3's field of view, a
16-spp ground truth) and measures, per eccentricity band, the temporal error (|clip change -
truth change|) and the added flicker (change the truth lacks, one-sided) of
- the ground truth itself blurred by a Gaussian of sigma 0.5 to 3 display pixels: perfectly
  stable images that resolve less, as a foveated periphery does by design;
- the 1-spp clips, full resolution and ratios 0.25 and 0.1, TAA off and on.
The blurred truths show the temporal error's floor for a band-limited periphery (BENCHMARKS.md).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from scipy.ndimage import gaussian_filter

from fovray.motion import Fixation, load_path
from fovray.render import Renderer, init_warp
from fovray.scene import load_scene
from fovray.temporal import ClipErrors, frame_eccentricity, render_clip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene")
    p.add_argument("--width", type=int, default=258)
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--device", default="cpu")
    a = p.parse_args()
    init_warp(silence_native=True)
    scene = load_scene(a.scene)
    r = Renderer(scene, preset="quest3", width=a.width, device=a.device)
    path = load_path("pan", r.head, scene.diagonal)
    gaze = Fixation.on_target(scene, "red_vase_top")
    times = np.arange(a.frames) / 90.0
    base = r.foveation
    hidden = r.hidden_mask
    valid = None if hidden is None else ~hidden

    def clip(fov, taa, spp=1):  # the motion sweep's own clip, frame for frame
        images, eccs = [], []

        def keep(i, frame, image, ms):
            images.append(image)
            eccs.append(frame_eccentricity(frame.eyes, frame.gaze_px))
        render_clip(r, path, gaze, times, {"foveation": fov, "taa": taa, "spp": spp}, keep)
        return images, eccs

    full = dataclasses.replace(base, enabled=False)
    truth, ecc = clip(full, False, spp=16)

    def report(name, images):
        e = ClipErrors(5.0)
        for im, gt, z in zip(images, truth, ecc):
            e.add(im, gt, z, valid)
        q = e.result()
        T, F, S = q["temporal"], q["added_flicker"], q["static"]
        print(f"| {name} | " + " | ".join(f"{T[b]:.2f}" for b in ("10_20", "20_40", "40_plus")) + " | "
              + " | ".join(f"{F[b]:.2f}" for b in ("10_20", "20_40", "40_plus")) + f" | {S['beyond_10']:.2f} |", flush=True)

    print("| clip | T 10-20 | T 20-40 | T 40+ | F 10-20 | F 20-40 | F 40+ | S >10 |")
    print("|---|---|---|---|---|---|---|---|")
    for sigma in (0.5, 1.0, 2.0, 3.0):
        blurred = [np.clip(np.rint(gaussian_filter(g.astype(np.float32), (sigma, sigma, 0))), 0, 255).astype(np.uint8)
                   for g in truth]
        report(f"ground truth, {sigma:g} px blur", blurred)
    for label, fov in (("full", full), ("ratio 0.25", dataclasses.replace(base, ratio=0.25)),
                       ("ratio 0.1", dataclasses.replace(base, ratio=0.1))):
        for taa in (False, True):
            report(label + (" + TAA" if taa else ""), clip(fov, taa)[0])


if __name__ == "__main__":
    main()
