"""fovray against its peers on the same full-resolution rays, traversal only (fovray.peers).

    python benchmarks/gpu_peers.py SCENES_DIR OUT.json [PEER ...]     # default: warp mitsuba embree

The living room at Quest 3 size (2 x 2064 x 2208, the preset's field of view). First fovray's own
full-resolution frame through the public API (benchmarks/timing.py: G-buffer pass = primary rays,
shade pass = shadow rays and shading), then each peer (Mitsuba 3 takes `cuda_ad_rgb` on a CUDA
renderer). The Embree peer runs on this machine's CPU with fewer frames (it is the slow one).
Results are written after each peer. SIZE=64x64 FRAMES=2 rehearses it on the CPU.
"""

import json
import os
import sys
import time
from pathlib import Path

from timing import gpu_name, make_renderer, measure

from fovray.peers import make_peer, reference_hits, run_peer
from fovray.render import Foveation
from fovray.scene import load_scene

scenes_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
names = sys.argv[3:] or ["warp", "mitsuba", "embree"]
frames = int(os.environ.get("FRAMES", "10"))
room = load_scene(scenes_dir / "modern_living_room_wig42")
r = make_renderer(room, preset="quest3", foveation=Foveation(enabled=False))
full = measure(r, "full", Foveation(enabled=False), frames=max(frames, 10), warmup=5)
res = {"gpu": gpu_name(), "scene": room.name, "triangles": room.triangle_count, "display": f"2x{r.width}x{r.height}",
       "vfov_deg": r.vfov_deg, "device": r.device, "bvh": r.bvh, "fovray_full": full, "peers": []}
print(f"fovray full frame {full['frame_ms']:.3f} ms: {full['passes_ms']}, rays {full['rays']}", flush=True)
out.write_text(json.dumps(res, indent=1))
ref = reference_hits(r, None)
for name in names:
    t0 = time.perf_counter()
    peer = make_peer(name, r, sys.stdout)
    if peer is None:
        res.setdefault("skipped", []).append(name)
        continue
    n, w = (max(1, frames // 5), 1) if name == "embree" else (frames, 3)
    try:
        row = run_peer(peer, r, frames=n, warmup=w, reference=ref)
    except Exception as exc:  # one peer's failure must not lose the others'
        print(f"peer {name} failed: {type(exc).__name__}: {exc}", flush=True)
        res.setdefault("failed", {})[name] = f"{type(exc).__name__}: {exc}"[:500]
        continue
    finally:
        del peer
    row["seconds"] = round(time.perf_counter() - t0, 1)
    res["peers"].append(row)
    print(f"{row['package']}: primary {row['primary_ms']:.3f} ms (kernel {row['primary_kernel_ms']}), shadow "
          f"{row['shadow_ms']:.3f} ms (kernel {row['shadow_kernel_ms']}), rays {row['rays']}, agreement "
          f"{row['agreement']:.6f}, hit mismatch {row['hit_mismatch']:.2e}, depth rel err max {row['depth_rel_err_max']}, "
          f"shadow rays / fovray's {row['shadow_rays_vs_fovray']}, occluded {row['occluded_fraction']:.4f} ({row['seconds']} s)",
          flush=True)
    out.write_text(json.dumps(res, indent=1))
