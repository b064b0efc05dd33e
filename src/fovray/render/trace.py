"""RayTraceGBufferPass: one closest-hit ray per texel, both eyes and the foveal inset in one launch."""

from __future__ import annotations

import functools

import warp as wp

from ..octahedral import wp_oct_encode
from .graph import BUFFER, INSET, Context, Pass, Reflection, Resource
from .shade import shade_texel
from .surface import MAX_LAYERS, cut_out, hit_rgba, layer_random, past_cutout
from .structs import (MAT_MISS, MAT_SKIPPED, MODE_CARTESIAN, EyeCamera, Geometry, GBuffer, Lighting, MapParams, Target,
                      TemporalParams, TexelWalk, map_params, target_of)
from .texels import (eye_of, eye_ray, inset_point, inset_texel_needed, launch_texel, logpolar_spread,
                     logpolar_texel_needed, mark_untraced, raygen_cartesian, raygen_logpolar, texel_margin, texel_walk,
                     visible_at, visible_near)


@wp.func
def trace_texel(g: Geometry, e: EyeCamera, p: wp.vec2, spread: float, max_t: float, gb: GBuffer, row: int, c: int):
    """The closest hit of the eye's ray through display point p, into G-buffer texel (row, c).
    `spread`: the angle between neighbouring samples (radians), the ray cone for texture LOD."""
    d = eye_ray(e, p)
    o = e.origin
    hit = wp.mesh_query_ray(g.mesh, o, d, max_t)
    t0 = float(0.0)  # how far o has moved past cut-out hits (surface.py)
    c4 = wp.vec4(0.0)
    layer = int(0)
    while hit.result:
        c4 = hit_rgba(g, hit.face, hit.u, hit.v, t0 + hit.t, spread, wp.dot(hit.normal, d))
        if g.has_cutouts == 0 or layer >= MAX_LAYERS:
            break
        if not cut_out(g, hit.face, c4[3], wp.dot(hit.normal, d) > 0.0, True, layer_random(row, c, layer)):
            break
        o, t0 = past_cutout(g, o, d, hit.t, t0)
        layer += 1
        hit = wp.mesh_query_ray(g.mesh, o, d, max_t - t0)
    if not hit.result:
        mark_untraced(gb, row, c, MAT_MISS)
        gb.normal[row, c] = wp.vec3(0.0)
        gb.albedo[row, c] = wp.vec3(0.0)
        gb.geo_normal[row, c] = wp_oct_encode(d)  # a miss: the ray's direction (the path tracer's environment)
        return
    f = hit.face
    i0 = g.indices[3 * f]
    i1 = g.indices[3 * f + 1]
    i2 = g.indices[3 * f + 2]
    b0 = 1.0 - hit.u - hit.v  # Warp's barycentrics: u weights vertex 0, v vertex 1
    # Scenes are double-sided: the geometric normal is turned to face the ray, and the shading
    # normal to the geometric normal's side (an interpolated normal can point away from the ray
    # on a silhouette, which would put the shadow ray's origin inside the surface).
    ng = hit.normal
    if wp.dot(ng, d) > 0.0:
        ng = -ng
    n = ng
    if g.has_normals != 0:
        ns = hit.u * g.normals[i0] + hit.v * g.normals[i1] + b0 * g.normals[i2]
        if wp.length(ns) > 1.0e-8:
            n = wp.normalize(ns)
            if wp.dot(n, ng) < 0.0:
                n = -n
    m = g.tri_material[f]
    tt = t0 + hit.t
    gb.position[row, c] = e.origin + tt * d
    gb.normal[row, c] = n
    gb.geo_normal[row, c] = wp_oct_encode(ng)
    gb.albedo[row, c] = wp.vec3(c4[0], c4[1], c4[2])
    gb.depth[row, c] = tt
    gb.material[row, c] = m
    gb.face[row, c] = f  # the path tracer's hit record
    gb.bary[row, c] = wp.vec2(hit.u, hit.v)


@wp.func
def trace_item(tid: int, g: Geometry, eyes: wp.array(dtype=EyeCamera), m: MapParams, tp: TemporalParams,
               walk: TexelWalk, max_t: float, buf: Target, inset: Target):
    """Thread tid's texel traced into its G-buffer -> (row, column, 1 for the inset) for the shading
    to follow; row -1: nothing for this thread (past the last tile, or under the inset, which
    InsetFill writes)."""
    t = launch_texel(tid, walk, buf.gb, inset.gb)
    if t[0] < 0:
        return t
    row = t[0]
    c = t[1]
    if t[2] != 0:
        side = inset.gb.material.shape[0]
        ex = eye_of(c, side)
        eye = ex[0]
        e = eyes[eye]
        p = inset_point(e, m, tp, row, c - ex[1])
        if inset_texel_needed(e, m, p) and visible_at(walk, eye, p):
            trace_texel(g, e, p, e.inv_fy, max_t, inset.gb, row, c)
        else:
            mark_untraced(inset.gb, row, c, MAT_SKIPPED)
        return t
    ex = eye_of(c, walk.cols)
    eye = ex[0]
    col = c - ex[1]
    e = eyes[eye]
    p = wp.vec2()
    traced = bool(True)
    spread = e.inv_fy  # one pixel's angle on the axis
    if walk.mode == MODE_CARTESIAN:
        p = raygen_cartesian(col, row, e, m, tp)
        traced = visible_at(walk, eye, p)
    else:
        if col < e.inset_c0:
            return wp.vec3i(-1, -1, 0)  # under the inset: InsetFill writes it
        p = raygen_logpolar(col, row, e, m, tp)
        traced = logpolar_texel_needed(col, p, e, m)
        spread = logpolar_spread(col, e, m)
        if traced and walk.has_hidden != 0:
            traced = visible_near(walk, eye, p, texel_margin(col, e, m))
    if traced:
        trace_texel(g, e, p, spread, max_t, buf.gb, row, c)
    else:
        mark_untraced(buf.gb, row, c, MAT_SKIPPED)
    return t


@wp.func
def next_item(walk: TexelWalk, persistent: bool):
    """The item a walk's thread takes after its last: with persistent threads (launch_walk) the
    next from the walk's counter, else none (n_items ends its loop). `persistent` is the kernel's
    compile-time wp.static: the branch folds away."""
    if persistent:
        return walk.n_resident + wp.atomic_add(walk.work, 0, 1)
    return walk.n_items


# The trace kernel is specialised at compile time (shading fused in or not, a register cap or
# not, persistent threads or not): a runtime flag would cost the plain trace kernel the shading
# code's registers, and registers decide how many warps an SM keeps in flight to hide the BVH's
# memory latency.


@functools.cache
def trace_kernel(fused: bool = False, max_registers: int | None = None, persistent: bool = False):
    """Threads [0, n_buffer) take the buffer, the rest the inset. fused: LambertianShadowPass runs
    in the same thread on the texel just traced, which saves the G-buffer's read-back and a second
    launch (the G-buffer is still written). persistent: the launch holds only as many threads as
    the GPU keeps resident (walk.n_resident), and each takes the next texel from a shared counter
    when its last is done, so an SM's warp slots stay full while a few warps trace long rays (a
    block is replaced only when all its warps are done)."""

    def trace_gbuffer(g: Geometry, eyes: wp.array(dtype=EyeCamera), m: MapParams,
                      temporal: wp.array(dtype=TemporalParams), walk: TexelWalk, max_t: float,
                      lit: Lighting, buf: Target, inset: Target):
        item = wp.tid()
        tp = temporal[0]
        while item < walk.n_items:
            t = trace_item(item, g, eyes, m, tp, walk, max_t, buf, inset)
            if wp.static(fused):
                if t[0] >= 0:
                    if t[2] != 0:
                        shade_texel(lit, inset, t[0], t[1])
                    else:
                        shade_texel(lit, buf, t[0], t[1])
            item = next_item(walk, wp.static(persistent))

    from .device import capped_kernel

    return capped_kernel(trace_gbuffer, "trace_gbuffer" + ("_shade" if fused else ""), max_registers,
                         "_persistent" if persistent else "")


GBUFFER_OUTPUTS = (
    Resource("position", BUFFER, wp.vec3, "world hit point, NaN for misses"),
    Resource("normal", BUFFER, wp.vec3, "unit shading normal facing the ray, 0 for misses"),
    Resource("albedo", BUFFER, wp.vec3, "linear base colour x texture"),
    Resource("depth", BUFFER, float, "distance along the ray, inf for misses"),
    Resource("material", BUFFER, wp.int32, "material id; -1 miss, -2 not traced"),
    Resource("geo_normal", BUFFER, wp.uint32, "geometric normal facing the ray (a miss: the ray), octahedral"),
    Resource("face", BUFFER, wp.int32, "hit triangle (path tracing)"),
    Resource("bary", BUFFER, wp.vec2, "hit barycentrics, Warp's u, v (path tracing)"),
)
INSET_OUTPUTS = tuple(Resource("inset_" + r.name, INSET, r.dtype, r.doc) for r in GBUFFER_OUTPUTS)


class RayTraceGBufferPass(Pass):
    name = "gbuffer"
    fused = False

    def enabled(self, plan) -> bool:
        return plan.fused == self.fused and not plan.path_fused  # path_fused: TraceAndPathPass traces

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "scene"), outputs=GBUFFER_OUTPUTS + INSET_OUTPUTS)

    def bind(self, ctx: Context) -> None:
        launch = ctx.launch
        self.walk = texel_walk(ctx)
        self.kernel = trace_kernel(self.fused, launch.max_registers, launch.persistent)
        self.inputs = [ctx.scene.geometry, ctx.eyes, map_params(ctx.plan), ctx.temporal_params, self.walk,
                       ctx.scene.max_t, ctx.scene.lighting,
                       target_of(ctx.buffers), target_of(ctx.buffers, "inset_")]

    def execute(self, ctx: Context) -> None:
        launch_walk(ctx, self.walk, self.kernel, self.inputs)


def launch_walk(ctx: Context, walk: TexelWalk, kernel, inputs: list) -> None:
    """A launch of a kernel that takes walk's texels (trace_item): a thread a texel, or with
    persistent threads as many as stay resident, drawing texels from the walk's counter."""
    if ctx.launch.persistent:
        walk.work.zero_()  # the texel counter the resident threads draw from
    wp.launch(kernel, dim=walk.n_resident if ctx.launch.persistent else walk.n_items, device=ctx.device,
              block_dim=ctx.launch.block_dim, inputs=inputs)


class TraceAndShadePass(RayTraceGBufferPass):
    """The trace launch with LambertianShadowPass fused in (the default; Renderer(fused=False) runs
    the two): the same frame."""

    name = "gbuffer+shade"
    fused = True

    def reflect(self, plan) -> Reflection:
        shaded = (Resource("color", BUFFER, wp.vec3, "linear radiance"),
                  Resource("shadow_rays", BUFFER, wp.uint8, "shadow rays per texel"),
                  Resource("inset_color", INSET, wp.vec3), Resource("inset_shadow_rays", INSET, wp.uint8))
        return Reflection(inputs=("eyes", "scene"), outputs=GBUFFER_OUTPUTS + INSET_OUTPUTS + shaded)
