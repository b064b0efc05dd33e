"""fovray's path tracer against Mitsuba 3's `path` integrator on the shared Cornell box.

Both render the same camera (the scene's), the same point light (W/sr), Lambertian BSDFs with
the same albedos (fovray's materials with specular 0: base / pi, Mitsuba's `diffuse`), at the
same depth (fovray --bounces B is Mitsuba max_depth B + 2: the camera segment and the light's),
full resolution, no foveation, no tone mapping: linear colour, box-filtered over each pixel.
Reported: relative RMSE (|a - b| / |b| over the pixels) overall and over the pixels lit only by
bounces, beside its noise floor (what the two renderers' noise alone gives: each renders two
independent halves of its samples) (no direct light: fovray's bounces=0 frame is 0 there), the ratio of the means, and the
least-squares scale between the two (the "radiometric factor", 1 when the conventions agree).

    python benchmarks/mitsuba_agreement.py [--size 64] [--spp 256] [--bounces 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SCENE = Path(__file__).resolve().parents[1].parent / "shared" / "scenes" / "cornell_box"  # ../shared beside the repo


def fovray_halves(scene, size: int, spp: int, bounces: int) -> tuple[np.ndarray, np.ndarray]:
    """Two independent estimates of spp / 2 samples each: the means of the first and the second half
    of an even number of frames of at most the renderer's 1024 spp (a frame's sample indices follow
    the frame number, so every frame has its own samples)."""
    from fovray.render import Foveation, Renderer

    frames = 2 * -(-spp // 2048)
    r = Renderer(scene, width=size, height=size, ipd=0.0, device="cpu", foveation=Foveation(enabled=False),
                 shading="path", bounces=bounces, spp=max(1, spp // frames), notice=None)
    # the left eye (ipd 0: the scene camera)
    imgs = [r.render().aov("color")[:, :size].astype(np.float64) for _ in range(frames)]
    return np.mean(imgs[: frames // 2], axis=0), np.mean(imgs[frames // 2:], axis=0)


def fovray_render(scene, size: int, spp: int, bounces: int) -> np.ndarray:
    return np.mean(fovray_halves(scene, size, spp, bounces), axis=0)


def lambertian(scene):
    """The scene with every material Lambertian: dielectric, no specular layer."""
    for m in scene.materials:
        if m.texture >= 0 or m.metallic != 0.0:
            raise SystemExit(f"material {m.name!r} has a texture or is metallic: the comparison needs constant albedos")
        m.specular = 0.0
    return scene


def mitsuba_render(scene, size: int, spp: int, bounces: int, seed: int = 0) -> np.ndarray:
    import mitsuba as mi

    mi.set_variant("scalar_rgb")  # the LLVM variants need a system LLVM that matches drjit's
    cam = scene.camera
    shapes = {}
    tmp = Path(tempfile.mkdtemp(prefix="fovray_mitsuba_"))
    for k, m in enumerate(scene.materials):
        tris = scene.indices[scene.tri_material == k]
        if len(tris) == 0:
            continue
        used, inv = np.unique(tris.ravel(), return_inverse=True)
        ply = tmp / f"mesh_{k}.ply"
        ply.write_text(_ply(scene.vertices[used], inv.reshape(-1, 3)))
        shapes[f"mesh_{k}"] = {"type": "ply", "filename": str(ply), "face_normals": True,
                               "bsdf": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {
                                   "type": "rgb", "value": list(map(float, m.base_color[:3]))}}}}
    lights = {f"light_{i}": {"type": "point", "position": list(map(float, lt.position)),
                             "intensity": {"type": "rgb", "value": list(map(float, lt.intensity))}}
              for i, lt in enumerate(scene.lights) if lt.kind == "point"}
    d = {"type": "scene",
         "integrator": {"type": "path", "max_depth": bounces + 2, "rr_depth": bounces + 100},
         "sensor": {"type": "perspective", "fov": float(cam.vfov_deg), "fov_axis": "y",
                    "to_world": mi.ScalarTransform4f().look_at(origin=list(cam.position), target=list(cam.target),
                                                               up=list(cam.up)),
                    "sampler": {"type": "independent", "sample_count": spp},
                    "film": {"type": "hdrfilm", "width": size, "height": size, "pixel_format": "rgb",
                             "rfilter": {"type": "box"}}},
         **shapes, **lights}
    return np.asarray(mi.render(mi.load_dict(d), spp=spp, seed=seed), np.float64)[..., :3]


def _ply(v, f) -> str:
    head = (f"ply\nformat ascii 1.0\nelement vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
            f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    return head + "".join(f"{a:.9g} {b:.9g} {c:.9g}\n" for a, b, c in v) + "".join(f"3 {a} {b} {c}\n" for a, b, c in f)


def rel_rmse(a, b, mask):
    return float(np.sqrt(np.sum((a[mask] - b[mask]) ** 2) / np.sum(b[mask] ** 2)))


def compare(fh, mh, bounce_lit) -> dict:
    """fh, mh: each renderer's two independent half estimates. The noise floor is the relative RMSE
    the two renderers' noise alone gives (a half's difference over 2 is the whole mean's error):
    a rel_rmse at the floor is agreement within noise."""
    f, m = np.mean(fh, axis=0), np.mean(mh, axis=0)
    noise2 = ((fh[0] - fh[1]) ** 2 + (mh[0] - mh[1]) ** 2) / 4
    every = np.ones(f.shape[:2], bool)
    out = {}
    for name, mask in (("all", every), ("bounce_lit", bounce_lit)):
        ok = mask[..., None] & (m > 1e-6)
        out[name] = {"pixels": int(mask.sum()), "rel_rmse": rel_rmse(f, m, mask),
                     "noise_floor": float(np.sqrt(np.sum(noise2[mask]) / np.sum(m[mask] ** 2))),
                     "mean_ratio": float(f[mask].mean() / m[mask].mean()) if mask.any() else None,
                     "median_ratio": float(np.median(f[ok] / m[ok])) if ok.any() else None}
    out["scale"] = float(np.sum(f * m) / np.sum(f * f))  # Mitsuba ~= scale x fovray
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--bounces", type=int, default=2)
    ap.add_argument("--scene", default=str(SCENE))
    ap.add_argument("--light-drop", type=float, default=0.0,
                    help="move the point lights this far (m) down from where the scene puts them (default 0: "
                         "1.5 mm under the ceiling, where half their power lands in a hot spot of a few cm^2 and "
                         "both estimators converge slowly)")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    from fovray.scene import load_scene

    scene = lambertian(load_scene(a.scene))
    for lt in scene.lights:
        if lt.position is not None:
            lt.position = tuple(np.asarray(lt.position) - a.light_drop * np.asarray(scene.up) / np.linalg.norm(scene.up))
    t0 = time.perf_counter()
    fh = fovray_halves(scene, a.size, a.spp, a.bounces)
    t1 = time.perf_counter()
    direct = fovray_render(scene, a.size, 16, 0)
    mh = [mitsuba_render(scene, a.size, max(1, a.spp // 2), a.bounces, seed) for seed in (0, 1)]
    t2 = time.perf_counter()
    res = compare(fh, mh, direct.max(axis=2) <= 0.0)
    res.update(size=a.size, spp=a.spp, bounces=a.bounces, mitsuba_max_depth=a.bounces + 2, light_drop=a.light_drop,
               fovray_s=round(t1 - t0, 2), mitsuba_s=round(t2 - t1, 2))
    print(f"Cornell box, {a.size}x{a.size}, {a.spp} spp, bounces {a.bounces} (Mitsuba max_depth {a.bounces + 2}), "
          f"light {a.light_drop:g} m below the scene's, CPU (Mitsuba scalar_rgb)")
    print(f"{'region':<12} {'pixels':>7} {'rel. RMSE':>10} {'noise floor':>12} {'mean ratio':>11} {'median ratio':>13}")
    for k in ("all", "bounce_lit"):
        r = res[k]
        mean = f"{r['mean_ratio']:.4f}" if r["mean_ratio"] is not None else "-"
        med = f"{r['median_ratio']:.4f}" if r["median_ratio"] is not None else "-"
        print(f"{k:<12} {r['pixels']:>7} {r['rel_rmse']:>10.4f} {r['noise_floor']:>12.4f} {mean:>11} {med:>13}")
    print(f"least-squares scale Mitsuba / fovray: {res['scale']:.4f}; fovray {res['fovray_s']} s, Mitsuba {res['mitsuba_s']} s")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
