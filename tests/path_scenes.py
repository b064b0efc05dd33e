"""Scenes with closed-form answers for the path tracer's tests (tests/render/test_path_*.py)."""

from __future__ import annotations

import numpy as np

from analytic_scenes import HEAD, make_scene, quad, renderer
from fovray.scene import Environment, Material


def icosphere(centre, radius: float, subdivisions: int = 2):
    """A convex polyhedron inscribed in the sphere, outward-facing triangles (UVs all zero)."""
    t = (1.0 + 5.0 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    verts = [np.asarray(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(subdivisions):
        cache, nf = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    vv = np.asarray(centre, float) + radius * np.array(verts)
    return vv, np.array(f), np.zeros((len(vv), 2))


def sphere_scene(material: Material, environment=None, lights=(), subdivisions: int = 2):
    """A sphere of radius 1 at (0, 0, -3) before HEAD (which sees it fill the middle of the view)."""
    v, i, uv = icosphere((0.0, 0.0, -3.0), 1.0, subdivisions)
    s = make_scene([(v, i, uv, 0)], [material], list(lights), camera=HEAD)
    s.environment = environment
    return s


def path_renderer(scene, size: int = 16, **kw):
    kw.setdefault("shading", "path")
    kw.setdefault("denoise", False)  # the oracles are the estimator's own radiance (the denoiser: test_denoise.py)
    return renderer(scene, size, size, **kw)


def uniform_environment(radiance=1.0) -> Environment:
    return Environment(radiance=(radiance, radiance, radiance))


__all__ = ["HEAD", "Material", "icosphere", "make_scene", "path_renderer", "quad", "sphere_scene", "uniform_environment"]
