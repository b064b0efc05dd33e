"""Soak: the frame loop for many frames with a moving head and gaze and a foveation change every few
hundred frames. Prints host RSS and device memory at the start, after the first cycle through the foveation
settings (every configuration's buffers and CUDA graph made once) and at the end, frame-time
percentiles, whether a frame rendered again at the end is bit-identical to the same frame at the
start, and whether memory stayed flat. Exit 1 if not, or not identical.

Every memory figure after the start is taken at the end of a whole cycle, so each compares the same
configuration's buffers (run 15's first soak compared the end of one setting with the full frame's,
whose buffers are larger, and read that as growth). Flat means, from the first cycle's end to the
last whole cycle's end: host RSS grew by at most --rss-slack-mb and the memory pool's bytes in use
(live allocations) by at most --device-slack-mb; and the card's used memory (the pool's reserve
included, which grows with fragmentation until it covers every configuration's pattern) by at most
--device-slack-mb over the second half of the run.

Device memory is Warp's own accounting, no NVML or torch: the memory pool's bytes in use (where the
pool is on) and the card's total less its free memory (every allocation, Warp's or the driver's).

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

from fovray.render import Foveation, Renderer, init_warp
from fovray.render.device import device_info
from fovray.scene import default_scene, load_scene
from timing import motion_sources

SETTINGS = [Foveation(ratio=0.25), Foveation(ratio=0.1, alpha=2.0), Foveation(ratio=0.5, blur=0.0),
            Foveation(enabled=False), Foveation(ratio=0.25, inset=False)]


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def device_mb(device: str) -> dict | None:
    """Device memory in MB: Warp's memory pool in use (None where the pool is off) and the card's
    used memory (total - free)."""
    if not device.startswith("cuda"):
        return None
    d = wp.get_device(device)
    pool = wp.get_mempool_used_mem_current(d) / 2**20 if wp.is_mempool_enabled(d) else None
    return {"pool_mb": pool, "used_mb": (d.total_memory - d.free_memory) / 2**20}


def sample(device: str) -> dict:
    wp.synchronize_device(device)
    return {"rss_mb": rss_mb(), "device_mb": device_mb(device)}


def growth(a: dict, b: dict) -> dict:
    """How much each figure grew from sample a to sample b (MB)."""
    out = {"rss_mb": b["rss_mb"] - a["rss_mb"]}
    if a["device_mb"] is not None:
        out.update({k: None if a["device_mb"][k] is None else b["device_mb"][k] - a["device_mb"][k]
                    for k in a["device_mb"]})
    return out


def is_flat(grew: dict, late: dict, rss_slack_mb: float, device_slack_mb: float) -> bool:
    """grew: from the first cycle's end to the last's; late: over the second half of the run."""
    return (grew["rss_mb"] <= rss_slack_mb and (grew.get("pool_mb") is None or grew["pool_mb"] <= device_slack_mb)
            and (late.get("used_mb") is None or late["used_mb"] <= device_slack_mb))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--frames", type=int, default=20000)
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--preset")
    ap.add_argument("--device", default="auto")
    ap.add_argument("--every", type=int, default=300, help="frames between foveation changes")
    ap.add_argument("--rss-slack-mb", type=float, default=16.0, help="host RSS growth still called flat")
    ap.add_argument("--device-slack-mb", type=float, default=8.0, help="device memory growth still called flat")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    if a.frames < 1 or a.every < 1:
        ap.error(f"--frames {a.frames} / --every {a.every} is not usable: allowed 1 or more each")
    init_warp(silence_native=True)
    scene = load_scene(a.scene) if a.scene else default_scene()
    if a.preset:  # the headset's own size, or one option scaling it at its aspect (a CPU rehearsal)
        size = {k: v for k, v in (("width", a.width), ("height", a.height)) if v is not None}
    else:
        size = {"width": a.width or 32, "height": a.height or 24}
    r = Renderer(scene, preset=a.preset, device=a.device, notice=None, **size)
    name = device_info(r.device)["device_name"]
    print(f"soak: {a.frames} frames of {r.width}x{r.height} per eye on {r.device} ({name})", file=sys.stderr, flush=True)
    path, trace = motion_sources(r)

    def frame_at(i: int):
        t = (i / 90.0) % path.duration
        return r.render(head=path.at(t), gaze=trace.at(t))

    def digest(f) -> str:
        return hashlib.sha256(f.image.tobytes()).hexdigest()[:16]

    r.set_foveation(SETTINGS[0])
    first = digest(frame_at(7))
    start = sample(r.device)
    cycle = len(SETTINGS) * a.every  # every configuration made once by then
    cycles = []  # (frame, sample) at the end of each whole cycle: the same configuration each time
    times = np.empty(a.frames)
    t_all = time.perf_counter()
    for i in range(a.frames):
        if i % a.every == 0:
            r.set_foveation(SETTINGS[(i // a.every) % len(SETTINGS)])
        t0 = time.perf_counter()
        frame_at(i)
        wp.synchronize_device(r.device)
        times[i] = (time.perf_counter() - t0) * 1e3
        if (i + 1) % cycle == 0:
            cycles.append((i + 1, sample(r.device)))
        if i and i % max(1, a.frames // 10) == 0:
            dev, msg = device_mb(r.device), f"soak: {i}/{a.frames} frames, rss {rss_mb():.1f} MB"
            if dev is not None:
                msg += f", device used {dev['used_mb']:.1f} MB"
                if dev["pool_mb"] is not None:
                    msg += f", pool in use {dev['pool_mb']:.1f} MB"
            print(msg, file=sys.stderr, flush=True)
    wall = time.perf_counter() - t_all
    end = sample(r.device)
    # a run shorter than one cycle compares its start with its end
    settled = cycles[0][1] if cycles else start
    last = cycles[-1][1] if cycles else end
    middle = min(cycles, key=lambda c: abs(c[0] - a.frames / 2))[1] if cycles else start
    grew, late = growth(settled, last), growth(middle, last)
    flat = is_flat(grew, late, a.rss_slack_mb, a.device_slack_mb)
    r.set_foveation(SETTINGS[0])
    again = digest(frame_at(7))
    out = {"frames": a.frames, "device": r.device, **device_info(r.device),
           "display": [2 * r.width, r.height], "scene": scene.name, "preset": r.preset,
           "start": start, "after_first_cycle": settled, "after_last_cycle": last, "end": end,
           "growth_since_first_cycle": grew, "growth_second_half": late,
           "cycle_ends": [{"frame": f, **x} for f, x in cycles[:: max(1, len(cycles) // 20)]],
           "memory_flat": flat, "wall_s": wall,
           "frame_ms": {"p50": float(np.percentile(times, 50)), "p99": float(np.percentile(times, 99)),
                        "max": float(times.max()), "mean": float(times.mean())},
           "repeat_identical": first == again}
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0 if out["repeat_identical"] and flat and math.isfinite(out["frame_ms"]["max"]) else 1


if __name__ == "__main__":
    sys.exit(main())
