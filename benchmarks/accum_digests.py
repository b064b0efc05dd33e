"""Digests of a few small CPU frames through the buffer accumulation, to check that a change to
render/accumulate.py's kernel that keeps its arithmetic keeps every bit of its output.

    PYTHONPATH=src:tests python benchmarks/accum_digests.py > before.txt   # on the old tree
    PYTHONPATH=src:tests python benchmarks/accum_digests.py > after.txt    # then diff the two

Cases: direct shading with TAA (the accumulation) on a checker wall under a head that moves and
a gaze that saccades (and a box in front of it: disocclusions), with the cell clip everywhere and
with the bilinear history and no resample; and the path tracer and direct shading with the
denoiser (demodulated history, warm-up) under the moving head. Each frame's line hashes the image and all four history
buffers the frame wrote (sha256 of their bytes, first 12 hex digits).
With `--max-diff OTHER.npz` / `--save OUT.npz` the last frame's buffers are kept, and the largest
difference to another run's is printed (for a change that alters the arithmetic on purpose).
`--device cuda` renders them on the GPU (run it on both trees of an A/B there: the CPU's digests
say nothing of the GPU's bits).
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

from analytic_scenes import checker_texture, grey, make_scene, quad, renderer
from fovray.display.camera import HeadPose
from fovray.render import Foveation
from fovray.render.accumulate import HISTORY_NAMES, AccumulationSettings
from fovray.render.taa import TaaSettings
from fovray.scene import Light, Material


def _wall():
    v, i, uv = quad((0.0, 0.0, -4.0), (3.0, 0, 0), (0, 3.0, 0))
    bv, bi, buv = quad((0.3, 0.0, -2.0), (0.6, 0, 0), (0, 0.6, 0))
    return make_scene([(v, i, uv * 6.0, 0), (bv, bi, buv, 1)],
                      [Material("checker", (1, 1, 1, 1), texture=0), grey("white", 0.8)],
                      [Light("directional", (1.0, 1.0, 1.0), direction=(0.2, 0.1, -1.0))],
                      textures=[checker_texture(16)])


def _head(x):
    p = np.array([x, 0.05 * x, 0.0])
    return HeadPose(p, p + np.array([0.1 * x, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))


def _digest(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:12]


def _frames(r, frames, move=None):
    out = []
    for i in range(frames):
        if move is not None:
            move(i)
        f = r.render(head=_head(0.03 * i), gaze=(0.45 + 0.04 * (i % 3), 0.5 - 0.02 * i))
        k = 1 - r.ctx.frame.parity
        bufs = {n: r.read_buffer(f"{n}_{k}").numpy().copy() for n in HISTORY_NAMES}
        out.append((_digest(f.image), {n: _digest(b) for n, b in bufs.items()}, np.asarray(f.image), bufs))
    return out


def cases(device="cpu"):
    s = _wall()
    fov = Foveation(ratio=0.35)

    def r(w, h, **kw):
        return renderer(s, w, h, device=device, **kw)

    yield "direct taa", _frames(r(72, 56, foveation=fov, taa=True), 6)
    yield "direct taa cell_clip everywhere", _frames(r(
        64, 48, foveation=fov, taa=True, accumulation=AccumulationSettings(cell_clip="everywhere")), 4)
    yield "direct taa bilinear, no resample", _frames(r(
        64, 48, foveation=fov, taa=True, accumulation=AccumulationSettings(sharp_history=False, resample=False)), 4)
    yield "path denoised", _frames(r(64, 48, foveation=fov, shading="path", bounces=1), 4)
    yield "direct denoised", _frames(r(64, 48, foveation=Foveation(ratio=0.5), taa=True, denoise=True), 3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--save")
    ap.add_argument("--max-diff")
    ap.add_argument("--device", default="cpu")
    a = ap.parse_args()
    kept = {}
    for name, frames in cases(a.device):
        for i, (img, bufs, image, arrays) in enumerate(frames):
            print(f"{name} frame {i}: image {img} " + " ".join(f"{n[6:]} {d}" for n, d in bufs.items()), flush=True)
        kept[f"{name}/image"] = frames[-1][2]
        kept.update({f"{name}/{n}": b for n, b in frames[-1][3].items()})
    if a.save:
        np.savez(a.save, **kept)
    if a.max_diff:
        other = np.load(a.max_diff)
        for key, v in kept.items():
            d = np.abs(np.asarray(v, np.float64) - np.asarray(other[key], np.float64))
            print(f"{key}: largest difference {d.max():.3g}")


if __name__ == "__main__":
    main()
