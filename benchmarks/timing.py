"""Frame timing through the public Renderer API, as a user of the library would measure it.

Shared by the GPU benchmark scripts (gpu_batch.py, scaling.py, gpu_probe.py). Per setting:
- `frame_ms`: N frames rendered back to back after warm-up, between two CUDA events (CPU: wall
  clock up to wp.synchronize), divided by N: the throughput a headset's frame budget is held to;
- `frame_wall_ms`: the same N frames on the host's clock, up to wp.synchronize_device;
- `latency_ms` / `latency_p95_ms`: single frames, each rendered and synchronised on its own;
- `passes_ms`: per pass, the median over profiled frames (profile=True: events between passes).
Rays are read from one extra frame (counted lazily, or with the counters switched on for that
frame where the renderer still has `set_count_rays`), never from the timed ones.
"""

from __future__ import annotations

import inspect
import math
import os
import statistics
import subprocess
import time
from dataclasses import replace

import numpy as np
import warp as wp

from fovray.render import Foveation, Renderer


def gpu_name() -> str:
    try:
        return subprocess.run(["nvidia-smi", "--query-gpu=name,driver_version,clocks.max.sm", "--format=csv,noheader"],
                              capture_output=True, text=True, timeout=20).stdout.strip() or "none"
    except (FileNotFoundError, subprocess.TimeoutExpired):
        return "none"


HAS_COUNT_RAYS = "count_rays" in inspect.signature(Renderer.__init__).parameters


def make_renderer(scene, **kw) -> Renderer:
    """Renderer(scene, **kw); SIZE=WxH (a CPU rehearsal) sets the display size where kw gives none. Where the
    renderer still counts rays with per-row atomics by default, they are switched off unless asked
    for: they are not what a frame costs once rays are counted lazily."""
    size = os.environ.get("SIZE")
    if size and "width" not in kw and "height" not in kw:
        w, h = (int(v) for v in size.lower().split("x"))
        kw.update(width=w, height=h)
    if HAS_COUNT_RAYS:
        kw.setdefault("count_rays", False)
    elif "count_rays" in kw:
        kw.pop("count_rays")
    kw.setdefault("notice", None)
    return Renderer(scene, **kw)


def _rays(r: Renderer, gaze, fixate) -> tuple[dict, dict]:
    frame = r.render(gaze=gaze, fixate=fixate)
    rays = dict(frame.rays)
    if rays.get("primary") is None and hasattr(r, "set_count_rays"):
        r.set_count_rays(True)
        frame = r.render(gaze=gaze, fixate=fixate)
        rays = dict(frame.rays)
        r.set_count_rays(False)
    return rays, frame.sidecar()["foveation"]


def _timed(r: Renderer, frames: int, draw) -> dict:
    out = {}
    wp.synchronize_device(r.device)
    if r.is_cuda:
        a, b = wp.Event(r.device, enable_timing=True), wp.Event(r.device, enable_timing=True)
        wp.record_event(a)
    t0 = time.perf_counter()
    for i in range(frames):
        draw(i)
    if r.is_cuda:
        wp.record_event(b)
    wp.synchronize_device(r.device)
    out["frame_wall_ms"] = (time.perf_counter() - t0) * 1e3 / frames
    out["frame_ms"] = wp.get_event_elapsed_time(a, b) / frames if r.is_cuda else out["frame_wall_ms"]
    lat = []
    for i in range(frames):
        t = time.perf_counter()
        draw(i)
        wp.synchronize_device(r.device)
        lat.append((time.perf_counter() - t) * 1e3)
    lat.sort()
    out["latency_ms"] = statistics.median(lat)
    out["latency_p95_ms"] = lat[min(len(lat) - 1, math.ceil(0.95 * len(lat)) - 1)]
    return out


def measure(r: Renderer, label: str, fov: Foveation, frames: int = 30, warmup: int = 5, gaze=None, fixate=None,
            draw=None) -> dict:
    """One setting on renderer r (its foveation is set to `fov` and left there). draw(i, profile)
    renders frame i of a run (default: the same head, gaze and fixation every frame)."""
    r.set_foveation(fov)
    rays, fovj = _rays(r, gaze, fixate)
    if draw is None:
        def draw(i, profile=False):
            return r.render(gaze=gaze, fixate=fixate, profile=profile)
    for i in range(warmup):
        draw(i)
    prof = [draw(i, profile=True).timings_ms for i in range(max(3, frames // 2))]
    passes = {k: statistics.median(t[k] for t in prof) for k in prof[0]}
    row = {"label": label, "foveated": fov.enabled, "ratio": fovj["ratio"], "requested_ratio": fovj.get("requested_ratio"),
           "alpha": fovj["alpha"], "blur": fovj["blur"], "buffer": fovj["buffer"],
           "inset_px": fovj["inset"]["radius_px"] if fov.enabled else None, "rays": rays, "passes_ms": passes}
    row.update(_timed(r, frames, draw))
    row["fps"] = 1e3 / row["frame_ms"]
    return row


def motion_sources(r: Renderer):
    """(head path, gaze trace): the pan path around the renderer's head (or the origin, looking down
    -z) and a saccade trace (fixations, saccades and smooth pursuit) as long as the path."""
    from fovray.display.camera import HeadPose
    from fovray.motion.gaze import saccade_trace
    from fovray.motion.paths import builtin_path

    base = r.head or HeadPose(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]))
    path = builtin_path("pan", base)
    return path, saccade_trace(seed=1, duration=path.duration, vfov_deg=r.vfov_deg, width=r.width, height=r.height)


def motion_poses(r: Renderer, n: int, start: int = 0) -> tuple[list, list]:
    """(heads, gazes) of frames start .. start + n - 1 at 90 Hz along motion_sources' head path and
    gaze trace (wrapping at the path's end), precomputed so that timing sees only the frames."""
    path, trace = motion_sources(r)
    ts = [((start + i) / 90.0) % path.duration for i in range(n)]
    return [path.at(t) for t in ts], [trace.at(t) for t in ts]


def measure_moving(r: Renderer, label: str, fov: Foveation, frames: int = 30, warmup: int = 5) -> dict:
    """measure() with the head and the gaze moving every frame at 90 Hz (motion_poses)."""
    heads, gazes = motion_poses(r, max(warmup, frames, 3))

    def draw(i, profile=False):
        return r.render(head=heads[i], gaze=gazes[i], profile=profile)

    return measure(r, label, fov, frames, warmup, draw=draw)


def measure_still_along(r: Renderer, label: str, fov: Foveation, frames: int = 30, warmup: int = 5,
                        poses: int = 5) -> dict:
    """measure_moving's view-matched baseline: measure() with the head and gaze held still at each
    of `poses` poses spread over the frames measure_moving draws, their frame ms averaged. A moving
    head sees other views than a still one; this separates what the views cost from what moving
    between them does."""
    heads, gazes = motion_poses(r, max(warmup, frames, 3))
    rows = []
    for k in range(poses):
        head, gaze = heads[k * len(heads) // poses], gazes[k * len(heads) // poses]

        def draw(i, profile=False, head=head, gaze=gaze):
            return r.render(head=head, gaze=gaze, profile=profile)

        rows.append(measure(r, label, fov, frames, warmup, draw=draw))
    return {"frame_ms": statistics.fmean(x["frame_ms"] for x in rows),
            "passes_ms": {p: statistics.fmean(x["passes_ms"][p] for x in rows) for p in rows[0]["passes_ms"]},
            "poses": poses}


def relate(rows: list[dict]) -> list[dict]:
    """Speedup over the full-resolution row, ideal (1 / ratio), share of ideal, rays over full's."""
    base = next((x for x in rows if not x["foveated"]), None)
    if base is None:
        return rows
    for x in rows:
        x["speedup"] = base["frame_ms"] / x["frame_ms"]
        x["ideal"] = 1.0 / x["ratio"]
        x["share_of_ideal"] = x["speedup"] / x["ideal"]
        p, bp = x["rays"].get("primary"), base["rays"].get("primary")
        x["ray_fraction"] = p / bp if p is not None and bp else None
    return rows


def settings(ratios=(0.25, 0.1), **fov) -> list[tuple[str, Foveation]]:
    """Full resolution, then each ratio; every other foveation setting is Foveation()'s default."""
    base = Foveation(**fov)
    return [("full", replace(base, enabled=False))] + [(f"ratio {q:g}", replace(base, ratio=q)) for q in ratios]


def uniform_equivalent(r: Renderer, row: dict, frames: int, warmup: int, **kw) -> dict | None:
    """A Cartesian frame with the foveated row's primary rays spread uniformly over the display:
    its time against the foveated frame's separates where log-polar rays go from how many."""
    if not row["foveated"] or not row.get("ray_fraction"):
        return None
    s = math.sqrt(row["ray_fraction"])
    w, h = max(8, round(r.width * s)), max(8, round(r.height * s))
    other = make_renderer(r.scene, width=w, height=h, vfov_deg=r.vfov_deg, ipd=r.ipd, device=r.device,
                          foveation=Foveation(enabled=False), **kw)
    if r.head is not None:
        other.set_head(r.head)
    u = measure(other, "uniform", Foveation(enabled=False), frames, warmup)
    return {"size": [w, h], "frame_ms": u["frame_ms"], "passes_ms": u["passes_ms"]}


def line(x: dict) -> str:
    p = " ".join(f"{k} {v:.3f}" for k, v in x["passes_ms"].items() if k != "frame")
    rays = x["rays"].get("primary")
    rays = f"{rays / 1e6:.3f}M" if rays is not None else "-"
    extra = (f" speedup {x['speedup']:.2f}x share {x['share_of_ideal']:.2f}" if "speedup" in x else "")
    return (f"  {x['label']:<14} buf {x['buffer'][0]}x{x['buffer'][1]:<5} rays {rays:>6} | {p} | "
            f"frame {x['frame_ms']:.3f} ms (wall {x['frame_wall_ms']:.3f}, latency {x['latency_ms']:.3f}){extra}")
