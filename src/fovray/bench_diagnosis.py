"""`bench --diagnose`: which of issue 32's three causes takes the gap between a foveated frame and
its uniform twin (fovray.bench.add_uniform_twins), from the passes both already timed and one pair
of tiny frames.

  sparse rays    the trace passes' excess over the twin's per-ray cost, above the latency floor:
                 (T_fov - F_fov) - (T_twin - F_twin) * n_fov / n_twin
  display passes the passes that run per display pixel or per buffer texel whatever the rays
                 (fill, blur, exposure, inverse, TAA): their ms minus the twin's
  latency floor  F_fov - F_twin: the trace time of a tiny frame of this scene (FLOOR_WIDTH per eye)
                 foveated as the row is, minus that of its own uniform twin; what the layout adds to
                 the time that does not shrink with rays (the slowest warp's traversal)
  other          the gap in frame ms less the three: launches and synchronisation that the
                 profiled passes (synchronised after each) and the replayed frame do not share

T is the sum of the trace passes' medians, n the primary rays. A share is its ms over the gap.
"""

from __future__ import annotations

from dataclasses import replace

from .bench import measure, uniform_twin
from .errors import FovrayError
from .render import Foveation, Renderer

# the rest run per pixel or texel, not per ray
TRACE_PASSES = ("gbuffer", "gbuffer+shade", "shade", "path", "gbuffer+path", "path-wavefront")
FLOOR_WIDTH = 64  # per eye: about 9 k rays at a headset's aspect (issue 32's floor)
CAUSES = ("sparse_rays", "display_passes", "latency_floor")


def split_passes(passes: dict[str, float]) -> tuple[float, float]:
    """(trace ms, the other passes' ms) of a row's passes_ms."""
    trace = sum(v for k, v in passes.items() if k in TRACE_PASSES)
    return trace, sum(passes.values()) - trace


def floor_pair(renderer: Renderer, fov: Foveation, frames: int, warmup: int, gaze=None, fixate=None) -> dict:
    """Trace ms of a tiny frame foveated with `fov` and of its uniform twin, on this scene."""
    w = min(renderer.width, FLOOR_WIDTH)
    h = max(8, round(w * renderer.height / renderer.width))
    try:
        tiny = renderer.resized(w, h, fov)
    except FovrayError as e:  # a foveation too coarse for the tiny display: no floor, said why
        return {"size": [w, h], "error": str(e)}
    m = measure(tiny, frames, warmup, gaze, fixate)
    u = uniform_twin(tiny, fov, m["rays"]["primary"], frames, warmup, gaze, fixate)
    return {"size": [w, h], "foveated_trace_ms": split_passes(m["passes_ms"])[0],
            "uniform_trace_ms": split_passes(u["passes_ms"])[0], "rays": m["rays"]["primary"],
            "uniform_rays": u["rays"]["primary"]}


def attribute(row: dict, floor: dict) -> dict:
    """The gap between `row` (a bench row with its `uniform` twin) and its twin, cause by cause."""
    u = row["uniform"]
    gap = row["frame_ms"] - u["frame_ms"]
    t_fov, d_fov = split_passes(row["passes_ms"])
    t_twin, d_twin = split_passes(u["passes_ms"])
    scale = row["rays"]["primary"] / max(1, u["rays"]["primary"])  # the twin's rays match within a few %
    f_fov, f_twin = floor.get("foveated_trace_ms", 0.0), floor.get("uniform_trace_ms", 0.0)
    ms = {"latency_floor": f_fov - f_twin if "error" not in floor else 0.0,
          "display_passes": d_fov - d_twin}
    ms["sparse_rays"] = (t_fov - t_twin * scale) - ms["latency_floor"]
    ms["other"] = gap - sum(ms[c] for c in CAUSES)
    per_ray = {"foveated_ns": 1e6 * t_fov / max(1, row["rays"]["primary"]),
               "uniform_ns": 1e6 * t_twin / max(1, u["rays"]["primary"])}
    return {"gap_ms": gap, "ms": ms, "share": {k: (v / gap if gap else None) for k, v in ms.items()},
            "cause": max(CAUSES, key=lambda c: ms[c]) if gap > 0 else None,
            "trace_ms": {"foveated": t_fov, "uniform": t_twin}, "trace_per_ray": per_ray,
            "display_passes_ms": {"foveated": d_fov, "uniform": d_twin}, "floor": floor}


def diagnose(renderer: Renderer, rows: list[dict], settings: list[tuple[str, Foveation]], frames: int,
             warmup: int, gaze=None, fixate=None) -> None:
    """Add `diagnosis` to each foveated row that has its `uniform` twin."""
    for row, (_, fov) in zip(rows, settings):
        if row["foveated"] and "uniform" in row:
            row["diagnosis"] = attribute(row, floor_pair(renderer, replace(fov, enabled=True), frames, warmup,
                                                         gaze, fixate))


NAMES = {"sparse_rays": "(a) sparse rays", "display_passes": "(b) display-sized passes",
         "latency_floor": "(c) latency floor", "other": "    other"}


def format_diagnosis(rows: list[dict]) -> str:
    """The attribution table: per foveated row, each cause's ms and share of the gap."""
    lines = ["diagnosis: the gap between each foveated frame and its uniform twin, by cause",
             f"{'setting':<12} {'gap ms':>8} " + " ".join(f"{NAMES[c].strip():>26}" for c in (*CAUSES, "other"))
             + f"  {'takes it':<26} {'ns/ray fov':>10} {'ns/ray twin':>11} {'floor ms':>8}"]
    for r in rows:
        d = r.get("diagnosis")
        if d is None:
            continue

        def cell(c):
            share = d["share"][c]
            return f"{d['ms'][c]:8.3f} ms {'' if share is None else f'{100 * share:5.0f} %':>7}".rjust(26)

        floor = d["floor"]
        lines.append(f"{r['label']:<12} {d['gap_ms']:8.3f} " + " ".join(cell(c) for c in (*CAUSES, "other"))
                     + f"  {NAMES[d['cause']].strip() if d['cause'] else 'no gap':<26} "
                     f"{d['trace_per_ray']['foveated_ns']:10.2f} {d['trace_per_ray']['uniform_ns']:11.2f} "
                     + (f"{floor['uniform_trace_ms']:8.3f}" if "error" not in floor else f"{'-':>8}"))
        if "error" in floor:
            lines.append(f"{'':<12} no latency floor: {floor['error']}")
    return "\n".join(lines)
