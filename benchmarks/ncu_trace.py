"""The frames Nsight Compute profiles (benchmarks/gpu_session.py runs `ncu` on this script).

    python benchmarks/ncu_trace.py SCENES_DIR RATIO|full WARMUP_FRAMES [taa] [path] [preset=NAME]

The living room at Quest 3 size with the preset's field of view and Foveation()'s defaults at
RATIO (or the full-resolution frame), launched without a CUDA graph so that each pass is its own
kernel launch: WARMUP_FRAMES frames, then one more, which ncu picks with --launch-skip; `taa`
turns temporal anti-aliasing on (its pass is the kernel `temporal_aa`); `path` the path tracer
(2 bounces, its denoiser on: kernels `path_trace`, `accumulate_buffer`, `atrous_step`);
preset=varjo_xr4 another headset.
"""

import sys
from pathlib import Path

import warp as wp

from timing import make_renderer

from fovray.render import Foveation
from fovray.scene import load_scene

scenes_dir, which, warmup = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
fov = Foveation(enabled=False) if which == "full" else Foveation(ratio=float(which))
taa = "taa" in sys.argv[4:]
shading = "path" if "path" in sys.argv[4:] else "direct"
preset = next((a.split("=", 1)[1] for a in sys.argv[4:] if a.startswith("preset=")), "quest3")
r = make_renderer(load_scene(scenes_dir / "modern_living_room_wig42"), preset=preset, foveation=fov, use_graph=False,
                  taa=taa, shading=shading)
for _ in range(warmup + 1):
    r.render()
wp.synchronize_device(r.device)
print(f"ncu_trace: {warmup + 1} frames at {which}, buffer {r.render().sidecar()['foveation']['buffer']}", flush=True)
