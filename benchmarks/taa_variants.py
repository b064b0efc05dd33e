"""TAA's settings against issue 11's clip, one at a time: the temporal error each leaves.

    PYTHONPATH=src python benchmarks/taa_variants.py SCENE_DIR OUT.json [--width W] [--frames 24]
        [--device cuda] [--variants "name:key=value,key=value;..."]

Renders the ground truth of the motion sweep's clip once (the `pan` path, fixation on the red
vase, Quest 3's field of view, 16 spp) and then, for each variant of `TaaSettings` (default: the
defaults and each knob moved alone), the full-resolution and ratio-0.25 clips with TAA, plus both
without TAA. Per clip: temporal error per eccentricity band, added flicker and static error beyond
10 deg, fovea PSNR (as `fovray sweep --motion`; no FovVideoVDP, which takes most of a sweep's
time). Rows go to OUT.json as they come, so a run cut short keeps what it measured.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from fovray.motion import Fixation, load_path
from fovray.render import Renderer, init_warp
from fovray.render.taa import TaaSettings
from fovray.scene import load_scene
from fovray.temporal import ClipErrors, frame_eccentricity, render_clip

DEFAULT_VARIANTS = ("default:;fovea 0.15:current_fovea=0.15;fovea 0.4:current_fovea=0.4;"
                    "periphery 0.04:current_periphery=0.04;motion off:motion_px=0;motion 6 px:motion_px=6;"
                    "gamma 1.0:gamma=1.0;gamma 1.6:gamma=1.6;no jitter:jitter=False")
BANDS = ("0_5", "5_10", "10_20", "20_40", "40_plus")


def parse_variants(text: str) -> list[tuple[str, TaaSettings]]:
    out = []
    for item in filter(None, (s.strip() for s in text.split(";"))):
        name, _, body = item.partition(":")
        kw = {}
        for pair in filter(None, body.split(",")):
            k, _, v = pair.partition("=")
            kw[k.strip()] = v.strip() == "True" if v.strip() in ("True", "False") else float(v)
        out.append((name.strip(), TaaSettings(**kw)))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene")
    p.add_argument("out")
    p.add_argument("--width", type=int)
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--device", default="auto")
    p.add_argument("--variants", default=DEFAULT_VARIANTS)
    a = p.parse_args()
    variants = parse_variants(a.variants)
    init_warp(silence_native=True)
    scene = load_scene(a.scene)
    r = Renderer(scene, preset="quest3", width=a.width, device=a.device, notice=None)
    path = load_path("pan", r.head, scene.diagonal)
    gaze = Fixation.on_target(scene, "red_vase_top")
    times = np.arange(a.frames) / 90.0
    base = r.foveation
    valid = None if r.hidden_mask is None else ~r.hidden_mask
    full = dataclasses.replace(base, enabled=False)
    fovs = (("full", full), ("ratio 0.25", dataclasses.replace(base, ratio=0.25)))
    doc = {"width": r.plan.width, "height": r.plan.height, "frames": a.frames, "device": str(r.device), "rows": []}

    truth, zones = [], []
    zoner = ClipErrors(5.0)

    def keep_truth(i, frame, image, ms):
        truth.append(np.array(image, copy=True))
        zones.append(zoner.zones(frame_eccentricity(frame.eyes, frame.gaze_px), valid))
    t0 = time.monotonic()
    render_clip(r, path, gaze, times, {"foveation": full, "taa": False, "spp": 16}, keep_truth)
    print(f"ground truth: {a.frames} frames at {r.plan.width} x {r.plan.height} per eye in "
          f"{time.monotonic() - t0:.1f} s", flush=True)
    print("| variant | clip | T 0-5 | T 5-10 | T 10-20 | T 20-40 | T 40+ | F 10-20 | S >10 | PSNR fovea |")
    print("|---|---|---|---|---|---|---|---|---|---|", flush=True)

    def score(name: str, label: str, taa: bool, images: list) -> dict:
        e = ClipErrors(5.0)
        for image, gt, z in zip(images, truth, zones):
            e.add(image, gt, z)
        q = e.result()
        return {"variant": name, "clip": label, "taa": taa, **{f"temporal_{b}": q["temporal"][b] for b in BANDS},
                "added_flicker_10_20": q["added_flicker"]["10_20"], "static_beyond_10": q["static"]["beyond_10"],
                "fovea_psnr": q["fovea_psnr"]}

    def write(row: dict) -> None:
        doc["rows"].append(row)
        tmp = a.out + ".tmp"
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=1)
        os.replace(tmp, a.out)
        print(f"| {row['variant']} | {row['clip']} | " + " | ".join(f"{row[f'temporal_{b}']:.3f}" for b in BANDS)
              + f" | {row['added_flicker_10_20']:.3f} | {row['static_beyond_10']:.3f} | {row['fovea_psnr']:.2f} |",
              flush=True)

    # the GPU renders a clip in well under a second; its metrics take the host about a second a
    # frame at Quest 3 size, so clips are scored on threads (numpy releases the GIL) as they come
    jobs = []
    with ThreadPoolExecutor(max_workers=max(1, min(8, (os.cpu_count() or 2) - 1))) as pool:
        def clip(name: str, label: str, fov, taa: bool) -> None:
            images = []
            render_clip(r, path, gaze, times, {"foveation": fov, "taa": taa, "spp": 1},
                               lambda i, frame, image, ms: images.append(np.array(image, copy=True)))
            jobs.append(pool.submit(score, name, label, taa, images))
            while jobs and jobs[0].done():
                write(jobs.pop(0).result())

        for label, fov in fovs:
            clip("no TAA", label, fov, False)
        for name, settings in variants:
            r.taa_settings = settings  # bound when TAA is next switched on: each clip below
            for label, fov in fovs:
                clip(name, label, fov, True)
        for j in jobs:
            write(j.result())


if __name__ == "__main__":
    main()
