"""What a ray sees at a hit beyond the triangle: the material's colour and alpha there (base
colour x texture under its sampler and KHR_texture_transform x COLOR_0), and whether the hit is
cut out, so that the ray goes on: alphaMode MASK below alphaCutoff, BLEND as stochastic
transparency (the hit is kept with probability alpha, by a hash of the texel and the layer: the
same pixel makes the same choice every frame), and back faces of single-sided materials
(primary rays only: a single-sided surface still casts a shadow from both sides).

Primary rays test alpha at the ray cone's mip level; shadow rays at level 0 (they have no cone)."""

from __future__ import annotations

import warp as wp

from .structs import ALPHA_BLEND, ALPHA_MASK, Geometry
from .textures import sample_material_texture, wp_texture_lod

MAX_LAYERS = wp.constant(32)  # cut-out hits a ray looks past before it takes the next hit as is


@wp.func
def float_offset(p: wp.vec3, t: float, eps: float, eps_floor: float):
    """How far off a hit point p, t along its ray, a ray starts again: eps (|p|_max + t) + eps_floor,
    proportional to the float error of p = o + t d (README, "Decisions")."""
    return eps * (wp.max(wp.max(wp.abs(p[0]), wp.abs(p[1])), wp.abs(p[2])) + t) + eps_floor


@wp.func
def past_cutout(g: Geometry, o: wp.vec3, d: wp.vec3, t: float, skipped: float):
    """A ray from o along d goes on through a cut-out hit t along it: where it starts again (off
    the hit point by float_offset, the point lying skipped + t along the first ray) and how far it
    has then moved in all. The primary ray's and the path's bounce's walk past cut-outs."""
    step = t + float_offset(o + t * d, skipped + t, g.eps, g.eps_floor)
    return o + step * d, skipped + step


@wp.func
def hit_rgba(g: Geometry, f: int, u: float, v: float, t: float, spread: float, cos_theta: float):
    """Linear RGBA of face f at Warp barycentrics (u, v), seen at distance t by a cone of `spread`
    radians (spread 0: level 0)."""
    i0 = g.indices[3 * f]
    i1 = g.indices[3 * f + 1]
    i2 = g.indices[3 * f + 2]
    b0 = 1.0 - u - v  # Warp's barycentrics: u weights vertex 0, v vertex 1
    m = g.tri_material[f]
    c4 = g.base_color[m]
    tex = g.tex_id[m]
    if tex >= 0 and g.has_uvs != 0:
        uv = u * g.uvs[i0] + v * g.uvs[i1] + b0 * g.uvs[i2]
        uvt = g.mat_uv[m] * wp.vec3(uv[0], uv[1], 1.0)
        lod = float(0.0)
        if spread > 0.0:
            lv = g.tex_info[g.tex_level0[tex]]
            lod = wp_texture_lod(t, spread, cos_theta, g.tri_uv_density[f], lv[1], lv[2])
        c4 = wp.cw_mul(c4, sample_material_texture(g, tex, wp.vec2(uvt[0], uvt[1]), lod, g.mat_sampler[m]))
    if g.has_colors != 0:
        c4 = wp.cw_mul(c4, u * g.colors[i0] + v * g.colors[i1] + b0 * g.colors[i2])
    return c4


@wp.func
def layer_random(row: int, c: int, layer: int):
    """A uniform number in [0, 1) fixed by the texel and the layer (not the frame)."""
    state = wp.rand_init(row * 7919 + c, layer)
    return wp.randf(state)


@wp.func
def cut_out(g: Geometry, f: int, alpha: float, back: bool, cull: bool, xi: float):
    """True if the hit on face f (of this alpha, facing away from the ray if `back`) lets the ray
    through: a culled back face, a masked texel or a stochastic miss of a blended one."""
    m = g.tri_material[f]
    if cull and back and g.mat_single_sided[m] != 0:
        return True
    a = g.mat_alpha[m]
    mode = int(a[0])
    if mode == ALPHA_MASK:
        return alpha < a[1]
    if mode == ALPHA_BLEND:
        return xi >= alpha
    return False


@wp.func
def shadow_blocked(g: Geometry, origin: wp.vec3, to: wp.vec3, dist: float, row: int, c: int, salt: int):
    """Whether anything opaque lies on the segment origin + s to, 0 < s < dist; MASK and BLEND
    surfaces are looked through as primary rays do (at level 0)."""
    if g.has_cutouts == 0:
        return wp.mesh_query_ray_anyhit(g.mesh, origin, to, dist)
    o = origin
    left = dist
    layer = int(0)
    while layer < MAX_LAYERS:
        hit = wp.mesh_query_ray(g.mesh, o, to, left)
        if not hit.result:
            return False
        c4 = hit_rgba(g, hit.face, hit.u, hit.v, hit.t, 0.0, 1.0)
        xi = layer_random(row, c, salt * MAX_LAYERS + layer)
        if not cut_out(g, hit.face, c4[3], False, False, xi):
            return True
        p = o + hit.t * to
        step = hit.t + float_offset(p, hit.t, g.eps, g.eps_floor)
        o = o + step * to
        left = left - step
        if left <= 0.0:
            return False
        layer += 1
    return True
