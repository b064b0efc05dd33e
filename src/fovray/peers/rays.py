"""The peers' rays, in numpy: fovray's full-resolution primary rays, and the shadow rays from
their hits under fovray's normal and offset rules (so every peer traces the same rays)."""

from __future__ import annotations

import numpy as np


def camera_rays(renderer, head=None) -> tuple[np.ndarray, np.ndarray]:
    """Primary rays in display layout (H, 2W), flattened row-major: (N, 3) origins, (N, 3) directions."""
    W, H = renderer.width, renderer.height
    ys, xs = np.mgrid[0:H, 0:W].astype(np.float64) + 0.5
    origins, dirs = [], []
    for e in renderer.eyes_for(head):
        dirs.append(e.ray_direction(xs, ys))
        origins.append(np.broadcast_to(e.position, (H, W, 3)))
    o = np.concatenate(origins, axis=1).reshape(-1, 3).astype(np.float32)
    d = np.concatenate(dirs, axis=1).reshape(-1, 3).astype(np.float32)
    return np.ascontiguousarray(o), np.ascontiguousarray(d)


class ShadowRays:
    """From hits (triangle, barycentrics, t) to shadow rays, with fovray's normal and offset rules."""

    def __init__(self, renderer):
        s = renderer.scene
        self.vertices = s.vertices.astype(np.float32)
        self.indices = s.indices.astype(np.int64)
        self.normals = None if s.normals is None else s.normals.astype(np.float32)
        v0, v1, v2 = (self.vertices[self.indices[:, k]] for k in range(3))
        fn = np.cross(v1 - v0, v2 - v0)
        self.face_normals = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-30)
        self.eps, self.eps_floor = float(renderer.eps), float(renderer.eps_floor)
        self.max_t = float(renderer.max_t)
        self.lights = []
        for lt in s.lights:
            if lt.kind == "point":
                self.lights.append(("point", np.asarray(lt.position, np.float32)))
            else:
                d = -np.asarray(lt.direction, np.float64)
                self.lights.append(("directional", (d / np.linalg.norm(d)).astype(np.float32)))

    def build(self, origins, dirs, hit, prim, b1, b2, t):
        """-> (origins, directions, tmax) of every shadow ray, and the count per light."""
        o, d = origins[hit], dirs[hit]
        f = prim[hit].astype(np.int64)
        p = o + t[hit, None] * d
        ng = self.face_normals[f]
        ng = np.where((np.sum(ng * d, axis=1) > 0)[:, None], -ng, ng)  # facing the ray
        n = ng.copy()
        if self.normals is not None:
            idx = self.indices[f]
            u, v = b1[hit, None], b2[hit, None]  # weights of vertices 1 and 2 (Embree and Mitsuba alike)
            ns = (1.0 - u - v) * self.normals[idx[:, 0]] + u * self.normals[idx[:, 1]] + v * self.normals[idx[:, 2]]
            ln = np.linalg.norm(ns, axis=1, keepdims=True)
            good = ln[:, 0] > 1e-8
            n[good] = ns[good] / ln[good]
        n = np.where((np.sum(n * ng, axis=1) < 0)[:, None], -n, n).astype(np.float32)  # ng's side
        eps = (self.eps * (np.abs(p).max(axis=1) + t[hit]) + self.eps_floor)[:, None]
        so = (p + eps * ng).astype(np.float32)
        eps = eps[:, 0]
        out_o, out_d, out_t = [], [], []
        for kind, x in self.lights:
            if kind == "point":
                v = x[None, :] - so
                dist = np.linalg.norm(v, axis=1)
                to = v / np.maximum(dist, 1e-30)[:, None]
                tmax = dist - eps
                lit = dist > eps
            else:
                to = np.broadcast_to(x, so.shape)
                tmax = self.max_t - eps
                lit = np.ones(len(so), bool)
            keep = (np.sum(n * to, axis=1) > 0) & lit
            out_o.append(so[keep])
            out_d.append(to[keep])
            out_t.append(tmax[keep])
        cat = (lambda a, c: np.ascontiguousarray(np.concatenate(a).astype(np.float32).reshape(-1, c)))
        return cat(out_o, 3), cat(out_d, 3), np.ascontiguousarray(np.concatenate(out_t).astype(np.float32))
