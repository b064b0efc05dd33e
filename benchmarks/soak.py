"""Soak: the frame loop for many frames with a moving head and gaze and a foveation change every few
hundred frames. Prints host RSS and device memory at the start and end, frame-time percentiles,
and whether a frame rendered again at the end is bit-identical to the same frame at the start.

    python benchmarks/soak.py                          # CPU: 20,000 frames of 32 x 24 per eye
    python benchmarks/soak.py --frames 100000 --preset quest3 --device cuda --json soak.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time

import numpy as np
import warp as wp

from fovray.display.camera import HeadPose
from fovray.motion.gaze import saccade_trace
from fovray.motion.paths import builtin_path
from fovray.render import Foveation, Renderer, init_warp
from fovray.scene import default_scene, load_scene

SETTINGS = [Foveation(ratio=0.25), Foveation(ratio=0.1, alpha=2.0), Foveation(ratio=0.5, blur=0.0),
            Foveation(enabled=False), Foveation(ratio=0.25, inset=False)]


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def device_mb(device: str) -> float | None:
    if not device.startswith("cuda"):
        return None
    return wp.get_mempool_used_mem_current(device) / 2**20


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--frames", type=int, default=20000)
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--preset")
    ap.add_argument("--device", default="auto")
    ap.add_argument("--every", type=int, default=300, help="frames between foveation changes")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    init_warp(silence_native=True)
    scene = load_scene(a.scene) if a.scene else default_scene()
    size = {} if a.preset else {"width": a.width or 32, "height": a.height or 24}
    r = Renderer(scene, preset=a.preset, device=a.device, notice=None, **size)
    base = r.head or HeadPose(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]))
    path = builtin_path("pan", base)
    trace = saccade_trace(seed=1, duration=path.duration, vfov_deg=r.vfov_deg, width=r.width, height=r.height)

    def frame_at(i: int):
        t = (i / 90.0) % path.duration
        return r.render(head=path.at(t), gaze=trace.at(t))

    def digest(f) -> str:
        return hashlib.sha256(f.image.tobytes()).hexdigest()[:16]

    r.set_foveation(SETTINGS[0])
    first = digest(frame_at(7))
    wp.synchronize()
    start = {"rss_mb": rss_mb(), "device_mb": device_mb(r.device)}
    times = np.empty(a.frames)
    t_all = time.perf_counter()
    for i in range(a.frames):
        if i % a.every == 0:
            r.set_foveation(SETTINGS[(i // a.every) % len(SETTINGS)])
        t0 = time.perf_counter()
        frame_at(i)
        wp.synchronize_device(r.device)
        times[i] = (time.perf_counter() - t0) * 1e3
        if i and i % max(1, a.frames // 10) == 0:
            print(f"soak: {i}/{a.frames} frames, rss {rss_mb():.1f} MB", file=sys.stderr, flush=True)
    wall = time.perf_counter() - t_all
    wp.synchronize()
    end = {"rss_mb": rss_mb(), "device_mb": device_mb(r.device)}
    r.set_foveation(SETTINGS[0])
    again = digest(frame_at(7))
    out = {"frames": a.frames, "device": r.device, "display": [2 * r.width, r.height], "scene": scene.name,
           "start": start, "end": end, "wall_s": wall,
           "frame_ms": {"p50": float(np.percentile(times, 50)), "p99": float(np.percentile(times, 99)),
                        "max": float(times.max()), "mean": float(times.mean())},
           "repeat_identical": first == again}
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0 if out["repeat_identical"] and math.isfinite(out["frame_ms"]["max"]) else 1


if __name__ == "__main__":
    sys.exit(main())
