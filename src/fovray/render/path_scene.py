"""What the path tracer needs of the scene besides DeviceScene's Geometry, built once on the host:
the materials' metallic-roughness, normal-map and emission parameters, the vertex tangents, the
emissive triangles' power CDF, and the environment with its luminance CDFs (base colours, vertex
colours, samplers and the punctual lights are Geometry's and Lighting's). DeviceScene.path_scene() builds it on first use.

Conventions (docs/path_tracing.md): radiance in linear RGB; a point or spot light's intensity in
W/sr and a directional light's irradiance in W/m^2, as in pbrt and Mitsuba 3; emission is
Material.emissive (x its texture) in W/(m^2 sr), from both sides of a triangle.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from ..display.transform import luminance

from .path_sampler import rd_alphas

# how light sampling and BSDF sampling share the emitters and the environment (tests compare them)
MIS_POWER = wp.constant(0)  # both, weighted by the power heuristic (the renderer's)
MIS_LIGHT = wp.constant(1)  # light sampling only (next-event estimation)
MIS_BSDF = wp.constant(2)  # BSDF sampling only
STRATEGIES = {"mis": 0, "nee": 1, "bsdf": 2}

ENV_NONE = wp.constant(0)
ENV_UNIFORM = wp.constant(1)
ENV_MAP = wp.constant(2)


@wp.struct
class PathScene:
    """The path tracer's scene arguments (beside Geometry)."""

    metallic: wp.array(dtype=float)  # per material
    roughness: wp.array(dtype=float)
    specular: wp.array(dtype=float)  # KHR_materials_specular factor (Material.specular)
    mr_tex: wp.array(dtype=wp.int32)  # metallic-roughness texture (G roughness, B metallic), -1 none
    normal_tex: wp.array(dtype=wp.int32)
    normal_scale: wp.array(dtype=float)
    emissive: wp.array(dtype=wp.vec3)
    emissive_tex: wp.array(dtype=wp.int32)
    tangents: wp.array(dtype=wp.vec4)  # per vertex (glTF TANGENT); used only if has_tangents
    has_tangents: int
    tri_tangent: wp.array(dtype=wp.vec4)  # per triangle, from its UVs (normal maps without TANGENT)
    emit_tri: wp.array(dtype=wp.int32)  # the emissive triangles
    emit_cdf: wp.array(dtype=float)  # their power CDF (num_emit + 1 entries, 0 .. 1)
    num_emit: int
    tri_emit_pdf: wp.array(dtype=float)  # per triangle: P(choosing it) / its area (0: not an emitter)
    env: int  # ENV_NONE, ENV_UNIFORM or ENV_MAP
    env_radiance: wp.vec3  # uniform radiance, or the map's scale
    env_map: wp.array(dtype=wp.vec3)  # (h * w) rows top (+up) to bottom
    env_w: int
    env_h: int
    env_marginal: wp.array(dtype=float)  # rows' CDF (h + 1)
    env_conditional: wp.array(dtype=float)  # each row's CDF over its columns (h * (w + 1))
    env_pdf: wp.array(dtype=float)  # per pixel: density in (u, v) (mean 1 over the map)
    env_up: wp.vec3  # the map's frame: +up (row 0), -Z (column 0), +X (a quarter round)
    env_mz: wp.vec3
    env_x: wp.vec3
    bounces: int
    strategy: int  # MIS_POWER, MIS_LIGHT or MIS_BSDF
    background: wp.vec3  # what a primary ray that leaves the scene sees without an environment
    alphas: wp.array(dtype=wp.uint32)  # the sampler's R_d generators (path_sampler.py)


def cdf_of(weights: np.ndarray) -> np.ndarray:
    """Normalised CDF (n + 1 entries, 0 .. 1) of non-negative weights (uniform if they sum to 0)."""
    w = np.asarray(weights, np.float64)
    total = w.sum()
    if not total > 0.0:
        w, total = np.ones_like(w), float(len(w))
    c = np.concatenate([[0.0], np.cumsum(w) / total])
    c[-1] = 1.0
    return c


def env_frame(up) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(up, -Z, +X) of the equirectangular map for a scene's up axis (-Z made orthogonal to up)."""
    u = np.asarray(up, np.float64)
    u = u / np.linalg.norm(u)
    mz = np.array([0.0, 0.0, -1.0]) - u * -u[2]
    if np.linalg.norm(mz) < 1e-6:
        mz = np.array([0.0, -1.0, 0.0]) - u * -u[1]
    mz = mz / np.linalg.norm(mz)
    return u, mz, np.cross(mz, u)


def env_direction(uv: np.ndarray, frame) -> np.ndarray:
    """Map point (u, v) in [0, 1)^2 -> world direction (numpy twin of path_lights.env_dir)."""
    up, mz, x = frame
    phi, theta = 2.0 * np.pi * uv[..., 0], np.pi * uv[..., 1]
    s = np.sin(theta)
    return (s * np.sin(phi))[..., None] * x + np.cos(theta)[..., None] * up + (s * np.cos(phi))[..., None] * mz


def env_distribution(m: np.ndarray):
    """(marginal CDF (h + 1), conditional CDFs (h, w + 1), density per pixel (h, w)) sampling the
    map by luminance x sin(theta), the solid angle a row's pixels subtend."""
    h, w = m.shape[:2]
    sin_t = np.sin(np.pi * (np.arange(h) + 0.5) / h)
    wts = np.maximum(luminance(m), 0.0) * sin_t[:, None]
    if not wts.sum() > 0.0:
        wts = np.broadcast_to(sin_t[:, None], (h, w)).copy()
    rows = wts.sum(axis=1)
    marginal = cdf_of(rows)
    conditional = np.stack([cdf_of(r) for r in wts])
    density = wts / wts.sum() * (w * h)
    return marginal, conditional, density


def tri_tangents(vertices, indices, uvs) -> np.ndarray:
    """(T, 4) per-triangle tangent (dp/du) and the sign that makes cross(n, t) * sign point up the
    texture (glTF's +Y, v decreasing), from the UVs; (1, 0, 0, 1) where they are degenerate."""
    v = np.asarray(vertices, np.float64)[indices]
    t = np.asarray(uvs, np.float64)[indices]
    e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(det) > 1e-20
    r = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    tan = (e1 * d2[:, 1:] - e2 * d1[:, 1:]) * r
    bit = (e2 * d1[:, :1] - e1 * d2[:, :1]) * r  # dp/dv: down the texture
    n = np.cross(e1, e2)
    sign = np.where(np.sum(np.cross(n, tan) * -bit, axis=1) >= 0.0, 1.0, -1.0)
    length = np.linalg.norm(tan, axis=1, keepdims=True)
    good = ok & (length[:, 0] > 0)
    tan = np.where(good[:, None], tan / np.where(length > 0, length, 1.0), [1.0, 0.0, 0.0])
    return np.concatenate([tan, sign[:, None]], axis=1).astype(np.float32)


def emitter_table(scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(emissive triangle ids, their power CDF, per-triangle P / area) for sampling by power:
    area x luminance of the emission (its texture's mean where it has one)."""
    mats = scene.materials
    lum = np.zeros(len(mats))
    for i, m in enumerate(mats):
        e = np.asarray(m.emissive, np.float64)
        if m.emissive_texture >= 0 and 0 <= m.emissive_texture < len(scene.textures):
            e = e * np.asarray(scene.textures[m.emissive_texture], np.float64)[..., :3].mean(axis=(0, 1))
        lum[i] = max(float(luminance(e)), 0.0)
    v = np.asarray(scene.vertices, np.float64)[scene.indices]
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    power = area * lum[scene.tri_material]
    ids = np.flatnonzero(power > 0.0).astype(np.int32)
    per_tri = np.zeros(scene.triangle_count, np.float32)
    if len(ids) == 0:
        return ids, np.zeros(1, np.float32), per_tri
    p = power[ids] / power[ids].sum()
    per_tri[ids] = p / area[ids]
    return ids, cdf_of(power[ids]).astype(np.float32), per_tri


def _arr(values, dtype, empty):
    a = np.asarray(values)
    return wp.array(a if len(a) else np.asarray(empty), dtype=dtype)


def build_path_scene(scene, background) -> PathScene:
    """The PathScene of a Scene, on the current device (DeviceScene's ScopedDevice)."""
    ps, mats = PathScene(), scene.materials
    ps.metallic = _arr([m.metallic for m in mats], float, [0.0])
    ps.roughness = _arr([m.roughness for m in mats], float, [1.0])
    ps.specular = _arr([m.specular for m in mats], float, [1.0])
    ps.mr_tex = _arr(np.array([m.metallic_roughness_texture for m in mats], np.int32), wp.int32, [-1])
    ps.normal_tex = _arr(np.array([m.normal_texture for m in mats], np.int32), wp.int32, [-1])
    ps.normal_scale = _arr([m.normal_scale for m in mats], float, [1.0])
    ps.emissive = _arr(np.array([m.emissive for m in mats], np.float32), wp.vec3, [[0.0] * 3])
    ps.emissive_tex = _arr(np.array([m.emissive_texture for m in mats], np.int32), wp.int32, [-1])
    ps.has_tangents = int(scene.tangents is not None)
    ps.tangents = wp.array(scene.tangents if scene.tangents is not None else np.zeros((1, 4)), dtype=wp.vec4)
    needs = scene.uvs is not None and scene.tangents is None and any(m.normal_texture >= 0 for m in mats)
    ps.tri_tangent = wp.array(tri_tangents(scene.vertices, scene.indices, scene.uvs) if needs
                              else np.array([[1.0, 0.0, 0.0, 1.0]]), dtype=wp.vec4)
    ids, cdf, per_tri = emitter_table(scene)
    ps.emit_tri = _arr(ids, wp.int32, np.zeros(1, np.int32))
    ps.emit_cdf = wp.array(cdf, dtype=float)
    ps.num_emit = len(ids)
    ps.tri_emit_pdf = wp.array(per_tri, dtype=float)
    _environment(ps, scene)
    ps.bounces = 2  # PathTracePass sets the plan's
    ps.strategy = 0
    ps.background = wp.vec3(*background)
    ps.alphas = wp.array(rd_alphas(), dtype=wp.uint32)
    return ps


def _environment(ps: PathScene, scene) -> None:
    env = scene.environment
    ps.env_up, ps.env_mz, ps.env_x = (wp.vec3(*a) for a in env_frame(scene.up))
    one = np.zeros(1, np.float32)
    ps.env_map, ps.env_marginal, ps.env_conditional, ps.env_pdf = (wp.array(one.reshape(1, 1).repeat(3, 1), dtype=wp.vec3),
                                                                   wp.array(one, dtype=float), wp.array(one, dtype=float),
                                                                   wp.array(one, dtype=float))
    ps.env_w = ps.env_h = 1
    if env is None:
        ps.env, ps.env_radiance = ENV_NONE, wp.vec3(0.0)
        return
    ps.env_radiance = wp.vec3(*env.radiance)
    if env.map is None:
        ps.env = ENV_UNIFORM
        return
    m = np.asarray(env.map, np.float32)[..., :3]
    marginal, conditional, density = env_distribution(m)
    ps.env, ps.env_h, ps.env_w = ENV_MAP, m.shape[0], m.shape[1]
    ps.env_map = wp.array(m.reshape(-1, 3), dtype=wp.vec3)
    ps.env_marginal = wp.array(marginal.astype(np.float32), dtype=float)
    ps.env_conditional = wp.array(conditional.astype(np.float32).ravel(), dtype=float)
    ps.env_pdf = wp.array(density.astype(np.float32).ravel(), dtype=float)
