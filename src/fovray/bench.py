"""Steady-state timing: full resolution and foveated settings in one run, on one renderer.

Per pass: the median over N profiled frames (CUDA events between passes). Per frame: N frames
replayed back to back (CUDA graph on the GPU) between two events, divided by N; that is the
number a headset's frame budget is compared with. `rays` is the primary rays traced over the full
frame's: below the ratio where texels fall off the display or under the foveal inset.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import replace

import warp as wp

from .render import PASS_NAMES, Foveation, Renderer


def _frame_ms(renderer: Renderer, frames: int, gaze, fixate=None) -> float:
    if renderer.is_cuda:
        start, end = wp.Event(renderer.device, enable_timing=True), wp.Event(renderer.device, enable_timing=True)
        wp.record_event(start)
        for _ in range(frames):
            renderer.render(gaze=gaze, fixate=fixate)
        wp.record_event(end)
        wp.synchronize_event(end)
        return wp.get_event_elapsed_time(start, end) / frames
    t = time.perf_counter()
    for _ in range(frames):
        renderer.render(gaze=gaze, fixate=fixate)
    wp.synchronize_device(renderer.device)
    return (time.perf_counter() - t) * 1e3 / frames


def bench_settings(renderer: Renderer, settings: list[tuple[str, Foveation]], frames: int = 20,
                   warmup: int = 3, gaze=None, fixate=None) -> list[dict]:
    """Time each (label, Foveation); the first with enabled=False is the full-resolution baseline.
    `gaze` / `fixate` are as for Renderer.render."""
    rows = []
    for label, fov in settings:
        renderer.set_foveation(fov)
        frame = renderer.render(gaze=gaze, fixate=fixate)
        rays = frame.rays  # counted from what the frame wrote, after it: the frame pays nothing
        fovj = frame.to_json()["foveation"]
        for _ in range(warmup):
            renderer.render(gaze=gaze, fixate=fixate)
        profiled = [renderer.render(gaze=gaze, fixate=fixate, profile=True) for _ in range(max(1, frames // 2))]
        passes = {p: statistics.median(f.timings_ms[p] for f in profiled) for p in PASS_NAMES
                  if p in profiled[0].timings_ms}
        ms = _frame_ms(renderer, frames, gaze, fixate)
        rows.append({
            "label": label,
            "foveated": fov.enabled,
            "ratio": fovj["ratio"],
            "alpha": fovj["alpha"],
            "buffer": fovj["buffer"],
            "blur": fovj["blur"],
            "inset_px": fovj["inset"]["radius_px"] if fov.enabled else None,
            "passes_ms": passes,
            "passes_sum_ms": sum(passes.values()),  # the profiled frame's, pass by pass
            "frame_ms": ms,
            "fps": 1e3 / ms,
            "rays": rays,
            "mrays_per_s": (rays["primary"] + rays["shadow"]) / ms / 1e3,
        })
    budget = renderer.headset.budget_ms if renderer.headset is not None else None
    base = next((r for r in rows if not r["foveated"]), None)
    for r in rows:
        r["budget_ms"] = budget  # 1000 / the headset's refresh rate
        r["headroom_ms"] = None if budget is None else budget - r["frame_ms"]
        if base is not None:
            r["speedup"] = base["frame_ms"] / r["frame_ms"]
            r["ideal"] = 1.0 / r["ratio"]
            r["share_of_ideal"] = r["speedup"] / r["ideal"]
            r["ray_fraction"] = r["rays"]["primary"] / max(1, base["rays"]["primary"])
    return rows


def uniform_equivalent(renderer: Renderer, rows: list[dict], frames: int, warmup: int) -> None:
    """Diagnostic: for each foveated row, time a full-resolution (Cartesian) frame with the same
    number of primary rays, spread uniformly. Its time over the foveated frame's separates the
    cost of *where* log-polar rays go (incoherence, fovea oversampling) from how many there are."""
    for r in rows:
        if not r["foveated"]:
            continue
        s = math.sqrt(r["ray_fraction"])
        w, h = max(8, round(renderer.width * s)), max(8, round(renderer.height * s))
        other = Renderer(renderer.scene, width=w, height=h, vfov_deg=renderer.vfov_deg, ipd=renderer.ipd,
                         device=renderer.device, bvh=renderer.bvh["builder"], bvh_leaf=renderer.bvh["leaf_size"],
                         fused=renderer.launch.fused, max_registers=renderer.launch.max_registers, notice=None,
                         foveation=Foveation(enabled=False), shading=renderer.shading, bounces=renderer.bounces)
        other.set_head(renderer.head)
        for _ in range(warmup):
            other.render()
        frame = other.render(profile=True)
        r["uniform_equivalent"] = {"size": [w, h], "frame_ms": _frame_ms(other, frames, None),
                                   "passes_ms": frame.timings_ms}


def default_settings(fov: Foveation, ratios: list[float] | None) -> list[tuple[str, Foveation]]:
    settings = [("full", replace(fov, enabled=False))]
    for ratio in ratios or [fov.ratio]:
        settings.append((f"ratio {ratio:g}", replace(fov, enabled=True, ratio=ratio, buffer=None)))
    return settings
