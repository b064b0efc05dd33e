"""A minute's check that every frame configuration runs on the GPU before the timed groups:
direct, TAA with and without the buffer accumulation, path with its denoiser, automatic
exposure, each captured as a CUDA graph and replayed; prints each frame's mean and rays.

    python benchmarks/gpu_smoke.py [--device cuda] [--width 256]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fovray.display.transform import DisplaySettings
from fovray.render import Renderer
from fovray.render.taa import TaaSettings
from fovray.scene import default_scene

CONFIGS = {
    "direct": {},
    "taa (buffer accumulation)": {"taa": True},
    "taa (display only)": {"taa": True, "taa_settings": TaaSettings(accumulate=False)},
    "path + denoise": {"shading": "path"},
    "path raw": {"shading": "path", "denoise": False},
    "auto exposure": {"display": DisplaySettings(auto=True)},
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--width", type=int, default=256)
    a = ap.parse_args()
    scene = default_scene()
    for label, kw in CONFIGS.items():
        t0 = time.perf_counter()
        r = Renderer(scene, width=a.width, device=a.device, notice=None, **kw)
        for i in range(6):  # capture, then replays with a moving gaze
            f = r.render(gaze=(0.5 + 0.01 * i, 0.5))
        img = np.asarray(f.image, np.float64)
        ok = np.isfinite(img).all() and img.std() > 1.0
        print(f"{label:<28} {'ok' if ok else 'BAD'} mean {img.mean():6.1f} std {img.std():5.1f} rays {f.rays} "
              f"passes {','.join(r.pass_names)} ({time.perf_counter() - t0:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
