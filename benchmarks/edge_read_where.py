"""Where the periphery's added flicker is, with and without the edge samples read where they were
taken (docs/edge_samples.md): the pixels the edge samples change against the rest, per band.

    PYTHONPATH=src python benchmarks/edge_read_where.py OUT.json SCENE_DIR[:TARGET] [--width 516]
        [--frames 24] [--ratio 0.25] [--gt-spp 16] [--k 4] [--device cpu]

periphery_flicker's clip (pan, Quest 3's field of view, a gt-spp truth), rendered in pairs: no
TAA without and with edge_samples=K, and the accumulation without and with it. A pixel is "edge"
in a frame pair where either frame of the pair with edge samples differs from the same frame
without: the pixels whose footprint reaches an edge texel (and, without TAA, what the blur
spreads of it). Per band and clip: the share of edge pixels, and the added flicker (ClipErrors'
definition, sRGB levels) summed over the edge pixels and over the rest, each divided by all the
band's pixels, so that the two parts add up to the band's figure.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from fovray.motion import render_clip
from fovray.outputs import json_bytes, write_atomic
from fovray.temporal import ClipErrors, frame_eccentricity
from pan_clip import pan_clip

BANDS = ("10_20", "20_40", "40_plus")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("scene")
    p.add_argument("--width", type=int, default=516)
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--ratio", type=float, default=0.25)
    p.add_argument("--gt-spp", type=int, default=16)
    p.add_argument("--k", type=int, default=4)
    p.add_argument("--device", default="cpu")
    a = p.parse_args()
    c = pan_clip(a.scene, a.width, a.frames, a.device)
    r, path, gaze, times, valid, full = c.renderer, c.path, c.gaze, c.times, c.valid, c.full
    fov = dataclasses.replace(r.foveation, enabled=True, ratio=a.ratio)
    zoner, truth, bands = ClipErrors(5.0), [], []

    def keep_truth(i, frame, image, ms):
        truth.append(np.array(image, copy=True).astype(np.int16))
        bands.append(zoner.zones(frame_eccentricity(frame.eyes, frame.gaze_px), valid)[0].astype(np.int64))

    render_clip(r, path, gaze, times, {"foveation": full, "taa": False, "spp": a.gt_spp}, keep_truth)

    def clip(taa: bool, k: int):
        out = []
        r.set_edge_samples(k)
        with r.settings(taa=not taa):  # the clip's own block reconfigures with its settings
            render_clip(r, path, gaze, times, {"foveation": fov, "taa": taa, "spp": 1},
                        lambda i, frame, image, ms: out.append(np.array(image, copy=True).astype(np.int16)))
        r.set_edge_samples(0)
        return out

    doc = {"scene": c.name, "width": a.width, "frames": a.frames, "k": a.k,
           "device": str(r.device), "rows": []}
    for taa in (False, True):
        plain, edge = clip(taa, 0), clip(taa, a.k)
        sums = {n: np.zeros((2, 2, 5)) for n in ("plain", "edge")}  # [inside, outside] x [flicker, pixels]
        for i in range(1, a.frames):
            b = bands[i]
            keep = b >= 0
            mask = (np.abs(edge[i] - plain[i]).max(axis=2) > 0) | (np.abs(edge[i - 1] - plain[i - 1]).max(axis=2) > 0)
            dg = truth[i] - truth[i - 1]
            for name, frames in (("plain", plain), ("edge", edge)):
                dt = frames[i] - frames[i - 1]
                added = np.maximum(np.abs(dt) - np.abs(dg), 0).mean(axis=2)
                for part, sel in ((0, keep & mask), (1, keep & ~mask)):
                    sums[name][part, 0] += np.bincount(b[sel], added[sel], 5)
                    sums[name][part, 1] += np.bincount(b[sel], None, 5)
        total = sums["plain"][0, 1] + sums["plain"][1, 1]
        for name in ("plain", "edge"):
            s = sums[name]
            row = {"clip": ("accumulation" if taa else "no TAA") + ("" if name == "plain" else f", edge samples {a.k}")}
            for j, band in enumerate(("0_5", "5_10", "10_20", "20_40", "40_plus")):
                if band in BANDS and total[j]:
                    row[f"edge_share_{band}"] = float(s[0, 1, j] / total[j])
                    row[f"added_flicker_edge_{band}"] = float(s[0, 0, j] / total[j])
                    row[f"added_flicker_rest_{band}"] = float(s[1, 0, j] / total[j])
            doc["rows"].append(row)
            print(row, flush=True)
            write_atomic(Path(a.out), json_bytes(doc))


if __name__ == "__main__":
    main()
