"""A hit point's surface for the path tracer: frame, glTF material inputs and emission, from the
triangle and Warp's barycentrics (u weights vertex 0, v vertex 1), as the trace pass reads them
(double-sided: the geometric normal faces the ray, the shading normal its side).

Material inputs (glTF 2.0), each texture under its material's sampler and KHR_texture_transform:
base = baseColorFactor x baseColorTexture x COLOR_0 (surface.hit_rgba); metallic and
roughness = their factors x the metallic-roughness texture's B and G; the normal texture
perturbs the shading normal in the tangent frame of TANGENT (or of the UVs: path_scene.
tri_tangents); emission = emissiveFactor (x strength) x emissiveTexture. Secondary hits sample
textures at level 0 (no ray cone past the first bounce).
"""

from __future__ import annotations

import warp as wp

from .path_lights import emission_at
from .path_scene import PathScene
from .structs import Geometry
from .surface import hit_rgba
from .textures import sample_material_texture


@wp.struct
class Surface:
    p: wp.vec3
    ng: wp.vec3  # geometric normal, facing the incoming ray
    n: wp.vec3  # shading normal, on ng's side
    base: wp.vec3  # linear base colour (x texture x vertex colour)
    metallic: float
    roughness: float  # perceptual (GGX alpha = roughness^2)
    specular: float  # KHR_materials_specular's factor: 0 makes a dielectric Lambertian
    emission: wp.vec3


@wp.func
def tangent_at(g: Geometry, ps: PathScene, f: int, i0: int, i1: int, i2: int, bu: float, bv: float):
    if ps.has_tangents != 0:
        return bu * ps.tangents[i0] + bv * ps.tangents[i1] + (1.0 - bu - bv) * ps.tangents[i2]
    return ps.tri_tangent[f]


@wp.func
def surface_at(g: Geometry, ps: PathScene, f: int, bu: float, bv: float, p: wp.vec3, d: wp.vec3):
    """The surface of triangle f at (bu, bv), hit at p by a ray along d."""
    s = Surface()
    i0 = g.indices[3 * f]
    i1 = g.indices[3 * f + 1]
    i2 = g.indices[3 * f + 2]
    b0 = 1.0 - bu - bv
    p0 = wp.mesh_get_point(g.mesh, 3 * f)
    ng = wp.normalize(wp.cross(wp.mesh_get_point(g.mesh, 3 * f + 1) - p0, wp.mesh_get_point(g.mesh, 3 * f + 2) - p0))
    if wp.dot(ng, d) > 0.0:
        ng = -ng
    n = ng
    if g.has_normals != 0:
        ns = bu * g.normals[i0] + bv * g.normals[i1] + b0 * g.normals[i2]
        if wp.length(ns) > 1.0e-8:
            n = wp.normalize(ns)
            if wp.dot(n, ng) < 0.0:
                n = -n
    m = g.tri_material[f]
    c4 = hit_rgba(g, f, bu, bv, 0.0, 0.0, 1.0)  # base colour x texture (level 0) x COLOR_0
    uv = wp.vec2(0.0)
    if g.has_uvs != 0:
        uv = bu * g.uvs[i0] + bv * g.uvs[i1] + b0 * g.uvs[i2]
        uvt = g.mat_uv[m] * wp.vec3(uv[0], uv[1], 1.0)
        uv = wp.vec2(uvt[0], uvt[1])
    metallic = ps.metallic[m]
    roughness = ps.roughness[m]
    mr = ps.mr_tex[m]
    if mr >= 0 and g.has_uvs != 0:
        t = sample_material_texture(g, mr, uv, 0.0, g.mat_sampler[m])
        roughness *= t[1]
        metallic *= t[2]
    nt = ps.normal_tex[m]
    if nt >= 0 and g.has_uvs != 0:
        t4 = tangent_at(g, ps, f, i0, i1, i2, bu, bv)
        tan = wp.vec3(t4[0], t4[1], t4[2])
        tan = tan - n * wp.dot(n, tan)
        if wp.length(tan) > 1.0e-8:
            tan = wp.normalize(tan)
            bit = wp.cross(n, tan) * wp.where(t4[3] < 0.0, -1.0, 1.0)
            tx = sample_material_texture(g, nt, uv, 0.0, g.mat_sampler[m])
            sc = ps.normal_scale[m]
            q = (2.0 * tx[0] - 1.0) * sc * tan + (2.0 * tx[1] - 1.0) * sc * bit + (2.0 * tx[2] - 1.0) * n
            if wp.length(q) > 1.0e-8:
                q = wp.normalize(q)
                if wp.dot(q, ng) > 0.0:  # a map that turns the normal below the surface is ignored there
                    n = q
    s.p = p
    s.ng = ng
    s.n = n
    s.base = wp.vec3(c4[0], c4[1], c4[2])
    s.metallic = wp.clamp(metallic, 0.0, 1.0)
    s.roughness = wp.clamp(roughness, 0.0, 1.0)
    s.specular = ps.specular[m]
    s.emission = emission_at(g, ps, f, bu, bv)
    return s
