"""The path tracer's light sampling, on the device: emissive triangles picked by power, and the
environment (uniform: the sphere; a map: its luminance CDFs). Punctual lights are direct mode's
(shade.punctual_falloff: 1/d^2, glTF's range window and spot cone). Each sampler has the density of the direction it draws, in solid
angle, for multiple importance sampling against the BSDF (path.py).
"""

from __future__ import annotations

import warp as wp

from .path_scene import ENV_MAP, ENV_UNIFORM, MIS_BSDF, MIS_LIGHT, PathScene
from .structs import Geometry
from .textures import sample_material_texture


@wp.func
def cdf_search(cdf: wp.array(dtype=float), first: int, n: int, u: float):
    """i in [0, n) with cdf[first + i] <= u < cdf[first + i + 1] (cdf: n + 1 ascending entries)."""
    lo = int(0)
    hi = n
    while hi - lo > 1:
        mid = (lo + hi) / 2
        if cdf[first + mid] <= u:
            lo = mid
        else:
            hi = mid
    return lo


@wp.func
def power_heuristic(a: float, b: float):
    a2 = a * a
    return a2 / wp.max(a2 + b * b, 1.0e-30)


@wp.func
def mis_weight(strategy: int, p_this: float, p_other: float, light_sampled: bool):
    """The weight of a sample drawn by light sampling (light_sampled) or BSDF sampling, each with
    its density p_this and the other strategy's p_other for the same direction."""
    if strategy == MIS_LIGHT:
        return wp.where(light_sampled, 1.0, 0.0)
    if strategy == MIS_BSDF:
        return wp.where(light_sampled, 0.0, 1.0)
    return power_heuristic(p_this, p_other)


# -- the environment ----------------------------------------------------------------------------


@wp.func
def env_dir(ps: PathScene, u: float, v: float):
    phi = 2.0 * wp.pi * u
    theta = wp.pi * v
    s = wp.sin(theta)
    return (s * wp.sin(phi)) * ps.env_x + wp.cos(theta) * ps.env_up + (s * wp.cos(phi)) * ps.env_mz


@wp.func
def env_pixel(ps: PathScene, d: wp.vec3):
    """The map pixel (row * w + column) direction d falls in."""
    y = wp.clamp(wp.dot(d, ps.env_up), -1.0, 1.0)
    phi = wp.atan2(wp.dot(d, ps.env_x), wp.dot(d, ps.env_mz))
    u = phi / (2.0 * wp.pi)
    u = u - wp.floor(u)
    v = wp.acos(y) / wp.pi
    i = wp.clamp(int(v * float(ps.env_h)), 0, ps.env_h - 1)
    j = wp.clamp(int(u * float(ps.env_w)), 0, ps.env_w - 1)
    return i * ps.env_w + j


@wp.func
def env_radiance(ps: PathScene, d: wp.vec3):
    if ps.env == ENV_MAP:
        return wp.cw_mul(ps.env_radiance, ps.env_map[env_pixel(ps, d)])
    if ps.env == ENV_UNIFORM:
        return ps.env_radiance
    return wp.vec3(0.0)


@wp.func
def env_pdf(ps: PathScene, d: wp.vec3):
    """Solid-angle density of env_sample drawing d."""
    if ps.env == ENV_UNIFORM:
        return 1.0 / (4.0 * wp.pi)
    if ps.env != ENV_MAP:
        return 0.0
    y = wp.clamp(wp.dot(d, ps.env_up), -1.0, 1.0)
    s = wp.sqrt(wp.max(1.0 - y * y, 0.0))
    if s <= 1.0e-7:
        return 0.0
    return ps.env_pdf[env_pixel(ps, d)] / (2.0 * wp.pi * wp.pi * s)


@wp.func
def env_sample(ps: PathScene, u1: float, u2: float):
    """A direction towards the environment: uniform on the sphere, or a map pixel by its weight."""
    if ps.env == ENV_UNIFORM:
        z = 1.0 - 2.0 * u1
        r = wp.sqrt(wp.max(1.0 - z * z, 0.0))
        phi = 2.0 * wp.pi * u2
        return wp.vec3(r * wp.cos(phi), r * wp.sin(phi), z)
    i = cdf_search(ps.env_marginal, 0, ps.env_h, u1)
    m0 = ps.env_marginal[i]
    fv = (u1 - m0) / wp.max(ps.env_marginal[i + 1] - m0, 1.0e-12)
    first = i * (ps.env_w + 1)
    j = cdf_search(ps.env_conditional, first, ps.env_w, u2)
    c0 = ps.env_conditional[first + j]
    fu = (u2 - c0) / wp.max(ps.env_conditional[first + j + 1] - c0, 1.0e-12)
    return env_dir(ps, (float(j) + wp.clamp(fu, 0.0, 0.999)) / float(ps.env_w),
                   (float(i) + wp.clamp(fv, 0.0, 0.999)) / float(ps.env_h))


# -- emissive triangles -------------------------------------------------------------------------


@wp.func
def emission_at(g: Geometry, ps: PathScene, f: int, bu: float, bv: float):
    """Material.emissive x its texture at barycentrics (bu, bv) of triangle f (Warp's: bu weights
    vertex 0, bv vertex 1)."""
    m = g.tri_material[f]
    e = ps.emissive[m]
    tex = ps.emissive_tex[m]
    if tex >= 0 and g.has_uvs != 0:
        uv = bu * g.uvs[g.indices[3 * f]] + bv * g.uvs[g.indices[3 * f + 1]] + (1.0 - bu - bv) * g.uvs[g.indices[3 * f + 2]]
        uvt = g.mat_uv[m] * wp.vec3(uv[0], uv[1], 1.0)
        t = sample_material_texture(g, tex, wp.vec2(uvt[0], uvt[1]), 0.0, g.mat_sampler[m])
        e = wp.cw_mul(e, wp.vec3(t[0], t[1], t[2]))
    return e


@wp.func
def emitter_pick(ps: PathScene, u: float):
    """An emissive triangle by power."""
    return ps.emit_tri[cdf_search(ps.emit_cdf, 0, ps.num_emit, u)]


@wp.func
def triangle_point(g: Geometry, f: int, u1: float, u2: float):
    """A uniform point on triangle f as Warp's barycentrics (u weights vertex 0, v vertex 1)."""
    s = wp.sqrt(u1)
    return wp.vec2(1.0 - s, u2 * s)


@wp.func
def triangle_position(g: Geometry, f: int, b: wp.vec2):
    p0 = wp.mesh_get_point(g.mesh, 3 * f)
    p1 = wp.mesh_get_point(g.mesh, 3 * f + 1)
    p2 = wp.mesh_get_point(g.mesh, 3 * f + 2)
    return b[0] * p0 + b[1] * p1 + (1.0 - b[0] - b[1]) * p2


@wp.func
def triangle_normal(g: Geometry, f: int):
    p0 = wp.mesh_get_point(g.mesh, 3 * f)
    p1 = wp.mesh_get_point(g.mesh, 3 * f + 1)
    p2 = wp.mesh_get_point(g.mesh, 3 * f + 2)
    return wp.normalize(wp.cross(p1 - p0, p2 - p0))


@wp.func
def emitter_pdf(ps: PathScene, f: int, dist: float, cos_l: float):
    """Solid-angle density of the emitter sampler drawing a point of triangle f seen at `dist`
    under cosine cos_l to its normal."""
    return ps.tri_emit_pdf[f] * dist * dist / wp.max(wp.abs(cos_l), 1.0e-12)
