"""Steady-state timing: full resolution and foveated settings in one run, on one renderer.

Per pass: the median over N profiled frames (CUDA events between passes). Per frame: N frames
replayed back to back (CUDA graph on the GPU) in five runs of N/5 between two events each, the
median run's ms a frame; that is the number a headset's frame budget is compared with. (One run
of N let a single stall decide a row: run 15's Vision Pro-class twin at 0.1 read 2.34 ms a frame
against passes that summed to 0.67.) `rays` is the primary rays traced over the full
frame's: below the ratio where texels fall off the display or under the foveal inset.

A foveated row's uniform twin (add_uniform_twins) is a full-resolution frame of a display scaled
to the same number of primary rays, with every other setting the same (Renderer.resized): the
foveated frame's time over its twin's is what the log-polar layout costs beyond its ray count.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import replace

import warp as wp

from .render import PASS_NAMES, Foveation, Renderer
from .render.settings import hidden_mask


RUNS = 5  # timed runs a row's frames are split into; the median run counts


def _frame_ms(renderer: Renderer, frames: int, gaze, fixate=None) -> float:
    runs = max(1, min(RUNS, frames))
    sizes = [frames // runs + (1 if i < frames % runs else 0) for i in range(runs)]
    return statistics.median(_run_ms(renderer, n, gaze, fixate) for n in sizes)


def _run_ms(renderer: Renderer, frames: int, gaze, fixate=None) -> float:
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


def measure(renderer: Renderer, frames: int, warmup: int, gaze=None, fixate=None) -> dict:
    """One setting's numbers on `renderer` as it is: rays (counted from a frame, after it), the
    median of each pass over frames // 2 profiled frames, and the frame ms of `frames` in runs (_frame_ms)."""
    frame = renderer.render(gaze=gaze, fixate=fixate)
    rays = frame.rays  # counted from what the frame wrote, after it: the frame pays nothing
    fovj = frame.to_json()["foveation"]
    for _ in range(warmup):
        renderer.render(gaze=gaze, fixate=fixate)
    profiled = [renderer.render(gaze=gaze, fixate=fixate, profile=True) for _ in range(max(1, frames // 2))]
    passes = {p: statistics.median(f.timings_ms[p] for f in profiled) for p in PASS_NAMES
              if p in profiled[0].timings_ms}
    return {"foveation": fovj, "rays": rays, "passes_ms": passes, "passes_sum_ms": sum(passes.values()),
            "frame_ms": _frame_ms(renderer, frames, gaze, fixate)}


def bench_settings(renderer: Renderer, settings: list[tuple[str, Foveation]], frames: int = 20,
                   warmup: int = 3, gaze=None, fixate=None) -> list[dict]:
    """Time each (label, Foveation); the first with enabled=False is the full-resolution baseline.
    `gaze` / `fixate` are as for Renderer.render."""
    rows = []
    for label, fov in settings:
        renderer.set_foveation(fov)
        m = measure(renderer, frames, warmup, gaze, fixate)
        fovj, rays, ms = m["foveation"], m["rays"], m["frame_ms"]
        rows.append({
            "label": label,
            "foveated": fov.enabled,
            "ratio": fovj["ratio"],
            "alpha": fovj["alpha"],
            "buffer": fovj["buffer"],
            "blur": fovj["blur"],
            "inset_px": fovj["inset"]["radius_px"] if fov.enabled else None,
            "passes_ms": m["passes_ms"],
            "passes_sum_ms": m["passes_sum_ms"],  # the profiled frame's, pass by pass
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


def uniform_rays(renderer: Renderer, width: int, height: int) -> int:
    """Primary rays a full-resolution frame of width x height per eye traces with this renderer's
    headset: every display pixel of both eyes outside the hidden area."""
    mask = hidden_mask(renderer.headset, width, height) if renderer.hidden_pixels else None
    return 2 * width * height - (0 if mask is None else int(mask.sum()))


def twin_size(renderer: Renderer, primary: int) -> tuple[int, int]:
    """The size per eye, at this display's aspect (within a row), whose full-resolution frame traces the number of
    primary rays nearest `primary` (the hidden area, rasterised at each size, counted)."""
    w0, h0 = renderer.width, renderer.height
    full = uniform_rays(renderer, w0, h0)
    guess = w0 * math.sqrt(max(primary, 1) / max(full, 1))
    best = None
    for w in range(max(8, math.floor(guess) - 2), max(8, math.ceil(guess) + 2) + 1):
        for dh in (0, -1, 1):  # a row more or less than the aspect: a step of 2w rays, not 4w
            h = max(8, round(w * h0 / w0) + dh)
            err = abs(uniform_rays(renderer, w, h) - primary)
            if best is None or err < best[0]:
                best = (err, w, h)
    return best[1], best[2]


def uniform_twin(renderer: Renderer, fov: Foveation, primary: int, frames: int, warmup: int, gaze=None,
                 fixate=None) -> dict:
    """Time the full-resolution frame of `renderer`'s display scaled to `primary` rays: the twin of
    its frame with foveation `fov`."""
    w, h = twin_size(renderer, primary)
    twin = renderer.resized(w, h, replace(fov, enabled=False))
    m = measure(twin, frames, warmup, gaze, fixate)
    return {"size": [w, h], "vfov_deg": twin.vfov_deg, "preset": twin.preset, "hidden_pixels": twin.hidden_pixels,
            "rays": m["rays"], "ray_match": m["rays"]["primary"] / max(1, primary), "passes_ms": m["passes_ms"],
            "passes_sum_ms": m["passes_sum_ms"], "frame_ms": m["frame_ms"]}


def add_uniform_twins(renderer: Renderer, rows: list[dict], settings: list[tuple[str, Foveation]], frames: int,
                      warmup: int, gaze=None, fixate=None) -> None:
    """Beside each foveated row of bench_settings: `uniform` (its twin's numbers), `uniform_ms`
    and `overhead` (the row's frame ms over its twin's). `settings` are the rows' own."""
    for row, (_, fov) in zip(rows, settings):
        if not row["foveated"]:
            continue
        u = uniform_twin(renderer, fov, row["rays"]["primary"], frames, warmup, gaze, fixate)
        row["uniform"], row["uniform_ms"], row["overhead"] = u, u["frame_ms"], row["frame_ms"] / u["frame_ms"]


def default_settings(fov: Foveation, ratios: list[float] | None) -> list[tuple[str, Foveation]]:
    settings = [("full", replace(fov, enabled=False))]
    for ratio in ratios or [fov.ratio]:
        settings.append((f"ratio {ratio:g}", replace(fov, enabled=True, ratio=ratio, buffer=None)))
    return settings
