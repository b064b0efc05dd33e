"""PathTracePass: unidirectional path tracing from the G-buffer's hits (`Renderer(shading="path")`).

The trace pass (RayTraceGBufferPass, unfused) writes each log-polar texel's and inset pixel's
primary hit; this pass continues the path from there (or TraceAndPathPass does both in one launch,
LaunchSettings.path_fused) and writes `color` (+ `inset_color`) as
linear HDR radiance, so the foveation, the inset fill, the periphery blur and the inverse map
downstream are unchanged. At every vertex: next-event estimation to every punctual light (delta:
NEE only), one emissive triangle picked by power and one environment direction, each weighted
against BSDF sampling by the power heuristic; then one BSDF-sampled bounce, whose hit's emission
(or the environment, on a miss) takes the complementary weight. `bounces` counts the indirect
bounces after the primary hit (0: direct light only); Russian roulette from the third on.
Conventions and the relation to direct mode: docs/path_tracing.md.
"""

from __future__ import annotations

import dataclasses
import functools

import warp as wp

from ..octahedral import wp_oct_decode
from .bsdf import bsdf_eval, bsdf_pdf, bsdf_sample
from .graph import BUFFER, INSET, Context, Pass, Reflection, Resource
from .path_lights import (emission_at, emitter_pdf, emitter_pick, env_lookup, env_radiance, env_sample, mis_weight,
                          triangle_normal, triangle_point, triangle_position)
from .path_scene import ENV_NONE, PathScene
from .path_surface import Surface, surface_at
from .path_sampler import sample_1d, sample_3d, texel_seed
from .settings import resident_threads
from .shade import light_toward
from .structs import (MAT_MISS, EyeCamera, Geometry, Lighting, MapParams, Target, TemporalParams, TexelWalk, map_params,
                      target_of)
from .surface import MAX_LAYERS, cut_out, float_offset, hit_rgba, layer_random, past_cutout, shadow_blocked
from .texels import eye_of, launch_texel, texel_walk
from .trace import GBUFFER_OUTPUTS, INSET_OUTPUTS, launch_walk, next_item, trace_item

DIMS_PER_VERTEX = 9  # sampler dimensions a vertex draws: emitter 3, environment 2, BSDF 3, roulette 1
RR_FROM_DEPTH = 2  # Russian roulette before the third indirect bounce and later ones


@wp.func
def offset_origin(lit: Lighting, p: wp.vec3, ng: wp.vec3, t: float):
    """Off the surface along the geometric normal, on the ray's side, as the direct pass does."""
    return p + float_offset(p, t, lit.eps, lit.eps_floor) * ng


@wp.func
def light_sample(g: Geometry, ps: PathScene, lit: Lighting, s: Surface, origin: wp.vec3, eps: float,
                 seed: wp.uint32, index: wp.uint32, k: int, i: int):
    """NEE's light sample i at s: punctual light i, then (i = num_lights) an emissive triangle
    picked by power, then the environment. -> (direction, shadow ray length, the light's radiance
    (a punctual light's intensity), its solid-angle pdf (-1: a punctual light, weighted n.l x
    falloff without MIS), that falloff, the shadow ray's hash salt, whether it lights s at all)."""
    l = wp.vec3(0.0)
    tmax = float(0.0)
    le = wp.vec3(0.0)
    pl = float(-1.0)
    fall = float(0.0)
    salt = int(0)
    ok = False
    if i < lit.num_lights:
        lt = lit.lights[i]
        l, tmax, fall = light_toward(lt, origin, lit.max_t, eps)
        ok = wp.dot(s.n, l) > 0.0 and wp.dot(s.ng, l) > 0.0 and fall > 0.0
        tmax = tmax - eps
        le = lt.intensity
        salt = k + i
    elif i == lit.num_lights:
        if ps.num_emit > 0:
            u = sample_3d(seed, index, k, ps.alphas)
            tri = emitter_pick(ps, u[0])
            b = triangle_point(g, tri, u[1], u[2])
            v = triangle_position(g, tri, b) - origin
            dist = wp.length(v)
            if dist > eps:
                l = v / dist
                cos_l = wp.dot(triangle_normal(g, tri), l)
                if wp.dot(s.n, l) > 0.0 and wp.dot(s.ng, l) > 0.0 and wp.abs(cos_l) > 1.0e-7:
                    le = emission_at(g, ps, tri, b[0], b[1])
                    ok = le[0] + le[1] + le[2] > 0.0
                    tmax = dist * (1.0 - 1.0e-4) - eps
                    pl = emitter_pdf(ps, tri, dist, cos_l)
                    salt = k + 1000
    elif ps.env != ENV_NONE:
        l = env_sample(ps, sample_1d(seed, index, k + 3, ps.alphas), sample_1d(seed, index, k + 4, ps.alphas))
        le, pl = env_lookup(ps, l)
        ok = wp.dot(s.n, l) > 0.0 and wp.dot(s.ng, l) > 0.0 and pl > 0.0
        tmax = lit.max_t
        salt = k + 2000
    return l, tmax, le, pl, fall, salt, ok


@wp.func
def direct_light(g: Geometry, ps: PathScene, lit: Lighting, s: Surface, wo: wp.vec3, origin: wp.vec3,
                 seed: wp.uint32, index: wp.uint32, k: int, row: int, c: int):
    """NEE at surface s seen from wo: (radiance reflected towards wo, rays traced) -> vec4. Shadow
    rays look through cut-out surfaces (surface.shadow_blocked; row, c: their hash's texel).

    Every light sample (light_sample) shares one shadow ray and one BSDF evaluation below: each
    call site of a traversal is a copy of the BVH walk inlined into the kernel, and under the
    path tracer's register cap everything live across each copy is spilled around it (three call
    sites cost 2 x 3 walks; docs/path_tracing.md, "Registers and spills")."""
    out = wp.vec3(0.0)
    rays = float(0.0)
    eps = wp.length(origin - s.p)
    for i in range(lit.num_lights + 2):
        l, tmax, le, pl, fall, salt, ok = light_sample(g, ps, lit, s, origin, eps, seed, index, k, i)
        if not ok:
            continue
        rays += 1.0
        if shadow_blocked(g, origin, l, tmax, row, c, salt):
            continue
        nl = wp.dot(s.n, l)
        fb = bsdf_eval(s.n, wo, l, s.base, s.metallic, s.roughness, s.specular)
        w = nl * fall
        if pl >= 0.0:
            pb = bsdf_pdf(s.n, wo, l, s.base, s.metallic, s.roughness, s.specular)
            w = nl * mis_weight(ps.strategy, pl, pb, True) / pl
        out += w * wp.cw_mul(fb, le)
    return wp.vec4(out[0], out[1], out[2], rays)


@wp.struct
class PathVertex:
    """A path between two of its steps (path_arrive, path_shade, path_bounce): what the
    megakernel's loop carries in registers, and what the wavefront (path_wavefront.py) keeps in
    an array between its launches, so both draw the same samples and add the same terms in the
    same order."""

    s: Surface  # the surface the path has reached
    wo: wp.vec3  # towards where it came from
    t: float  # the length of the ray that found s (the shadow-ray offset's float error)
    beta: wp.vec3  # throughput
    radiance: wp.vec3
    rays: float  # traced after the primary
    origin: wp.vec3  # path_shade's bounce ray, which path_extend traces
    l: wp.vec3
    pb: float  # its BSDF pdf (the MIS weight of what it finds)
    alive: int  # 0: the path has ended; its radiance and rays are final
    face: int  # the hit path_arrive makes s of (path_primary's or path_bounce's): triangle,
    bu: float  # its barycentrics, and s.p, l and t its point, the ray's direction and length
    bv: float


@wp.struct
class PathKey:
    """Where a path writes (row, c of the target; salt 1: the inset) and what its samples hash."""

    row: int
    c: int
    salt: int
    hash_c: int  # the column its cut-outs' hashes take: c + salt x the target's width
    seed: wp.uint32


@wp.func
def path_key(tg: Target, row: int, c: int, salt: int):
    k = PathKey()
    width = tg.gb.material.shape[1]
    k.row = row
    k.c = c
    k.salt = salt
    k.hash_c = c + salt * width
    k.seed = texel_seed(row * width + c, salt)
    return k


@wp.func
def path_shade(g: Geometry, ps: PathScene, lit: Lighting, v: PathVertex, depth: int, key: PathKey,
               index: wp.uint32):
    """Vertex `depth`: next-event estimation, then the BSDF-sampled bounce ray (v.origin, v.l);
    alive 0 where none is left to trace."""
    k = depth * DIMS_PER_VERTEX
    s = v.s
    origin = offset_origin(lit, s.p, s.ng, v.t)
    nee = direct_light(g, ps, lit, s, v.wo, origin, key.seed, index, k, key.row, key.hash_c)
    v.radiance += wp.cw_mul(v.beta, wp.vec3(nee[0], nee[1], nee[2]))
    v.rays += nee[3]
    v.alive = 0
    if depth == ps.bounces and ps.num_emit == 0 and ps.env == ENV_NONE:
        return v  # the last bounce's ray only finds light on an emitter or the sky, and there is none
    l = bsdf_sample(s.n, v.wo, s.base, s.metallic, s.roughness, s.specular,
                    sample_3d(key.seed, index, k + 5, ps.alphas))
    nl = wp.dot(s.n, l)
    if nl <= 0.0 or wp.dot(s.ng, l) <= 0.0:
        return v
    pb = bsdf_pdf(s.n, v.wo, l, s.base, s.metallic, s.roughness, s.specular)
    if pb <= 0.0:
        return v
    v.beta = wp.cw_mul(v.beta, bsdf_eval(s.n, v.wo, l, s.base, s.metallic, s.roughness, s.specular)) * (nl / pb)
    v.rays += 1.0
    v.origin = origin
    v.l = l
    v.pb = pb
    v.alive = 1
    return v


@wp.func
def path_bounce(g: Geometry, ps: PathScene, lit: Lighting, v: PathVertex, depth: int, key: PathKey,
                index: wp.uint32):
    """Vertex `depth`'s bounce ray traced (looking past cut-outs as the trace pass does): on a
    miss the sky, MIS-weighted, and alive 0; else the hit, for path_arrive."""
    k = depth * DIMS_PER_VERTEX
    l = v.l
    o = v.origin
    skipped = float(0.0)  # how far o has moved past cut-out hits (as the trace pass does)
    layer = int(0)
    # One traversal call site for the first hit and those past cut-outs (max_t - 0 is max_t):
    # each site is a BVH walk inlined, with the path's live state spilled around it.
    found = bool(False)
    face = int(0)
    hu = float(0.0)
    hv = float(0.0)
    ht = float(0.0)
    while layer <= MAX_LAYERS:  # always: the loop ends at its breaks
        hit = wp.mesh_query_ray(g.mesh, o, l, lit.max_t - skipped)
        found = hit.result
        face = hit.face
        hu = hit.u
        hv = hit.v
        ht = hit.t
        if not found or g.has_cutouts == 0 or layer >= MAX_LAYERS:
            break
        a = hit_rgba(g, face, hu, hv, 0.0, 0.0, 1.0)
        if not cut_out(g, face, a[3], False, False, layer_random(key.row, key.hash_c, k + 3000 + layer)):
            break
        o, skipped = past_cutout(g, o, l, ht, skipped)
        layer += 1
    v.alive = 0
    if not found:
        if ps.env != ENV_NONE:
            le, pl = env_lookup(ps, l)
            v.radiance += wp.cw_mul(v.beta, le) * mis_weight(ps.strategy, v.pb, pl, False)
        return v
    v.s.p = o + ht * l
    v.face = face
    v.bu = hu
    v.bv = hv
    v.t = skipped + ht
    v.alive = 1
    return v


@wp.func
def path_arrive(g: Geometry, ps: PathScene, v: PathVertex, depth: int, key: PathKey, index: wp.uint32):
    """The surface at v's hit: the primary's (depth -1: path_primary's G-buffer hit, seen
    directly), or vertex `depth`'s bounce's, with the emission it finds, MIS-weighted, then
    Russian roulette. alive 0 where the path ends. One call site of surface_at serves both in
    the megakernel (trace_path): each site is a copy of its four texture lookups inlined."""
    l = v.l
    # the primary's base: the trace pass's albedo (base colour x texture at the ray cone's level
    # of detail x COLOR_0), which path_primary put in v.s.base
    s = surface_at(g, ps, v.face, v.bu, v.bv, v.s.p, l, v.s.base, depth < 0)
    if depth < 0:
        v.s = s
        v.wo = -l
        v.radiance = s.emission  # seen directly: no light sampler competes for the camera ray
        return v
    k = depth * DIMS_PER_VERTEX
    v.alive = 0
    e = s.emission
    if e[0] + e[1] + e[2] > 0.0:
        pl = emitter_pdf(ps, v.face, v.t, wp.dot(s.ng, l))
        v.radiance += wp.cw_mul(v.beta, e) * mis_weight(ps.strategy, v.pb, pl, False)
    if depth == ps.bounces:
        return v
    if depth >= RR_FROM_DEPTH:
        q = wp.min(wp.max(wp.max(v.beta[0], v.beta[1]), v.beta[2]), 0.95)
        if sample_1d(key.seed, index, k + 8, ps.alphas) >= q:
            return v
        v.beta = v.beta / q
    v.s = s
    v.wo = -l
    v.alive = 1
    return v


@wp.func
def path_extend(g: Geometry, ps: PathScene, lit: Lighting, v: PathVertex, depth: int, key: PathKey,
                index: wp.uint32):
    """Vertex `depth`'s bounce ray and the surface it finds (the wavefront's extend step)."""
    v = path_bounce(g, ps, lit, v, depth, key, index)
    if v.alive == 0:
        return v
    return path_arrive(g, ps, v, depth, key, index)


@wp.func
def trace_path(g: Geometry, ps: PathScene, lit: Lighting, v: PathVertex, key: PathKey, index: wp.uint32):
    """The whole path from its primary hit (path_primary) in one thread: the megakernel's loop.
    Each pass arrives at a hit (the primary's first), shades it and traces its bounce, so that
    surface_at is inlined once (the wavefront's steps, path_begin and path_extend, call the same
    functions in the same order). path_arrive ends every path at depth `bounces` or before."""
    for depth in range(ps.bounces + 2):
        v = path_arrive(g, ps, v, depth - 1, key, index)
        if v.alive == 0:
            break
        v = path_shade(g, ps, lit, v, depth, key, index)
        if v.alive == 0:
            break
        v = path_bounce(g, ps, lit, v, depth, key, index)
        if v.alive == 0:
            break
    return v


@wp.func
def path_primary(ps: PathScene, e: EyeCamera, tg: Target, row: int, c: int):
    """Texel (row, c)'s path at its G-buffer hit, before path_arrive makes its surface; a miss
    (alive 0) is written here: the background, or the environment along its ray."""
    gb = tg.gb
    m = gb.material[row, c]
    if m < 0:
        col = ps.background
        if m == MAT_MISS and ps.env != ENV_NONE:
            col = env_radiance(ps, wp_oct_decode(gb.geo_normal[row, c]))  # a miss keeps its ray's direction
        tg.color[row, c] = col
        tg.shadow_rays[row, c] = wp.uint8(0)
        return PathVertex()  # alive 0
    v = PathVertex()
    p = gb.position[row, c]
    bary = gb.bary[row, c]
    v.face = gb.face[row, c]
    v.bu = bary[0]
    v.bv = bary[1]
    v.s.p = p
    v.s.base = gb.albedo[row, c]  # path_arrive's primary surface takes it
    v.l = wp.normalize(p - e.origin)
    v.t = gb.depth[row, c]
    v.beta = wp.vec3(1.0)
    v.rays = 0.0
    v.alive = 1
    return v


@wp.func
def path_begin(g: Geometry, ps: PathScene, e: EyeCamera, tg: Target, row: int, c: int):
    """Texel (row, c)'s path at its primary surface (the wavefront's start); alive 0: a miss,
    written."""
    v = path_primary(ps, e, tg, row, c)
    if v.alive == 0:
        return v
    return path_arrive(g, ps, v, -1, PathKey(), wp.uint32(0))


@wp.func
def path_end(tg: Target, key: PathKey, v: PathVertex):
    tg.color[key.row, key.c] = v.radiance
    tg.shadow_rays[key.row, key.c] = wp.uint8(int(wp.min(v.rays, 255.0)))


@wp.func
def path_texel(g: Geometry, ps: PathScene, lit: Lighting, e: EyeCamera, index: wp.uint32, tg: Target, row: int, c: int,
               salt: int):
    v = path_primary(ps, e, tg, row, c)
    if v.alive == 0:
        return
    key = path_key(tg, row, c, salt)
    path_end(tg, key, trace_path(g, ps, lit, v, key, index))


@wp.func
def path_eye(eyes: wp.array(dtype=EyeCamera), walk: TexelWalk, inset: Target, t: wp.vec3i):
    """The eye of texel t = (row, column, 1 for the inset), as launch_texel or trace_item give it;
    -1: no path for this thread (row -1, or under the inset, which InsetFill writes)."""
    if t[0] < 0:
        return -1
    if t[2] != 0:
        return eye_of(t[1], inset.gb.material.shape[0])[0]
    ex = eye_of(t[1], walk.cols)
    if t[1] - ex[1] < eyes[ex[0]].inset_c0:
        return -1
    return ex[0]


@wp.func
def path_item(g: Geometry, ps: PathScene, lit: Lighting, eyes: wp.array(dtype=EyeCamera), index: wp.uint32,
              walk: TexelWalk, buf: Target, inset: Target, t: wp.vec3i):
    """The path from the G-buffer hit of a thread's texel t (path_eye): both megakernels' one body."""
    eye = path_eye(eyes, walk, inset, t)
    if eye < 0:
        return
    if t[2] != 0:
        path_texel(g, ps, lit, eyes[eye], index, inset, t[0], t[1], 1)
    else:
        path_texel(g, ps, lit, eyes[eye], index, buf, t[0], t[1], 0)


@functools.cache
def path_kernel(max_registers: int | None = None):
    def path_trace(g: Geometry, ps: PathScene, lit: Lighting, eyes: wp.array(dtype=EyeCamera),
                   temporal: wp.array(dtype=TemporalParams), walk: TexelWalk, buf: Target, inset: Target):
        t = launch_texel(wp.tid(), walk, buf.gb, inset.gb)
        path_item(g, ps, lit, eyes, wp.uint32(temporal[0].sample_index), walk, buf, inset, t)

    from .device import capped_kernel

    return capped_kernel(path_trace, "path_trace", max_registers)


@functools.cache
def trace_path_kernel(max_registers: int | None = None, persistent: bool = False):
    """The primary trace (trace.trace_item, writing the whole G-buffer) and then the path
    (path_item, which reads the hit back from the G-buffer just written: the same frame as the two
    launches, bit for bit), in one thread per texel: no second launch, and no second launch's
    tail of slow warps. persistent: as trace.trace_kernel's."""

    def trace_gbuffer_path(g: Geometry, ps: PathScene, lit: Lighting, eyes: wp.array(dtype=EyeCamera), m: MapParams,
                           temporal: wp.array(dtype=TemporalParams), walk: TexelWalk, max_t: float, buf: Target,
                           inset: Target):
        item = wp.tid()
        tp = temporal[0]
        index = wp.uint32(tp.sample_index)
        while item < walk.n_items:
            t = trace_item(item, g, eyes, m, tp, walk, max_t, buf, inset)
            path_item(g, ps, lit, eyes, index, walk, buf, inset, t)
            item = next_item(walk, wp.static(persistent))

    from .device import capped_kernel

    return capped_kernel(trace_gbuffer_path, "trace_gbuffer_path", max_registers, "_persistent" if persistent else "")


PATH_OUTPUTS = (Resource("color", BUFFER, wp.vec3, "linear radiance"),
                Resource("shadow_rays", BUFFER, wp.uint8,
                         "rays traced after the primary (NEE and bounces), capped at 255"),
                Resource("inset_color", INSET, wp.vec3), Resource("inset_shadow_rays", INSET, wp.uint8))


def path_threads(ctx: Context, n: int) -> int:
    """Threads of a persistent path launch of n items: those the GPU keeps resident at the path
    tracer's register cap (not the trace's)."""
    capped = dataclasses.replace(ctx.launch, max_registers=ctx.launch.path_max_registers)
    return min(n, resident_threads(capped, wp.get_device(ctx.device).sm_count))


class PathTracePass(Pass):
    name = "path"
    fused = False
    wavefront = False

    def enabled(self, plan) -> bool:
        return plan.shading == "path" and plan.path_fused == self.fused and plan.path_wavefront == self.wavefront

    def reflect(self, plan) -> Reflection:
        names = ("position", "normal", "albedo", "depth", "material", "geo_normal", "face", "bary")
        return Reflection(inputs=("eyes", "scene", *names, *("inset_" + n for n in names)), outputs=PATH_OUTPUTS)

    def bind_path(self, ctx: Context) -> None:
        self.ps = ctx.scene.path_scene()
        self.ps.bounces = ctx.plan.bounces  # a launch copies the struct: this pass's value
        self.walk = texel_walk(ctx)

    def bind(self, ctx: Context) -> None:
        self.bind_path(ctx)
        self.inputs = [ctx.scene.geometry, self.ps, ctx.scene.lighting, ctx.eyes, ctx.temporal_params, self.walk,
                       target_of(ctx.buffers), target_of(ctx.buffers, "inset_")]

    def execute(self, ctx: Context) -> None:
        wp.launch(path_kernel(ctx.launch.path_max_registers), dim=self.walk.n_items, device=ctx.device, block_dim=ctx.launch.block_dim,
                  inputs=self.inputs)


class TraceAndPathPass(PathTracePass):
    """RayTraceGBufferPass and PathTracePass in one launch (Renderer(shading="path",
    path_fused=True)), under the path tracer's register cap: the same frame."""

    name = "gbuffer+path"
    fused = True

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "scene"), outputs=GBUFFER_OUTPUTS + INSET_OUTPUTS + PATH_OUTPUTS)

    def bind(self, ctx: Context) -> None:
        launch = ctx.launch
        self.bind_path(ctx)
        if launch.persistent:
            self.walk.n_resident = path_threads(ctx, self.walk.n_items)
        self.kernel = trace_path_kernel(launch.path_max_registers, launch.persistent)
        self.inputs = [ctx.scene.geometry, self.ps, ctx.scene.lighting, ctx.eyes, map_params(ctx.plan),
                       ctx.temporal_params, self.walk, ctx.scene.max_t, target_of(ctx.buffers),
                       target_of(ctx.buffers, "inset_")]

    def execute(self, ctx: Context) -> None:
        launch_walk(ctx, self.walk, self.kernel, self.inputs)
