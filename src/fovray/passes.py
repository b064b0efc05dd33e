"""The frame's passes as Warp kernels. Each reads and writes named buffers and does one thing:

  RayTraceGBufferPass   eyes, BVH, materials     -> position, normal, albedo, depth, material
  LambertianShadowPass  G-buffer, lights, BVH    -> linear colour (or fused into the trace launch)
  InsetFill             inset G-buffer, colour   -> the buffer's texels under the inset (log-polar)
  PeripheryBlur         colour, material         -> colour (log-polar only; sigma grows with u)
  InversePolarPass      colour (+ lens)          -> display RGBA8 (sRGB), both eyes side by side
  ResampleAovPass       G-buffer                 -> display-layout AOVs (on request only)

Buffers hold both eyes side by side: shape (rows, 2 * cols), eye = column // cols. With foveation
off, rows x cols is the display (H x W); with it on, the log-polar buffer (h x w, row = v, column = u).
Every launch covers both eyes; the thread index picks the eye.

The foveal inset (log-polar only, optional): near the gaze the log-polar buffer has more texels
than the display has pixels, so those texels are not traced. A small Cartesian buffer (S x S per
eye, about floor(gaze)) takes one ray per display pixel within the inset radius instead, in the
same launches as the buffer (threads past the buffer's take the inset); InsetFill then copies
the inset into the buffer's skipped texels, and the inverse pass reads the inset directly there.
"""

from __future__ import annotations

import functools

import warp as wp

from .foveation import INSET_MARGIN, wp_buffer_to_display, wp_display_to_buffer, wp_lens_source, wp_texel_spacing

# Forward rendering only: no adjoint kernels (halves compile time on the CPU). Fast math on CUDA:
# the map's log/pow/atan2 and the sRGB curve run per texel and per display pixel.
MODULE_OPTIONS = {"enable_backward": False, "fast_math": True}
wp.set_module_options(MODULE_OPTIONS)

MODE_CARTESIAN = wp.constant(0)
MODE_LOGPOLAR = wp.constant(1)

MAT_MISS = wp.constant(-1)  # ray left the scene
MAT_SKIPPED = wp.constant(-2)  # log-polar texel whose display point lies off the display: no ray traced

OPAQUE = wp.constant(wp.uint32(0xFF000000))  # alpha byte of RGBA8

LIGHT_POINT = wp.constant(0)
LIGHT_DIRECTIONAL = wp.constant(1)


@wp.struct
class EyeParams:
    """Everything a kernel needs to know about one eye for this frame."""

    origin: wp.vec3
    forward: wp.vec3
    right: wp.vec3
    up: wp.vec3
    inv_focal: float  # 1 / focal length in pixels
    width: float  # display, per eye
    height: float
    gaze: wp.vec2  # display pixels
    L: float  # ln(max gaze-to-corner distance)
    alpha: float
    inv_alpha: float
    bw: float  # log-polar buffer, per eye
    bh: float
    s_fovea: float  # u / w at the fovea's edge: the periphery blur starts there
    k1: float  # lens (k1 = k2 = 0: no lens)
    k2: float
    lens_norm: float  # pixels at normalised radius 1
    inset_r: float  # foveal inset radius in display pixels (0: no inset this frame)
    inset_x0: int  # display pixel of the inset's texel (0, 0)
    inset_y0: int
    inset_c0: int  # first buffer column traced; the columns before it are filled from the inset


@wp.struct
class Light:
    kind: int
    position: wp.vec3
    to_light: wp.vec3  # directional: unit vector towards the light
    intensity: wp.vec3


@wp.struct
class Geometry:
    """The scene on the device: the BVH plus what shading needs at a hit."""

    mesh: wp.uint64
    indices: wp.array(dtype=wp.int32)
    normals: wp.array(dtype=wp.vec3)  # per vertex; used only if has_normals
    uvs: wp.array(dtype=wp.vec2)  # per vertex; used only if has_uvs
    tri_material: wp.array(dtype=wp.int32)
    base_color: wp.array(dtype=wp.vec4)  # per material
    tex_id: wp.array(dtype=wp.int32)  # per material, -1 none
    tex_info: wp.array(dtype=wp.vec3i)  # per texture: offset into texels, width, height
    texels: wp.array(dtype=wp.vec4)  # all textures, linear RGBA, row-major, top row first
    has_normals: int
    has_uvs: int


@wp.struct
class GBuffer:
    """What RayTraceGBufferPass writes per texel, for deferred shading."""

    position: wp.array2d(dtype=wp.vec3)  # world hit point (NaN for misses)
    normal: wp.array2d(dtype=wp.vec3)  # shading normal, facing the ray
    albedo: wp.array2d(dtype=wp.vec3)  # base colour x texture, linear
    depth: wp.array2d(dtype=float)  # distance along the ray (inf for misses)
    material: wp.array2d(dtype=wp.int32)  # material id, MAT_MISS or MAT_SKIPPED


# ---------------------------------------------------------------------------------------------
# Ray generation: a buffer texel -> a display point -> the eye's ray
# ---------------------------------------------------------------------------------------------


@wp.func
def raygen_cartesian(col: int, row: int, e: EyeParams):
    return wp.vec2(float(col) + 0.5, float(row) + 0.5)


@wp.func
def raygen_logpolar(col: int, row: int, e: EyeParams):
    return wp_buffer_to_display(float(col) + 0.5, float(row) + 0.5, e.bw, e.bh, e.L, e.inv_alpha, e.gaze)


@wp.func
def logpolar_texel_needed(col: int, p: wp.vec2, e: EyeParams):
    """A texel is traced if its display point, grown by two texel spacings, touches the display:
    the inverse pass's bilinear taps at the display's edge must all be traced."""
    spacing = wp_texel_spacing(float(col) + 0.5, e.bw, e.bh, e.L, e.inv_alpha)
    margin = 2.0 * wp.max(spacing[0], spacing[1]) + 1.0
    return p[0] > -margin and p[0] < e.width + margin and p[1] > -margin and p[1] < e.height + margin


@wp.func
def eye_ray(e: EyeParams, p: wp.vec2):
    a = (p[0] - 0.5 * e.width) * e.inv_focal
    b = -(p[1] - 0.5 * e.height) * e.inv_focal
    return wp.normalize(e.forward + a * e.right + b * e.up)


@wp.func
def sample_texture(g: Geometry, tex: int, uv: wp.vec2):
    """Bilinear, repeating; uv in glTF convention (v down, row 0 = top of the image)."""
    info = g.tex_info[tex]
    tw = info[1]
    th = info[2]
    x = (uv[0] - wp.floor(uv[0])) * float(tw) - 0.5
    y = (uv[1] - wp.floor(uv[1])) * float(th) - 0.5
    x0 = int(wp.floor(x))
    y0 = int(wp.floor(y))
    fx = x - float(x0)
    fy = y - float(y0)
    x0 = (x0 % tw + tw) % tw
    y0 = (y0 % th + th) % th
    x1 = (x0 + 1) % tw
    y1 = (y0 + 1) % th
    o = info[0]
    c00 = g.texels[o + y0 * tw + x0]
    c10 = g.texels[o + y0 * tw + x1]
    c01 = g.texels[o + y1 * tw + x0]
    c11 = g.texels[o + y1 * tw + x1]
    return (c00 * (1.0 - fx) + c10 * fx) * (1.0 - fy) + (c01 * (1.0 - fx) + c11 * fx) * fy


@wp.func
def texel_of(tid: int, rows: int, cols2: int, tile_w: int, tile_h: int):
    """Thread -> (row, column). Threads of a warp take a tile_w x tile_h block of texels rather
    than a 32-texel line: in the log-polar periphery a line spans hundreds of display pixels and
    its rays diverge through the BVH. tile_w = 0: plain row-major order. (-1, -1): no texel (the
    launch covers whole tiles)."""
    t = wp.vec2i(tid / cols2, tid - (tid / cols2) * cols2)
    if tile_w != 0:
        n = tile_w * tile_h
        tile = tid / n
        inner = tid - tile * n
        tiles_x = (cols2 + tile_w - 1) / tile_w
        ty = tile / tiles_x
        t = wp.vec2i(ty * tile_h + inner / tile_w, (tile - ty * tiles_x) * tile_w + inner - (inner / tile_w) * tile_w)
    if t[0] >= rows or t[1] >= cols2:
        return wp.vec2i(-1, -1)
    return t


@wp.func
def launch_texel(tid: int, n_buffer: int, gb: GBuffer, inset: GBuffer, tile_w: int, tile_h: int):
    """Thread of a trace or shade launch -> (row, column, 1 for an inset texel else 0): threads
    [0, n_buffer) take the buffer, the rest the inset. Row -1: no texel."""
    if tid >= n_buffer:
        t = texel_of(tid - n_buffer, inset.material.shape[0], inset.material.shape[1], tile_w, tile_h)
        return wp.vec3i(t[0], t[1], 1)
    t = texel_of(tid, gb.material.shape[0], gb.material.shape[1], tile_w, tile_h)
    return wp.vec3i(t[0], t[1], 0)


@wp.func
def inset_point(e: EyeParams, row: int, col: int):
    """Inset texel (row, col) of one eye -> the centre of the display pixel it holds."""
    return wp.vec2(float(e.inset_x0 + col) + 0.5, float(e.inset_y0 + row) + 0.5)


@wp.func
def inset_texel_needed(e: EyeParams, p: wp.vec2):
    """Traced if on the display and within the inset radius (+ the margin its bilinear taps need)."""
    d = p - e.gaze
    rr = e.inset_r + INSET_MARGIN
    return e.inset_r > 0.0 and wp.dot(d, d) < rr * rr and p[0] > 0.0 and p[0] < e.width and p[1] > 0.0 and p[1] < e.height


@wp.func
def in_inset(e: EyeParams, q: wp.vec2):
    d = q - e.gaze
    return e.inset_r > 0.0 and wp.dot(d, d) < e.inset_r * e.inset_r


@wp.func
def inset_pixel_of(e: EyeParams, eye: int, q: wp.vec2, side: int):
    """(row, column) of the inset texel holding the display pixel that contains point q."""
    i = wp.clamp(int(wp.floor(q[1])) - e.inset_y0, 0, side - 1)
    return wp.vec2i(i, eye * side + wp.clamp(int(wp.floor(q[0])) - e.inset_x0, 0, side - 1))


@wp.func
def copy_texel(src: GBuffer, i: int, j: int, dst: GBuffer, row: int, c: int):
    dst.position[row, c] = src.position[i, j]
    dst.normal[row, c] = src.normal[i, j]
    dst.albedo[row, c] = src.albedo[i, j]
    dst.depth[row, c] = src.depth[i, j]
    dst.material[row, c] = src.material[i, j]


@wp.func
def mark_untraced(gb: GBuffer, row: int, c: int, material: int):
    gb.material[row, c] = material
    gb.depth[row, c] = wp.inf
    gb.position[row, c] = wp.vec3(wp.nan)


@wp.func
def trace_texel(g: Geometry, e: EyeParams, p: wp.vec2, max_t: float, gb: GBuffer, row: int, c: int):
    """The closest hit of the eye's ray through display point p, into G-buffer texel (row, c)."""
    d = eye_ray(e, p)
    hit = wp.mesh_query_ray(g.mesh, e.origin, d, max_t)
    if not hit.result:
        mark_untraced(gb, row, c, MAT_MISS)
        gb.normal[row, c] = wp.vec3(0.0)
        gb.albedo[row, c] = wp.vec3(0.0)
        return
    f = hit.face
    i0 = g.indices[3 * f]
    i1 = g.indices[3 * f + 1]
    i2 = g.indices[3 * f + 2]
    b0 = 1.0 - hit.u - hit.v  # Warp's barycentrics: u weights vertex 0, v vertex 1
    n = hit.normal
    if g.has_normals != 0:
        ns = hit.u * g.normals[i0] + hit.v * g.normals[i1] + b0 * g.normals[i2]
        if wp.length(ns) > 1.0e-8:
            n = wp.normalize(ns)
    if wp.dot(n, d) > 0.0:  # face the ray: scenes are double-sided
        n = -n
    m = g.tri_material[f]
    c4 = g.base_color[m]
    tex = g.tex_id[m]
    if tex >= 0 and g.has_uvs != 0:
        uv = hit.u * g.uvs[i0] + hit.v * g.uvs[i1] + b0 * g.uvs[i2]
        c4 = wp.cw_mul(c4, sample_texture(g, tex, uv))
    gb.position[row, c] = e.origin + hit.t * d
    gb.normal[row, c] = n
    gb.albedo[row, c] = wp.vec3(c4[0], c4[1], c4[2])
    gb.depth[row, c] = hit.t
    gb.material[row, c] = m


@wp.struct
class Lighting:
    """What shading needs besides the G-buffer."""

    mesh: wp.uint64  # for shadow rays
    lights: wp.array(dtype=Light)
    num_lights: int
    ambient: float
    background: wp.vec3
    eps: float  # shadow-ray offset along the normal
    max_t: float


@wp.func
def shade_texel(lit: Lighting, count: int, counter: int, gb: GBuffer, color: wp.array2d(dtype=wp.vec3),
                shadow_rays: wp.array(dtype=wp.int32), row: int, c: int):
    """albedo * (ambient + sum over lights of visibility * I * n.l [/ d^2]) for texel (row, c)."""
    if gb.material[row, c] < 0:
        color[row, c] = lit.background
        return
    p = gb.position[row, c]
    n = gb.normal[row, c]
    a = gb.albedo[row, c]
    origin = p + lit.eps * n  # offset against self-intersection, along the ray-facing normal
    radiance = lit.ambient * a
    for k in range(lit.num_lights):
        lt = lit.lights[k]
        to = lt.to_light
        dist = lit.max_t
        falloff = float(1.0)
        if lt.kind == LIGHT_POINT:
            v = lt.position - origin
            dist = wp.length(v)
            to = v / dist
            falloff = 1.0 / (dist * dist)
        ndl = wp.dot(n, to)
        if ndl > 0.0:
            if count != 0:
                wp.atomic_add(shadow_rays, counter, 1)
            if not wp.mesh_query_ray_anyhit(lit.mesh, origin, to, dist - lit.eps):
                radiance += (ndl * falloff) * wp.cw_mul(a, lt.intensity)
    color[row, c] = radiance


@wp.func
def gbuffer_texel(g: Geometry, e: EyeParams, p: wp.vec2, traced: bool, max_t: float, count: int, counter: int,
                  primary_rays: wp.array(dtype=wp.int32), gb: GBuffer, row: int, c: int):
    """One texel of the trace launch: the closest hit, or MAT_SKIPPED where no ray is needed."""
    if traced:
        if count != 0:
            wp.atomic_add(primary_rays, counter, 1)
        trace_texel(g, e, p, max_t, gb, row, c)
    else:
        mark_untraced(gb, row, c, MAT_SKIPPED)


# The trace and shade kernels are specialised at compile time (shading fused in or not, a
# register cap or not): a runtime flag would cost the plain trace kernel the shading code's
# registers, and registers decide how many warps an SM keeps in flight to hide the BVH's
# memory latency. Each variant is its own module, compiled only when a renderer asks for it.


@functools.cache
def trace_kernel(fused: bool = False, max_registers: int | None = None):
    """RayTraceGBufferPass: one closest-hit ray per texel, both eyes and the inset in one launch.
    Threads [0, n_buffer) take the buffer, the rest the inset (rows counted after the buffer's).
    fused: LambertianShadowPass runs in the same thread on the texel just traced, which saves the
    G-buffer's read-back and a second launch (the G-buffer is still written)."""

    def trace_gbuffer(
        g: Geometry,
        eyes: wp.array(dtype=EyeParams),
        mode: int,
        cols: int,
        tile_w: int,
        tile_h: int,
        max_t: float,
        count: int,
        n_buffer: int,
        lit: Lighting,
        gb: GBuffer,
        inset: GBuffer,
        color: wp.array2d(dtype=wp.vec3),
        inset_color: wp.array2d(dtype=wp.vec3),
        primary_rays: wp.array(dtype=wp.int32),
        shadow_rays: wp.array(dtype=wp.int32),
    ):
        t = launch_texel(wp.tid(), n_buffer, gb, inset, tile_w, tile_h)
        if t[0] < 0:
            return
        row = t[0]
        c = t[1]
        if t[2] != 0:
            side = inset.material.shape[0]
            eye = c / side
            e = eyes[eye]
            p = inset_point(e, row, c - eye * side)
            counter = gb.material.shape[0] + row
            gbuffer_texel(g, e, p, inset_texel_needed(e, p), max_t, count, counter, primary_rays, inset, row, c)
            if wp.static(fused):
                shade_texel(lit, count, counter, inset, inset_color, shadow_rays, row, c)
            return
        eye = c / cols
        col = c - eye * cols
        e = eyes[eye]
        p = wp.vec2()
        traced = bool(True)
        if mode == MODE_CARTESIAN:
            p = raygen_cartesian(col, row, e)
        else:
            if col < e.inset_c0:
                return  # under the inset: InsetFill writes it
            p = raygen_logpolar(col, row, e)
            traced = logpolar_texel_needed(col, p, e)
        gbuffer_texel(g, e, p, traced, max_t, count, row, primary_rays, gb, row, c)
        if wp.static(fused):
            shade_texel(lit, count, row, gb, color, shadow_rays, row, c)

    name = "trace_gbuffer" + ("_shade" if fused else "") + (f"_r{max_registers}" if max_registers else "")
    return wp.kernel(trace_gbuffer, name=name, module="unique", module_options=MODULE_OPTIONS,
                     cuda_max_registers=max_registers)


@functools.cache
def shade_kernel(max_registers: int | None = None):
    """LambertianShadowPass: one shadow ray per light per texel; the buffer and the inset in one
    launch. Texels under the inset are skipped (InsetFill gives them the inset's colour)."""

    def shade_lambert(
        lit: Lighting,
        count: int,
        tile_w: int,
        tile_h: int,
        n_buffer: int,
        eyes: wp.array(dtype=EyeParams),
        cols: int,
        gb: GBuffer,
        inset: GBuffer,
        color: wp.array2d(dtype=wp.vec3),
        inset_color: wp.array2d(dtype=wp.vec3),
        shadow_rays: wp.array(dtype=wp.int32),
    ):
        t = launch_texel(wp.tid(), n_buffer, gb, inset, tile_w, tile_h)
        if t[0] < 0:
            return
        if t[2] != 0:
            shade_texel(lit, count, gb.material.shape[0] + t[0], inset, inset_color, shadow_rays, t[0], t[1])
            return
        eye = t[1] / cols
        if t[1] - eye * cols < eyes[eye].inset_c0:  # 0 without an inset (and at full resolution)
            return
        shade_texel(lit, count, t[0], gb, color, shadow_rays, t[0], t[1])

    name = "shade_lambert" + (f"_r{max_registers}" if max_registers else "")
    return wp.kernel(shade_lambert, name=name, module="unique", module_options=MODULE_OPTIONS,
                     cuda_max_registers=max_registers)


@wp.kernel
def fill_from_inset(
    eyes: wp.array(dtype=EyeParams),
    cols: int,
    fill_cols: int,
    gbuffer_too: int,
    inset: GBuffer,
    inset_color: wp.array2d(dtype=wp.vec3),
    gb: GBuffer,
    color: wp.array2d(dtype=wp.vec3),
):
    """InsetFill: each buffer texel under the inset (column < inset_c0) takes the colour and
    material of the inset pixel its display point falls in, so the buffer is whole for the blur;
    with gbuffer_too, also its position, normal, albedo and depth (only when someone reads the
    buffer: that is most of the buffer's bytes). Launched over (rows, 2 * fill_cols)."""
    row, k = wp.tid()
    eye = k / fill_cols
    col = k - eye * fill_cols
    e = eyes[eye]
    if col >= e.inset_c0:
        return
    c = eye * cols + col
    p = raygen_logpolar(col, row, e)
    if not logpolar_texel_needed(col, p, e):
        if gbuffer_too != 0:
            mark_untraced(gb, row, c, MAT_SKIPPED)
        else:
            gb.material[row, c] = MAT_SKIPPED
        return
    t = inset_pixel_of(e, eye, p, inset.material.shape[0])
    color[row, c] = inset_color[t[0], t[1]]
    if gbuffer_too != 0:
        copy_texel(inset, t[0], t[1], gb, row, c)
    else:
        gb.material[row, c] = inset.material[t[0], t[1]]


@wp.func
def blur_sigma(col: int, e: EyeParams, strength: float):
    s = (float(col) + 0.5) / e.bw
    return strength * wp.clamp((s - e.s_fovea) / wp.max(1.0 - e.s_fovea, 1.0e-6), 0.0, 1.0)


@wp.kernel
def blur_logpolar(
    eyes: wp.array(dtype=EyeParams),
    cols: int,
    strength: float,
    along_v: int,
    material: wp.array2d(dtype=wp.int32),
    src: wp.array2d(dtype=wp.vec3),
    dst: wp.array2d(dtype=wp.vec3),
):
    """PeripheryBlur, one separable direction: along u (clamped) or v (wrapping in angle).
    Untraced texels carry no weight, so the display's edge does not bleed background."""
    row, c = wp.tid()
    eye = c / cols
    col = c - eye * cols
    e = eyes[eye]
    sigma = blur_sigma(col, e, strength)
    if sigma < 0.25 or material[row, c] == MAT_SKIPPED:
        dst[row, c] = src[row, c]
        return
    radius = wp.min(int(wp.ceil(3.0 * sigma)), 12)
    rows = int(e.bh)
    acc = wp.vec3(0.0)
    wsum = float(0.0)
    for k in range(-radius, radius + 1):
        rr = row
        cc = col
        if along_v != 0:
            rr = ((row + k) % rows + rows) % rows
        else:
            cc = wp.clamp(col + k, 0, cols - 1)
        ci = eye * cols + cc
        if material[rr, ci] != MAT_SKIPPED:
            wk = wp.exp(-0.5 * float(k * k) / (sigma * sigma))
            acc += wk * src[rr, ci]
            wsum += wk
    dst[row, c] = acc / wsum


@wp.func
def srgb_encode(x: float):
    x = wp.clamp(x, 0.0, 1.0)
    if x <= 0.0031308:
        return 12.92 * x
    return 1.055 * wp.pow(x, 1.0 / 2.4) - 0.055


@wp.func
def pack_rgba8(c: wp.vec3):
    r = wp.uint32(srgb_encode(c[0]) * 255.0 + 0.5)
    g = wp.uint32(srgb_encode(c[1]) * 255.0 + 0.5)
    b = wp.uint32(srgb_encode(c[2]) * 255.0 + 0.5)
    return r | (g << wp.uint32(8)) | (b << wp.uint32(16)) | OPAQUE


@wp.func
def display_source(x: float, y: float, e: EyeParams):
    """Panel pixel -> the point of the undistorted eye image it shows (identity without a lens)."""
    if e.k1 == 0.0 and e.k2 == 0.0:
        return wp.vec2(x, y)
    return wp_lens_source(x, y, 0.5 * e.width, 0.5 * e.height, e.lens_norm, e.k1, e.k2)


@wp.func
def sample_bilinear(src: wp.array2d(dtype=wp.vec3), eye: int, cols: int, rows: int, tx: float, ty: float, wrap_rows: int):
    """Bilinear tap at texel coordinates (tx, ty) of one eye (texel centres at integers).
    Columns clamp; rows clamp or wrap (the log-polar angle), so theta = 0 blends first and last rows."""
    tx = wp.clamp(tx, 0.0, float(cols - 1))
    if wrap_rows == 0:
        ty = wp.clamp(ty, 0.0, float(rows - 1))
    x0 = int(wp.floor(tx))
    y0 = int(wp.floor(ty))
    fx = tx - float(x0)
    fy = ty - float(y0)
    x1 = wp.min(x0 + 1, cols - 1)
    y1 = y0 + 1
    if wrap_rows != 0:  # ty in [-0.5, rows - 0.5): one step of wrap each way, no integer modulo
        if y0 < 0:
            y0 = y0 + rows
        if y1 >= rows:
            y1 = y1 - rows
    else:
        y1 = wp.min(y1, rows - 1)
    o = eye * cols
    top = src[y0, o + x0] * (1.0 - fx) + src[y0, o + x1] * fx
    bot = src[y1, o + x0] * (1.0 - fx) + src[y1, o + x1] * fx
    return top * (1.0 - fy) + bot * fy


@wp.kernel
def resolve_display(
    eyes: wp.array(dtype=EyeParams),
    mode: int,
    cols: int,
    rows: int,
    width: int,
    color: wp.array2d(dtype=wp.vec3),
    inset_color: wp.array2d(dtype=wp.vec3),
    out: wp.array2d(dtype=wp.uint32),
):
    """InversePolarPass: per display pixel, lens warp then a bilinear lookup in the shaded buffer
    (or, inside the inset radius, in the inset), sRGB-encoded to RGBA8. With foveation off it is
    an identity copy (bilinear only under a lens)."""
    row, c = wp.tid()
    eye = c / width
    e = eyes[eye]
    x = c - eye * width
    no_lens = e.k1 == 0.0 and e.k2 == 0.0
    if mode == MODE_CARTESIAN and no_lens:  # the pixel itself: skip the four-tap lookup
        out[row, c] = pack_rgba8(color[row, c])
        return
    q = display_source(float(x) + 0.5, float(row) + 0.5, e)
    if q[0] < 0.0 or q[0] > e.width or q[1] < 0.0 or q[1] > e.height:
        out[row, c] = OPAQUE  # outside the rendered field: black
        return
    rgb = wp.vec3()
    if mode == MODE_CARTESIAN:
        rgb = sample_bilinear(color, eye, cols, rows, q[0] - 0.5, q[1] - 0.5, 0)
    elif in_inset(e, q):
        side = inset_color.shape[0]
        if no_lens:
            rgb = inset_color[row - e.inset_y0, eye * side + x - e.inset_x0]
        else:
            rgb = sample_bilinear(inset_color, eye, side, side, q[0] - 0.5 - float(e.inset_x0), q[1] - 0.5 - float(e.inset_y0), 0)
    else:
        t = wp_display_to_buffer(q[0], q[1], e.bw, e.bh, e.L, e.alpha, e.gaze)
        rgb = sample_bilinear(color, eye, cols, rows, t[0] - 0.5, t[1] - 0.5, 1)
    out[row, c] = pack_rgba8(rgb)


@wp.func
def nearest_texel(mode: int, e: EyeParams, x: float, y: float, cols: int, rows: int):
    t = wp.vec2(x, y)
    if mode == MODE_LOGPOLAR:
        t = wp_display_to_buffer(x, y, e.bw, e.bh, e.L, e.alpha, e.gaze)
    i = wp.clamp(int(wp.floor(t[0])), 0, cols - 1)
    j = int(wp.floor(t[1]))
    if mode == MODE_LOGPOLAR:
        j = (j % rows + rows) % rows
    else:
        j = wp.clamp(j, 0, rows - 1)
    return wp.vec2i(i, j)


@wp.func
def display_texel(mode: int, e: EyeParams, eye: int, x: float, y: float, cols: int, rows: int):
    """(row, column) of the buffer texel nearest to what panel point (x, y) of `eye` shows (after
    the lens), or (-1, -1) outside the lens's field (black in the image)."""
    q = display_source(x, y, e)
    if q[0] < 0.0 or q[0] > e.width or q[1] < 0.0 or q[1] > e.height:
        return wp.vec2i(-1, -1)
    t = nearest_texel(mode, e, q[0], q[1], cols, rows)
    return wp.vec2i(t[1], eye * cols + t[0])


@wp.kernel
def resample_aovs(
    eyes: wp.array(dtype=EyeParams),
    mode: int,
    cols: int,
    rows: int,
    width: int,
    src: GBuffer,
    inset: GBuffer,
    dst: GBuffer,
):
    """ResampleAovPass: G-buffer -> display layout, nearest texel (blending depths or normals
    across an edge would invent geometry); inside the inset radius, the inset's own pixel.
    Not part of the frame's hot path."""
    row, c = wp.tid()
    eye = c / width
    e = eyes[eye]
    x = float(c - eye * width) + 0.5
    y = float(row) + 0.5
    q = display_source(x, y, e)
    if mode == MODE_LOGPOLAR and in_inset(e, q):
        i = inset_pixel_of(e, eye, q, inset.material.shape[0])
        copy_texel(inset, i[0], i[1], dst, row, c)
        return
    t = display_texel(mode, e, eye, x, y, cols, rows)
    if t[0] < 0:
        dst.material[row, c] = MAT_MISS  # outside the lens's field: black in the image, a miss here
        return
    copy_texel(src, t[0], t[1], dst, row, c)
