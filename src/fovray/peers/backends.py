"""The peers themselves: each builds its structure once, then traces primary rays to hits and
shadow rays to an occlusion mask, with its rays resident in its own memory (see the package doc)."""

from __future__ import annotations

import time
from importlib import metadata

import numpy as np
import warp as wp

HINT = "pip install 'fovray[peers]'"


class _Peer:
    def kernel_ms(self):
        """The device's own time for the last query, where the peer reports one."""
        return None


class EmbreePeer(_Peer):
    """Embree on the CPU through embreex: its rays are numpy arrays, so upload is a no-op."""

    name = "embree"
    min_warmup = 1

    def __init__(self, renderer):
        from embreex import mesh_construction, rtcore_scene

        self.package = f"embreex {metadata.version('embreex')}"
        self.device = "cpu"
        t0 = time.perf_counter()
        self.scene = rtcore_scene.EmbreeScene()
        mesh_construction.TriangleMesh(self.scene, renderer.scene.vertices.astype(np.float32),
                                       renderer.scene.indices.astype(np.int32))
        # embreex commits the scene on the first query: build it now, so the build is not timed as a frame
        self.scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32))
        self.build_ms = (time.perf_counter() - t0) * 1e3

    def upload(self, o, d, tmax):
        return o, d, np.ascontiguousarray(tmax, dtype=np.float32)

    def intersect(self, rays):
        o, d, tmax = rays
        return self.scene.run(o, d, dists=tmax.copy(), output=1)

    def hits(self, res):
        hit = res["primID"] >= 0
        return hit, res["primID"], res["u"], res["v"], np.where(hit, res["tfar"], np.inf)

    def occluded(self, rays):
        o, d, tmax = rays
        if len(o) == 0:
            return np.zeros(0, np.int32)
        return self.scene.run(o, d, dists=tmax.copy(), query="OCCLUDED")

    def occluded_mask(self, res):
        return np.asarray(res) >= 0


class MitsubaPeer(_Peer):
    """Mitsuba 3: `cuda_ad_rgb` (OptiX) on a CUDA renderer, else `llvm_ad_rgb`. Rays are Dr.Jit arrays."""

    name = "mitsuba"
    min_warmup = 5  # Dr.Jit's kernels for freshly uploaded rays take a few launches to settle (measured)

    def __init__(self, renderer):
        import drjit as dr
        import mitsuba as mi

        self.dr, self.mi = dr, mi
        variants = (["cuda_ad_rgb"] if renderer.is_cuda else []) + ["llvm_ad_rgb"]
        errors = []
        for v in variants:
            try:
                mi.set_variant(v)
                mi.Float([1.0]).numpy()  # the JIT backend really runs
                break
            except Exception as exc:  # no CUDA / OptiX / libLLVM
                errors.append(f"{v}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}")
        else:
            raise RuntimeError("; ".join(errors))
        self.variant = mi.variant()
        self.device = "cuda" if self.variant.startswith("cuda") else "cpu"
        self.package = f"mitsuba {mi.__version__} ({self.variant})"
        s = renderer.scene
        t0 = time.perf_counter()
        mesh = mi.Mesh("fovray", vertex_count=len(s.vertices), face_count=len(s.indices),
                       has_vertex_normals=False, has_vertex_texcoords=False)
        params = mi.traverse(mesh)
        params["vertex_positions"] = mi.Float(s.vertices.astype(np.float32).ravel())
        params["faces"] = mi.UInt32(s.indices.astype(np.uint32).ravel())
        params.update()
        self.scene = mi.load_dict({"type": "scene", "mesh": mesh})
        self.build_ms = (time.perf_counter() - t0) * 1e3
        try:  # the device's own time per kernel (CUDA events inside Dr.Jit)
            dr.set_flag(dr.JitFlag.KernelHistory, True)
            dr.kernel_history()  # returns and clears
            self._history = True
        except Exception:  # an older Dr.Jit without it: wall clock only
            self._history = False
        self._kernel_ms = None

    def upload(self, o, d, tmax):
        mi, dr = self.mi, self.dr
        ray = mi.Ray3f(mi.Point3f(*(mi.Float(np.ascontiguousarray(o[:, k])) for k in range(3))),
                       mi.Vector3f(*(mi.Float(np.ascontiguousarray(d[:, k])) for k in range(3))))
        ray.maxt = mi.Float(np.ascontiguousarray(tmax, dtype=np.float32))
        dr.eval(ray)
        dr.sync_thread()
        return ray, len(o)

    def _start(self):
        if self._history:
            self.dr.kernel_history()

    def _stop(self):
        if self._history:
            ks = self.dr.kernel_history()
            times = [k.get("execution_time") for k in ks if k.get("execution_time") is not None]
            self._kernel_ms = float(sum(times)) if times else None

    def intersect(self, rays):
        self._start()
        pi = self.scene.ray_intersect_preliminary(rays[0], coherent=True)
        self.dr.eval(pi.t, pi.prim_index, pi.prim_uv)
        self.dr.sync_thread()
        self._stop()
        return pi

    def hits(self, pi):
        t = pi.t.numpy()
        hit = np.isfinite(t)
        return hit, pi.prim_index.numpy().astype(np.int64), pi.prim_uv.x.numpy(), pi.prim_uv.y.numpy(), \
            np.where(hit, t, np.inf)

    def occluded(self, rays):
        if rays[1] == 0:
            self._kernel_ms = None
            return None
        self._start()
        occ = self.scene.ray_test(rays[0], coherent=False)
        self.dr.eval(occ)
        self.dr.sync_thread()
        self._stop()
        return occ

    def occluded_mask(self, occ):
        return np.zeros(0, bool) if occ is None else occ.numpy().astype(bool)

    def kernel_ms(self):
        return self._kernel_ms


@wp.kernel
def _closest_hits(mesh: wp.uint64, o: wp.array(dtype=wp.vec3), d: wp.array(dtype=wp.vec3), tmax: wp.array(dtype=float),
                  t: wp.array(dtype=float), face: wp.array(dtype=wp.int32), b1: wp.array(dtype=float),
                  b2: wp.array(dtype=float)):
    i = wp.tid()
    h = wp.mesh_query_ray(mesh, o[i], d[i], tmax[i])
    if h.result:
        t[i] = h.t
        face[i] = h.face
        b1[i] = h.v  # Warp's u weights vertex 0, v vertex 1: the peers' (b1, b2) weight vertices 1 and 2
        b2[i] = 1.0 - h.u - h.v
    else:
        t[i] = wp.inf
        face[i] = -1
        b1[i] = 0.0
        b2[i] = 0.0


@wp.kernel
def _any_hits(mesh: wp.uint64, o: wp.array(dtype=wp.vec3), d: wp.array(dtype=wp.vec3), tmax: wp.array(dtype=float),
              occ: wp.array(dtype=wp.int32)):
    i = wp.tid()
    occ[i] = wp.where(wp.mesh_query_ray_anyhit(mesh, o[i], d[i], tmax[i]), 1, 0)


class WarpPeer(_Peer):
    """Warp's mesh_query_ray / _anyhit (fovray's own queries) on its own mesh, same BVH settings."""

    name = "warp"
    min_warmup = 2  # the first launch loads the module

    def __init__(self, renderer):
        s = renderer.scene
        self.device = renderer.device
        self.package = f"warp {wp.config.version} ({renderer.bvh['builder']} BVH)"
        t0 = time.perf_counter()
        with wp.ScopedDevice(self.device):
            self._points = wp.array(s.vertices.astype(np.float32), dtype=wp.vec3)
            self._indices = wp.array(s.indices.astype(np.int32).ravel(), dtype=wp.int32)
            self.mesh = wp.Mesh(points=self._points, indices=self._indices, bvh_constructor=renderer.bvh["builder"],
                                bvh_leaf_size=renderer.bvh["leaf_size"])
        wp.synchronize_device(self.device)
        self.build_ms = (time.perf_counter() - t0) * 1e3
        self._cuda = wp.get_device(self.device).is_cuda
        self._kernel_ms = None

    def upload(self, o, d, tmax):
        with wp.ScopedDevice(self.device):
            rays = (wp.array(o, dtype=wp.vec3), wp.array(d, dtype=wp.vec3), wp.array(np.ascontiguousarray(tmax, np.float32), dtype=float))
        wp.synchronize_device(self.device)
        return rays

    def _launch(self, kernel, rays, outs):
        n = rays[0].shape[0]
        if n == 0:
            self._kernel_ms = None
            return
        a = b = None
        if self._cuda:
            a, b = wp.Event(self.device, enable_timing=True), wp.Event(self.device, enable_timing=True)
            wp.record_event(a)
        wp.launch(kernel, dim=n, inputs=[self.mesh.id, *rays], outputs=outs, device=self.device)
        if self._cuda:
            wp.record_event(b)
        wp.synchronize_device(self.device)
        self._kernel_ms = wp.get_event_elapsed_time(a, b) if self._cuda else None

    def intersect(self, rays):
        n = rays[0].shape[0]
        with wp.ScopedDevice(self.device):
            outs = [wp.empty(n, dtype=float), wp.empty(n, dtype=wp.int32), wp.empty(n, dtype=float), wp.empty(n, dtype=float)]
        wp.synchronize_device(self.device)  # allocation is not traversal
        self._launch(_closest_hits, rays, outs)
        return outs

    def hits(self, outs):
        t, face, b1, b2 = (a.numpy() for a in outs)
        return np.isfinite(t), face.astype(np.int64), b1, b2, t

    def occluded(self, rays):
        occ = wp.empty(rays[0].shape[0], dtype=wp.int32, device=self.device)
        wp.synchronize_device(self.device)
        self._launch(_any_hits, rays, [occ])
        return occ

    def occluded_mask(self, occ):
        return occ.numpy().astype(bool)

    def kernel_ms(self):
        return self._kernel_ms


def make_peer(name: str, renderer, notice):
    cls = {"embree": EmbreePeer, "mitsuba": MitsubaPeer, "warp": WarpPeer}[name]
    pkg = {"embree": "embreex", "mitsuba": "mitsuba", "warp": "warp-lang"}[name]
    try:
        return cls(renderer)
    except ImportError:
        msg = f"{pkg} is not installed ({HINT})"
    except Exception as exc:  # a broken install or a backend that cannot run here
        first = str(exc).splitlines()[0] if str(exc) else ""
        msg = f"{pkg} cannot run here ({type(exc).__name__}: {first})"
    if notice is not None:
        print(f"fovray: peer {name} skipped: {msg}", file=notice)
    return None
