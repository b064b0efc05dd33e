"""The log-polar buffer's a-trous passes (DenoiseSettings.buffer_iterations) scored as issue 30
scores the path frame: JOD and PSNR against the converged full-resolution reference, per scene.

For each scene one reference is drawn (full resolution, REF_SPP samples a pixel), then the
full-resolution denoised frame and the foveated frame (ratio, alpha mar, denoised) at each pass
count, each after HISTORY frames at a still head and gaze, as `fovray sweep --history` does. The
reference is rendered once and shared, so the pass counts differ by nothing but the filter: the
comparison `fovray sweep --denoise-buffer-iterations N` would make twice over, at half the cost.

    PYTHONPATH=src python benchmarks/buffer_passes_quality.py OUT.json SCENE[,SCENE...] \
        --preset quest3 --iterations 5,4,3 --device cuda
    PYTHONPATH=src python benchmarks/buffer_passes_quality.py /tmp/bp.json ../shared/scenes/spot_cow \
        --width 96 --ref-spp 4 --history 1 --metrics psnr     # a rehearsal on the CPU
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path


def renderer(scene, a, n: int | None):
    from fovray.render import Foveation, Renderer
    from fovray.render.denoise import DenoiseSettings

    return Renderer(scene, width=a.width, preset=a.preset, device=a.device, notice=None, shading="path",
                    bounces=a.bounces, foveation=Foveation(ratio=a.ratio, alpha="mar"),
                    denoise_settings=DenoiseSettings(buffer_iterations=n))


def one_scene(path: str, a, metrics: tuple[str, ...]) -> dict:
    import numpy as np

    from fovray.scene import load_scene
    from fovray.sweep import DEFAULT_BINS, DEFAULT_FOVEA_DEG
    from fovray.sweep.measure import Reference
    from fovray.sweep.tasks import compared_frame, converged_image

    t0 = time.perf_counter()
    scene = load_scene(path)
    r = renderer(scene, a, None)
    gaze_px = r.gaze_pixels(r.eyes_for(), a.gaze)
    gaze = [(float(x) / r.width, float(y) / r.height) for x, y in gaze_px]
    fov = r.foveation
    with r.settings(foveation=replace(fov, enabled=False)):
        full = compared_frame(r, a.history, gaze)
        full_image = np.array(full.image)  # before the next frame overwrites it
        full_gaze, full_fov = [tuple(map(float, g)) for g in full.gaze_px], [(e.hfov_deg, e.vfov_deg) for e in full.eyes]
        ref_image, _ = converged_image(r, a.ref_spp, a.history, gaze, full_image)
    ref = Reference(ref_image, full_gaze, full_fov, DEFAULT_FOVEA_DEG, DEFAULT_BINS)
    rows = [{"label": "full", **ref.compare(full_image, metrics)[0]}]
    for n in a.iterations:
        rn = r if n is None else renderer(scene, a, n)
        frame = compared_frame(rn, a.history, gaze)
        rows.append({"label": f"{a.ratio:g} buffer_iterations={n or 'default'}",
                     **ref.compare(np.array(frame.image), metrics)[0]})
    return {"scene": path, "display": [r.width, r.height], "seconds": time.perf_counter() - t0, "rows": rows}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path, help="the JSON written after every scene")
    p.add_argument("scenes", help="scene folders, comma-separated")
    p.add_argument("--preset", default="quest3")
    p.add_argument("--width", type=int, default=None, help="per eye (default: the preset's)")
    p.add_argument("--ratio", type=float, default=0.25)
    p.add_argument("--iterations", default="default,4,3",
                   help="buffer passes to compare, comma-separated; 'default' is DenoiseSettings' own (5)")
    p.add_argument("--bounces", type=int, default=2)
    p.add_argument("--ref-spp", type=int, default=256)
    p.add_argument("--history", type=int, default=8)
    p.add_argument("--metrics", default="psnr,jod")
    p.add_argument("--gaze", default=None, metavar="X,Y",
                   help="normalised gaze, both eyes (default: the scene's). The object scenes' objects lie "
                        "inside the inset at theirs, so the buffer holds no surface there: 0.2,0.5 puts them "
                        "in the periphery")
    p.add_argument("--device", default="cpu")
    a = p.parse_args(argv)
    a.gaze = None if a.gaze is None else tuple(float(v) for v in a.gaze.split(","))
    a.iterations = [None if v == "default" else int(v) for v in a.iterations.split(",")]
    metrics = tuple(a.metrics.split(","))
    result = {"what": __doc__.splitlines()[0], "preset": a.preset, "ratio": a.ratio, "ref_spp": a.ref_spp,
              "gaze": a.gaze,
              "history": a.history, "bounces": a.bounces, "metrics": list(metrics), "scenes": []}
    for path in a.scenes.split(","):
        s = one_scene(path, a, metrics)
        result["scenes"].append(s)
        for row in s["rows"]:
            print(f"{Path(path).name:28s} {row['label']:34s} " + "  ".join(
                f"{k} {row[k]:.3f}" for k in ("jod", "psnr") if row.get(k) is not None), flush=True)
        tmp = a.out.with_suffix(".tmp")
        tmp.write_text(json.dumps(result, indent=1, default=float))
        os.replace(tmp, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
