"""The one clip loop: frames along a head path with a gaze over time (`fovray video`, the motion
sweep, the motion benchmarks)."""

from __future__ import annotations

import time


def render_clip(renderer, path, gaze, times, settings: dict | None, each, before=None) -> None:
    """Render one clip along `path` (a HeadPath) with `gaze` (anything with render_kwargs(t)) at
    `times` (seconds) under `settings` (what Renderer.settings takes; None or {}: as it is).
    `each(i, frame, image, ms)` sees every frame; ms is the profiled frame time.

    A first frame at times[0], in a settings block of its own, loads the kernels and is not part
    of the clip; the clip's own block then starts its TAA history, jitter sequence and sample
    seeds afresh, so no clip depends on what the renderer drew before it.

    `before(i, t)`, if given, runs before frame i is drawn (i = -1: the first, compiling frame):
    the scene's own motion, e.g. `renderer.dscene.set_vertices` (tests/moving_box.py)."""
    settings = settings or {}
    before = before or (lambda i, t: None)
    with renderer.settings(**settings):
        before(-1, float(times[0]))
        _frame(renderer, path, gaze, float(times[0]))  # compiles; its history goes with the block
    with renderer.settings(**settings):
        renderer.reset_history()
        for i, t in enumerate(times):
            before(i, float(t))
            each(i, *_frame(renderer, path, gaze, float(t)))


def _frame(renderer, path, gaze, t: float):
    start = time.perf_counter()
    frame = renderer.render(head=path.at(t), profile=True, **gaze.render_kwargs(t))
    image = frame.image
    wall = (time.perf_counter() - start) * 1e3
    return frame, image, float(frame.timings_ms.get("frame", wall))
