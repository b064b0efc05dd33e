"""LambertianShadowPass: albedo x (ambient + visible lights' n.l) + emission, one shadow ray per light per
texel. Spot lights have glTF's cone, point and spot lights its range window."""

from __future__ import annotations

import functools

import warp as wp

from ..octahedral import wp_oct_decode
from .graph import BUFFER, INSET, Context, Pass, Reflection, Resource
from .structs import LIGHT_DIRECTIONAL, LIGHT_SPOT, EyeCamera, Light, Lighting, Target, TexelWalk, target_of
from .surface import float_offset, shadow_blocked
from .texels import launch_texel, texel_walk


@wp.func
def punctual_falloff(lt: Light, to: wp.vec3, dist: float):
    """1/d^2, times KHR_lights_punctual's range window max(0, min(1, 1 - (d/range)^4)) and, for
    a spot, its cone: the spec's sample code, saturate(cos * scale + offset)^2."""
    f = 1.0 / (dist * dist)
    if lt.inv_range > 0.0:
        r = dist * lt.inv_range
        f *= wp.clamp(1.0 - r * r * r * r, 0.0, 1.0)
    if lt.kind == LIGHT_SPOT:
        s = wp.clamp(wp.dot(lt.spot_dir, -to) * lt.cone_scale + lt.cone_offset, 0.0, 1.0)
        f *= s * s
    return f


@wp.func
def light_toward(lt: Light, origin: wp.vec3, max_t: float, eps: float):
    """(Direction from origin to light lt, its distance, its falloff: punctual_falloff; max_t and 1
    for a directional light). Falloff 0: the light lights nothing there, as one within eps of the
    surface itself (where 1/d^2 is unbounded). Both shading modes' light loops start here."""
    if lt.kind == LIGHT_DIRECTIONAL:
        return lt.to_light, max_t, 1.0
    v = lt.position - origin
    dist = wp.length(v)
    if dist <= eps:
        return lt.to_light, dist, 0.0
    to = v / dist
    return to, dist, punctual_falloff(lt, to, dist)


@wp.func
def shade_texel(lit: Lighting, t: Target, row: int, c: int):
    """albedo * (ambient + sum over lights of visibility * I * n.l [/ d^2]) for texel (row, c);
    the shadow rays it traced go to t.shadow_rays (counted on demand, not per frame)."""
    gb = t.gb
    if gb.material[row, c] < 0:
        t.color[row, c] = lit.background
        t.shadow_rays[row, c] = wp.uint8(0)
        return
    p = gb.position[row, c]
    n = gb.normal[row, c]
    a = gb.albedo[row, c]
    # Off the surface along the geometric normal, on the ray's side (as pbrt and Mitsuba do), by
    # an amount that grows with the hit point's magnitude and distance: the float error of
    # p = o + t d does.
    eps = float_offset(p, gb.depth[row, c], lit.eps, lit.eps_floor)
    origin = p + eps * wp_oct_decode(gb.geo_normal[row, c])
    radiance = lit.ambient * a + lit.geometry.mat_emissive[gb.material[row, c]]  # emissive surfaces glow
    rays = int(0)
    for k in range(lit.num_lights):
        lt = lit.lights[k]
        to, dist, falloff = light_toward(lt, origin, lit.max_t, eps)
        if falloff <= 0.0:
            continue
        ndl = wp.dot(n, to)
        if ndl > 0.0:
            rays += 1
            if not shadow_blocked(lit.geometry, origin, to, dist - eps, row, c, k):
                radiance += (ndl * falloff) * wp.cw_mul(a, lt.intensity)
    t.color[row, c] = radiance
    t.shadow_rays[row, c] = wp.uint8(rays)


@functools.cache
def shade_kernel(max_registers: int | None = None):
    """The buffer and the inset in one launch. Texels under the inset are skipped (InsetFill gives
    them the inset's colour). A register cap is a compile-time choice: each variant is its own module."""

    def shade_lambert(lit: Lighting, eyes: wp.array(dtype=EyeCamera), walk: TexelWalk, buf: Target, inset: Target):
        t = launch_texel(wp.tid(), walk, buf.gb, inset.gb)
        if t[0] < 0:
            return
        if t[2] != 0:
            shade_texel(lit, inset, t[0], t[1])
            return
        eye = t[1] / walk.cols
        if t[1] - eye * walk.cols < eyes[eye].inset_c0:  # 0 without an inset (and at full resolution)
            return
        shade_texel(lit, buf, t[0], t[1])

    from .device import capped_kernel

    return capped_kernel(shade_lambert, "shade_lambert", max_registers)


class LambertianShadowPass(Pass):
    name = "shade"

    def enabled(self, plan) -> bool:
        return not plan.fused and plan.shading == "direct"

    def reflect(self, plan) -> Reflection:
        out = (Resource("color", BUFFER, wp.vec3, "linear radiance"),
               Resource("shadow_rays", BUFFER, wp.uint8, "shadow rays per texel"),
               Resource("inset_color", INSET, wp.vec3), Resource("inset_shadow_rays", INSET, wp.uint8))
        return Reflection(inputs=("eyes", "scene", "position", "normal", "albedo", "depth", "material", "geo_normal",
                                  "inset_position", "inset_normal", "inset_albedo", "inset_depth",
                                  "inset_material", "inset_geo_normal"), outputs=out)

    def bind(self, ctx: Context) -> None:
        self.walk = texel_walk(ctx)
        self.inputs = [ctx.scene.lighting, ctx.eyes, self.walk, target_of(ctx.buffers), target_of(ctx.buffers, "inset_")]

    def execute(self, ctx: Context) -> None:
        wp.launch(shade_kernel(ctx.launch.max_registers), dim=self.walk.n_items, device=ctx.device,
                  block_dim=ctx.launch.block_dim, inputs=self.inputs)
