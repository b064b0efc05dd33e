"""The scene on the device: BVH, geometry, textures and lights, built once per renderer."""

from __future__ import annotations

import time

import numpy as np
import warp as wp

from ..errors import FovrayError
from . import textures
from .structs import ALPHA_BLEND, ALPHA_MASK, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, Geometry, Light, Lighting

BVH_CHOICES = ("auto", "sah", "median", "lbvh", "cubql")
MAX_LIGHTS = 255  # a texel's shadow-ray count is one byte


def check_scene_settings(scene, bvh: str, leaf: int | None) -> None:
    """What DeviceScene refuses, checked without a device (the Renderer asks before choosing one)."""
    if bvh not in BVH_CHOICES:
        raise FovrayError(f"bvh {bvh!r} is unknown: allowed {', '.join(BVH_CHOICES)}")
    if leaf is not None and not (isinstance(leaf, int) and not isinstance(leaf, bool) and 1 <= leaf <= 16):
        raise FovrayError(f"bvh_leaf {leaf!r} is not usable: allowed 1..16 triangles per leaf, or None (the builder's default)")
    if len(scene.lights) > MAX_LIGHTS:
        raise FovrayError(f"{len(scene.lights)} lights are not usable: allowed at most {MAX_LIGHTS}")


class DeviceScene:
    def __init__(self, scene, device: str, bvh: str = "auto", leaf: int | None = None,
                 ambient: float = 0.05, background=(0.02, 0.02, 0.025), head_position=None,
                 texture_lod: bool = True):
        check_scene_settings(scene, bvh, leaf)
        self.scene, self.device, self.texture_lod = scene, device, bool(texture_lod)
        self.ambient, self.background = float(ambient), tuple(float(c) for c in background)
        lo, hi = scene.bounds
        diag = float(np.linalg.norm(hi - lo)) or 1.0
        self.summary = {"path": scene.path, "name": scene.name, "triangles": scene.triangle_count,
                        "bounds": [lo.tolist(), hi.tolist()]}
        # Shadow-ray offset: relative to the hit point's magnitude and distance (about 250 float32
        # ulps: Warp's ray-triangle test is watertight but its hit point is not exact), with a
        # floor for hits at the origin.
        self.eps, self.eps_floor = 3e-5, 1e-6 * diag
        with wp.ScopedDevice(device):
            self._build_mesh(bvh, leaf)
            self.geometry = self._geometry()
            self.lights = self._lights()
            lit = Lighting()
            lit.mesh, lit.lights, lit.num_lights = self.mesh.id, self.lights, len(scene.lights)
            lit.ambient, lit.background = float(ambient), wp.vec3(*background)
            lit.eps, lit.eps_floor = self.eps, self.eps_floor
            lit.geometry = self.geometry
            self.lighting = lit
        self.set_reach(head_position)
        self._path_scene = None  # the path tracer's, built on first use

    def path_scene(self):
        """The path tracer's materials, emitters, environment (render/path_scene.py), built once."""
        if self._path_scene is None:
            from .path_scene import build_path_scene

            with wp.ScopedDevice(self.device):
                self._path_scene = build_path_scene(self.scene, self.background)
        return self._path_scene

    def _build_mesh(self, bvh: str, leaf: int | None) -> None:
        s = self.scene
        self._points = wp.array(s.vertices.astype(np.float32), dtype=wp.vec3)
        self._indices = wp.array(s.indices.astype(np.int32).ravel(), dtype=wp.int32)
        # cuBQL traverses faster than SAH on the GPU (BENCHMARKS.md); the CPU has SAH only
        choice = bvh if bvh != "auto" else ("cubql" if self.device.startswith("cuda") else "sah")
        t0 = time.perf_counter()
        try:
            self.mesh = wp.Mesh(points=self._points, indices=self._indices, bvh_constructor=choice, bvh_leaf_size=leaf)
        except RuntimeError as exc:
            if bvh != "auto":
                raise FovrayError(f"bvh {bvh!r} failed on {self.device}: {exc}") from None
            choice = "sah"
            self.mesh = wp.Mesh(points=self._points, indices=self._indices, bvh_constructor=choice, bvh_leaf_size=leaf)
        self.bvh = {"builder": choice, "leaf_size": leaf, "build_ms": round((time.perf_counter() - t0) * 1e3, 3)}

    def _geometry(self) -> Geometry:
        s, g = self.scene, Geometry()
        g.mesh, g.indices = self.mesh.id, self._indices
        g.has_normals = int(s.normals is not None)
        g.normals = wp.array(s.normals if s.normals is not None else np.zeros((1, 3)), dtype=wp.vec3)
        g.has_uvs = int(s.uvs is not None)
        g.uvs = wp.array(s.uvs if s.uvs is not None else np.zeros((1, 2)), dtype=wp.vec2)
        g.tri_material = wp.array(s.tri_material.astype(np.int32), dtype=wp.int32)
        g.base_color = wp.array(np.array([m.base_color for m in s.materials], np.float32), dtype=wp.vec4)
        g.tex_id = wp.array(np.array([m.texture for m in s.materials], np.int32), dtype=wp.int32)
        first, count, info, texels = textures.upload(s.textures)
        g.tex_info = wp.array(np.array(info or [(0, 1, 1)], np.int32), dtype=wp.vec3i)
        g.tex_level0 = wp.array(np.array(first or [0], np.int32), dtype=wp.int32)
        g.tex_levels = wp.array(np.array(count or [1], np.int32), dtype=wp.int32)
        dens = textures.uv_density(s.vertices, s.indices, s.uvs) if s.uvs is not None and s.textures else np.zeros(1)
        g.tri_uv_density = wp.array(dens.astype(np.float32), dtype=float)
        g.lod_enabled = int(self.texture_lod)
        g.texels = wp.array(np.concatenate(texels) if texels else np.ones((1, 4)), dtype=wp.vec4)
        self._surface(g)
        return g

    def _surface(self, g: Geometry) -> None:
        """Vertex colours, alpha modes, single-sidedness, samplers and UV transforms (surface.py)."""
        s = self.scene
        g.has_colors = int(s.colors is not None)
        g.colors = wp.array(s.colors if s.colors is not None else np.ones((1, 4)), dtype=wp.vec4)
        modes = {"MASK": ALPHA_MASK, "BLEND": ALPHA_BLEND}
        g.mat_alpha = wp.array(np.array([(modes.get(m.alpha_mode, 0), m.alpha_cutoff) for m in s.materials], np.float32),
                               dtype=wp.vec2)
        single = np.array([0 if getattr(m, "double_sided", True) else 1 for m in s.materials], np.int32)
        g.mat_single_sided = wp.array(single, dtype=wp.int32)
        g.mat_sampler = wp.array(np.array([textures.sampler_code(m.wrap, m.filter) for m in s.materials], np.int32),
                                 dtype=wp.vec4i)
        g.mat_uv = wp.array(np.array([textures.uv_matrix(m.uv_transform) for m in s.materials], np.float32), dtype=wp.mat33)
        emit = []
        for m in s.materials:  # direct shading reads no UVs: an emissive texture counts as its mean colour
            e = np.asarray(getattr(m, "emissive", (0.0, 0.0, 0.0)), np.float64)
            tex = getattr(m, "emissive_texture", -1)
            if tex >= 0:
                e = e * np.asarray(s.textures[tex], np.float64)[..., :3].reshape(-1, 3).mean(axis=0)
            emit.append(e)
        g.mat_emissive = wp.array(np.array(emit, np.float32).reshape(-1, 3), dtype=wp.vec3)
        g.has_cutouts = int(single.any() or any(m.alpha_mode in modes for m in s.materials))
        g.eps, g.eps_floor = self.eps, self.eps_floor

    def _lights(self) -> wp.array:
        lights = []
        for lt in self.scene.lights:
            L = Light()
            L.intensity = wp.vec3(*lt.intensity)
            L.inv_range = 1.0 / lt.range if getattr(lt, "range", None) else 0.0
            if lt.kind == "point":
                L.kind, L.position = LIGHT_POINT, wp.vec3(*lt.position)
            elif lt.kind == "spot":
                ax = np.asarray(lt.direction, float)
                L.kind, L.position, L.spot_dir = LIGHT_SPOT, wp.vec3(*lt.position), wp.vec3(*(ax / np.linalg.norm(ax)))
                ci, co = np.cos(lt.inner_cone), np.cos(lt.outer_cone)
                L.cone_scale = float(1.0 / max(1e-3, ci - co))  # the spec's guard against inner == outer
                L.cone_offset = float(-co * L.cone_scale)
            else:
                d = -np.asarray(lt.direction, float)
                L.kind, L.to_light = LIGHT_DIRECTIONAL, wp.vec3(*(d / np.linalg.norm(d)))
            lights.append(L)
        return wp.array(lights or [Light()], dtype=Light)

    def set_vertices(self, vertices) -> None:
        """Move the scene's vertices (same count, same triangles) and refit the BVH in place: a
        rigid animation, one frame at a time (tests/moving_box.py). The mesh id, the launches and a
        captured CUDA graph stay valid. What was built from the first vertices stays: texture LOD's
        UV density (exact for rigid motion), single-sidedness, and the rays' reach (max_t, from the
        first bounds: keep the motion within them)."""
        v = np.asarray(vertices, dtype=np.float32)
        if v.shape != (self._points.shape[0], 3):
            raise FovrayError(f"vertices of shape {v.shape} are not usable: allowed ({self._points.shape[0]}, 3), "
                              "the scene's own count")
        if not np.all(np.isfinite(v)):
            raise FovrayError("vertices with a NaN or infinity are not usable: allowed finite coordinates")
        self._points.assign(wp.array(v, dtype=wp.vec3, device=self.device))
        self.mesh.refit()

    def set_reach(self, head_position) -> None:
        """Rays need reach only from the head to the far side of the scene: max_t follows the head."""
        lo, hi = self.scene.bounds
        diag = float(np.linalg.norm(hi - lo)) or 1.0
        centre = 0.5 * (lo + hi)
        reach = diag + (float(np.linalg.norm(np.asarray(head_position) - centre)) if head_position is not None else diag)
        self.max_t = 2.0 * reach
        self.lighting.max_t = self.max_t
