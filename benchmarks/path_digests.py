"""Digests of a few small CPU path-traced frames, to check that a change to the path tracer's
kernels (render/path*.py, bsdf.py) that keeps its arithmetic keeps every bit of its frames.

    PYTHONPATH=src:tests python benchmarks/path_digests.py > before.txt   # on the old tree
    PYTHONPATH=src:tests python benchmarks/path_digests.py > after.txt    # then diff the two

Cases: the Cornell box (an emitter picked by power), the grey-white and living rooms (textures,
many materials) at bounces 0, 1 and 2 (Russian roulette from the third vertex: bounces 3), the
denoiser on and off; and an analytic scene that holds what the shared ones lack: point, spot and
directional lights, an environment map, a metal, a normal map and a metallic-roughness texture.
Three frames each (each a new sample index). A line hashes each frame's linear colour, its
image and its rays (sha256, first 12 hex digits). Scenes missing from ../shared are skipped.
`--save OUT.npz` keeps every frame's colour; `--max-diff OTHER.npz` prints the largest
difference to another run's (for a change that alters the arithmetic on purpose).
"""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path

import numpy as np

from fovray.render import Renderer
from fovray.scene import Environment, Light, Material, load_scene
from path_scenes import icosphere, make_scene, quad

SCENES = Path(__file__).resolve().parents[1] / ".." / "shared" / "scenes"
WIDTH = 40  # per eye
GAZES = ((0.45, 0.55), (0.52, 0.47), (0.5, 0.5))


def _digest(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:12]


def _analytic():
    """A metal sphere and a normal-mapped, MR-textured floor under every light kind and a sky map."""
    sv, si, suv = icosphere((0.0, 0.0, -3.0), 0.7)
    fv, fi, fuv = quad((0.0, -0.8, -3.0), (2.5, 0.0, 0.0), (0.0, 0.0, 2.5))
    tilt = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    normal = np.tile(np.append(0.5 + 0.5 * tilt, 1.0).astype(np.float32), (4, 4, 1))
    mr = np.tile(np.array([1.0, 0.6, 0.3, 1.0], np.float32), (4, 4, 1))
    floor = Material("floor", (0.7, 0.6, 0.5, 1.0), metallic=1.0, roughness=0.8)
    floor.normal_texture, floor.metallic_roughness_texture = 0, 1
    mats = [Material("metal", (0.9, 0.8, 0.6, 1.0), metallic=1.0, roughness=0.3), floor]
    lights = [Light("point", (2.0, 2.0, 2.0), position=(1.0, 1.0, -2.0)),
              Light("spot", (3.0, 3.0, 3.0), position=(-1.0, 1.5, -3.0), direction=(0.5, -1.0, 0.0),
                    inner_cone=0.3, outer_cone=0.6),
              Light("directional", (0.5, 0.5, 0.5), direction=(0.2, -1.0, -0.3))]
    s = make_scene([(sv, si, suv, 0), (fv, fi, fuv, 1)], mats, lights, textures=[normal, mr])
    y = np.linspace(0.0, 1.0, 8)[:, None, None]
    s.environment = Environment((1.0, 1.0, 1.0), np.broadcast_to(np.concatenate(
        [0.2 + 2.0 * (1.0 - y), 0.3 + y, 0.5 + 0 * y], 2), (8, 16, 3)).astype(np.float32).copy())
    return s


def cases():
    for name in ("cornell_box", "grey_white_room_wig42", "modern_living_room_wig42"):
        if (SCENES / name).is_dir():
            s = load_scene(SCENES / name)
            for b in (0, 1, 2, 3):
                yield f"{name} bounces={b}", s, dict(bounces=b)
            yield f"{name} bounces=2 no-denoise", s, dict(bounces=2, denoise=False)
    s = _analytic()
    for b in (0, 2, 3):
        yield f"analytic bounces={b}", s, dict(bounces=b)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--save")
    ap.add_argument("--max-diff")
    a = ap.parse_args()
    kept = {}
    for label, scene, kw in cases():
        r = Renderer(scene, width=WIDTH, device="cpu", notice=None, shading="path", **kw)
        for k, gaze in enumerate(GAZES):
            f = r.render(gaze=gaze)
            c = f.aov("color")
            kept[f"{label} {k}"] = c
            print(f"{label} frame {k}: color {_digest(c)} image {_digest(f.image)} rays {f.rays}", flush=True)
    if a.save:
        np.savez_compressed(a.save, **kept)
    if a.max_diff:
        other = np.load(a.max_diff)
        worst = max((float(np.nanmax(np.abs(other[k] - v))), k) for k, v in kept.items() if k in other)
        print(f"largest colour difference: {worst[0]:.3g} ({worst[1]})")


if __name__ == "__main__":
    main()
