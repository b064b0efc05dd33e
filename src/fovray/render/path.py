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
from .path_lights import (emission_at, emitter_pdf, emitter_pick, env_pdf, env_radiance, env_sample, mis_weight,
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
def direct_light(g: Geometry, ps: PathScene, lit: Lighting, s: Surface, wo: wp.vec3, origin: wp.vec3,
                 seed: wp.uint32, index: wp.uint32, k: int, row: int, c: int):
    """NEE at surface s seen from wo: (radiance reflected towards wo, rays traced) -> vec4. Shadow
    rays look through cut-out surfaces (surface.shadow_blocked; row, c: their hash's texel)."""
    out = wp.vec3(0.0)
    rays = float(0.0)
    eps = wp.length(origin - s.p)
    for li in range(lit.num_lights):
        lt = lit.lights[li]
        to, dist, fall = light_toward(lt, origin, lit.max_t, eps)
        nl = wp.dot(s.n, to)
        if nl <= 0.0 or wp.dot(s.ng, to) <= 0.0 or fall <= 0.0:
            continue
        rays += 1.0
        if not shadow_blocked(g, origin, to, dist - eps, row, c, k + li):
            fl = bsdf_eval(s.n, wo, to, s.base, s.metallic, s.roughness, s.specular)
            out += (nl * fall) * wp.cw_mul(fl, lt.intensity)
    if ps.num_emit > 0:
        u = sample_3d(seed, index, k, ps.alphas)
        tri = emitter_pick(ps, u[0])
        b = triangle_point(g, tri, u[1], u[2])
        v = triangle_position(g, tri, b) - origin
        dist = wp.length(v)
        if dist > eps:
            l = v / dist
            nl = wp.dot(s.n, l)
            cos_l = wp.dot(triangle_normal(g, tri), l)
            if nl > 0.0 and wp.dot(s.ng, l) > 0.0 and wp.abs(cos_l) > 1.0e-7:
                le = emission_at(g, ps, tri, b[0], b[1])
                if le[0] + le[1] + le[2] > 0.0:
                    rays += 1.0
                    if not shadow_blocked(g, origin, l, dist * (1.0 - 1.0e-4) - eps, row, c, k + 1000):
                        pl = emitter_pdf(ps, tri, dist, cos_l)
                        pb = bsdf_pdf(s.n, wo, l, s.base, s.metallic, s.roughness, s.specular)
                        fb = bsdf_eval(s.n, wo, l, s.base, s.metallic, s.roughness, s.specular)
                        out += (nl * mis_weight(ps.strategy, pl, pb, True) / pl) * wp.cw_mul(fb, le)
    if ps.env != ENV_NONE:
        l = env_sample(ps, sample_1d(seed, index, k + 3, ps.alphas), sample_1d(seed, index, k + 4, ps.alphas))
        nl = wp.dot(s.n, l)
        pl = env_pdf(ps, l)
        if nl > 0.0 and wp.dot(s.ng, l) > 0.0 and pl > 0.0:
            rays += 1.0
            if not shadow_blocked(g, origin, l, lit.max_t, row, c, k + 2000):
                pb = bsdf_pdf(s.n, wo, l, s.base, s.metallic, s.roughness, s.specular)
                fb = bsdf_eval(s.n, wo, l, s.base, s.metallic, s.roughness, s.specular)
                out += (nl * mis_weight(ps.strategy, pl, pb, True) / pl) * wp.cw_mul(fb, env_radiance(ps, l))
    return wp.vec4(out[0], out[1], out[2], rays)


@wp.struct
class PathVertex:
    """A path between two of its steps (path_shade, path_extend): what the megakernel's loop
    carries in registers, and what the wavefront (path_wavefront.py) keeps in an array between
    its launches, so both draw the same samples and add the same terms in the same order."""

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
def path_start(s0: Surface, d: wp.vec3, t0: float):
    """The path at primary surface s0, hit at distance t0 along d."""
    v = PathVertex()
    v.s = s0
    v.wo = -d
    v.t = t0
    v.radiance = s0.emission  # seen directly: no light sampler competes for the camera ray
    v.beta = wp.vec3(1.0)
    v.rays = 0.0
    v.alive = 1
    return v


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
def path_extend(g: Geometry, ps: PathScene, lit: Lighting, v: PathVertex, depth: int, key: PathKey,
                index: wp.uint32):
    """Vertex `depth`'s bounce ray traced (looking past cut-outs as the trace pass does): the sky
    or the emission it finds, MIS-weighted, and the surface there; then Russian roulette. alive 0
    where the path ends."""
    k = depth * DIMS_PER_VERTEX
    l = v.l
    hit = wp.mesh_query_ray(g.mesh, v.origin, l, lit.max_t)
    o = v.origin
    skipped = float(0.0)  # how far o has moved past cut-out hits (as the trace pass does)
    layer = int(0)
    while hit.result and g.has_cutouts != 0 and layer < MAX_LAYERS:
        a = hit_rgba(g, hit.face, hit.u, hit.v, 0.0, 0.0, 1.0)
        if not cut_out(g, hit.face, a[3], False, False, layer_random(key.row, key.hash_c, k + 3000 + layer)):
            break
        o, skipped = past_cutout(g, o, l, hit.t, skipped)
        layer += 1
        hit = wp.mesh_query_ray(g.mesh, o, l, lit.max_t - skipped)
    v.alive = 0
    if not hit.result:
        if ps.env != ENV_NONE:
            v.radiance += wp.cw_mul(v.beta, env_radiance(ps, l)) * mis_weight(ps.strategy, v.pb, env_pdf(ps, l), False)
        return v
    p = o + hit.t * l
    s = surface_at(g, ps, hit.face, hit.u, hit.v, p, l)
    e = s.emission
    if e[0] + e[1] + e[2] > 0.0:
        pl = emitter_pdf(ps, hit.face, skipped + hit.t, wp.dot(s.ng, l))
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
    v.t = skipped + hit.t
    v.alive = 1
    return v


@wp.func
def trace_path(g: Geometry, ps: PathScene, lit: Lighting, v: PathVertex, key: PathKey, index: wp.uint32):
    """The whole path from its start (path_start) in one thread: the megakernel's loop."""
    for depth in range(ps.bounces + 1):
        v = path_shade(g, ps, lit, v, depth, key, index)
        if v.alive == 0:
            break
        v = path_extend(g, ps, lit, v, depth, key, index)
        if v.alive == 0:
            break
    return v


@wp.func
def path_begin(g: Geometry, ps: PathScene, e: EyeCamera, tg: Target, row: int, c: int):
    """Texel (row, c)'s path at its G-buffer hit; a miss (alive 0) is written here: the
    background, or the environment along its ray."""
    gb = tg.gb
    m = gb.material[row, c]
    if m < 0:
        col = ps.background
        if m == MAT_MISS and ps.env != ENV_NONE:
            col = env_radiance(ps, wp_oct_decode(gb.geo_normal[row, c]))  # a miss keeps its ray's direction
        tg.color[row, c] = col
        tg.shadow_rays[row, c] = wp.uint8(0)
        return PathVertex()  # alive 0
    p = gb.position[row, c]
    d = wp.normalize(p - e.origin)
    bary = gb.bary[row, c]
    s = surface_at(g, ps, gb.face[row, c], bary[0], bary[1], p, d)
    # the trace pass's albedo: base colour x texture at the ray cone's level of detail x COLOR_0
    s.base = gb.albedo[row, c]
    return path_start(s, d, gb.depth[row, c])


@wp.func
def path_end(tg: Target, key: PathKey, v: PathVertex):
    tg.color[key.row, key.c] = v.radiance
    tg.shadow_rays[key.row, key.c] = wp.uint8(int(wp.min(v.rays, 255.0)))


@wp.func
def path_texel(g: Geometry, ps: PathScene, lit: Lighting, e: EyeCamera, index: wp.uint32, tg: Target, row: int, c: int,
               salt: int):
    v = path_begin(g, ps, e, tg, row, c)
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
