"""A probe for issue 31 (docs/periphery.md, "At a quarter of Quest 3"): how much of the
periphery's flicker in motion do more samples remove, where the history cannot add them?

    PYTHONPATH=src python benchmarks/periphery_prefilter_probe.py SCENE_DIR[:TARGET] [--width 516] [--spp 4]

Renders `pan` (24 frames, Quest 3's field of view) at full resolution with 16 samples (the
truth), then at ratio 0.25 without TAA twice: one sample a texel (today's frame without TAA), and
`--spp` samples a texel stratified over its whole footprint at one fixed pattern, the same every
frame (a supersampled frame's jitter, which spans the texel, TaaSettings' bound being TAA's, with
its seed pinned: nothing changes from frame to frame but the view). The inverse pass
reconstructs each supersampled frame at its own jitter, so this is four times the samples in the
reconstruction, not a box filter of the texel (periphery_probe_at_centre.py reads them at the
centre). Prints
added flicker 20-40 / 40+ deg and static error beyond 10 deg for both, as periphery_flicker.py.
A probe, not a feature: `--spp` 4 at ratio 0.25 traces a full frame's rays.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import fovray.render.renderer as renderer_module
from fovray.motion import render_clip
from fovray.render.taa import stratified_jitter
from fovray.temporal import ClipErrors, frame_eccentricity
from pan_clip import pan_clip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scene")
    p.add_argument("--width", type=int, default=516)
    p.add_argument("--spp", type=int, default=4)
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--device", default="cpu")
    a = p.parse_args()
    # one pattern every frame: the renderer draws a supersampled frame's jitter by its sequence
    renderer_module.stratified_jitter = lambda spp, seed=0: stratified_jitter(spp, 7)
    c = pan_clip(a.scene, a.width, a.frames, a.device)
    r, path, gaze, times, valid, full = c.renderer, c.path, c.gaze, c.times, c.valid, c.full
    truth, zones, zoner = [], [], ClipErrors(5.0)

    def keep(i, frame, image, ms):
        truth.append(np.array(image, copy=True))
        zones.append(zoner.zones(frame_eccentricity(frame.eyes, frame.gaze_px), valid))

    render_clip(r, path, gaze, times, {"foveation": full, "taa": False, "spp": 16}, keep)
    fov = dataclasses.replace(r.foveation, enabled=True, ratio=0.25)
    for label, spp in (("one sample a texel", 1), (f"{a.spp} samples a texel, one pattern", a.spp)):
        e = ClipErrors(5.0)
        render_clip(r, path, gaze, times, {"foveation": fov, "taa": False, "spp": spp},
                    lambda i, frame, image, t: e.add(image, truth[i], zones[i]))
        q = e.result()
        f40 = q["added_flicker"]["40_plus"]
        print(f"{c.name} | ratio 0.25, {label} | flicker 20-40 "
              f"{q['added_flicker']['20_40']:.3f} | 40+ {0.0 if f40 is None else f40:.3f} | "
              f"static >10 {q['static']['beyond_10']:.3f}", flush=True)


if __name__ == "__main__":
    main()
