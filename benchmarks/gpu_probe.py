"""Where the foveated frame's time goes when there are few rays: a diagnostic for BENCHMARKS.md.

    python benchmarks/gpu_probe.py SCENES_DIR OUT.json     # SIZE=64x64 FRAMES=2: a CPU rehearsal

All on the living room, Quest 3 per eye, the preset's field of view (96 deg).
(Kernel variants, BVH builders and leaf sizes are compared in gpu_batch.py.)
1. Cost against ray count: Cartesian frames at shrinking sizes. A fixed cost per launch shows as
   a floor as the ray count falls.
2. Coherence: the same number of rays all along one direction (one warp = one path through the
   BVH), spread at random over the field, and sorted into warp-sized squares. A floor that stays
   with coherent rays is launch-bound; one that goes is the divergent warps' tail.
"""

import json
import os
import statistics
import sys
from pathlib import Path

import numpy as np
import warp as wp

from timing import gpu_name, make_renderer

from fovray.render import Foveation
from fovray.scene import load_scene

scenes_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
frames = int(os.environ.get("FRAMES", "20"))
small = os.environ.get("SIZE")
W, H = (int(v) for v in small.split("x")) if small else (2064, 2208)
results = {"gpu": gpu_name(), "frames": frames}


def save():
    out.write_text(json.dumps(results, indent=1))


def timed(fn, n=frames):
    """Median ms of fn() over n runs, each between two events (CPU: wall clock)."""
    dev = wp.get_device()
    ts = []
    for _ in range(n):
        if dev.is_cuda:
            a, b = wp.Event(enable_timing=True), wp.Event(enable_timing=True)
            wp.record_event(a)
            fn()
            wp.record_event(b)
            wp.synchronize_event(b)
            ts.append(wp.get_event_elapsed_time(a, b))
        else:
            import time
            t = time.perf_counter()
            fn()
            wp.synchronize()
            ts.append((time.perf_counter() - t) * 1e3)
    return statistics.median(ts)


room = load_scene(scenes_dir / "modern_living_room_wig42")
fov = 96.0  # Quest 3's

ref = make_renderer(room, width=W, height=H, vfov_deg=fov, foveation=Foveation(enabled=False))
e = ref.eyes_for(None)[0]
with wp.ScopedDevice(ref.device):  # the renderer's BVH settings, on a mesh of our own
    points = wp.array(room.vertices.astype(np.float32), dtype=wp.vec3)
    indices = wp.array(room.indices.astype(np.int32).ravel(), dtype=wp.int32)
    mesh = wp.Mesh(points=points, indices=indices, bvh_constructor=ref.bvh["builder"], bvh_leaf_size=ref.bvh["leaf_size"])

# -- 1. cost against ray count ------------------------------------------------------------------
rows = []
for s in (1.0, 0.7, 0.5, 0.35, 0.25, 0.18, 0.12, 0.08):
    w, h = max(8, round(W * s)), max(8, round(H * s))
    r = make_renderer(room, width=w, height=h, vfov_deg=fov, foveation=Foveation(enabled=False))
    for _ in range(3):
        r.render()
    prof = [r.render(profile=True).timings_ms for _ in range(max(1, frames // 2))]
    p = {k: statistics.median(t[k] for t in prof) for k in prof[0]}
    rays = 2 * w * h
    rows.append({"size": [w, h], "rays": rays, **p})
    print(f"cartesian {w:5d}x{h:<5d} rays {rays / 1e6:6.3f} M  gbuffer {p['gbuffer']:.3f}  shade {p['shade']:.3f}  "
          f"inverse {p['inverse']:.3f} ms  primary {rays / p['gbuffer'] / 1e6:6.2f} Grays/s", flush=True)
results["cartesian_sweep"] = rows
save()


# -- 2. coherence ---------------------------------------------------------------------------------
@wp.kernel
def trace_rays(mesh: wp.uint64, origin: wp.vec3, dirs: wp.array(dtype=wp.vec3), coherent: int, max_t: float,
               out: wp.array(dtype=float)):
    i = wp.tid()
    d = dirs[0] if coherent != 0 else dirs[i]
    hit = wp.mesh_query_ray(mesh, origin, d, max_t)
    out[i] = wp.where(hit.result, hit.t, -1.0)


rng = np.random.default_rng(1)
rows = []
for n in sorted({min(k, 2 * W * H) for k in (1 << 14, 1 << 16, 1 << 18, 380_000, 1 << 20, 1 << 22, 2 * W * H)}):
    # rays through uniform random display points of the left eye (as a Cartesian frame's, unordered)
    # and the same rays sorted into display order (as a frame's warps see them)
    px = np.stack([rng.uniform(0, W, n), rng.uniform(0, H, n)], 1)
    t = np.sqrt(32 * W * H / n)  # a square of the display holding about one warp's points
    order = np.lexsort((np.floor(px[:, 0] / t), np.floor(px[:, 1] / t)))
    d = e.forward[None] * e.focal_px + (px[:, :1] - W / 2) * e.right[None] - (px[:, 1:] - H / 2) * e.up[None]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    row = {"rays": n}
    for name, dd, coh in (("coherent", d, 1), ("random", d, 0), ("sorted", d[order], 0)):
        dirs = wp.array(dd.astype(np.float32), dtype=wp.vec3)
        o = wp.zeros(n, dtype=float)
        fn = lambda: wp.launch(trace_rays, dim=n, inputs=[mesh.id, wp.vec3(*e.position), dirs, coh, ref.max_t], outputs=[o])  # noqa: E731
        fn()
        row[name] = timed(fn)
    rows.append(row)
    print(f"rays {n / 1e6:6.3f} M  coherent {row['coherent']:.3f}  random {row['random']:.3f}  sorted {row['sorted']:.3f} ms", flush=True)
results["coherence"] = rows
save()
