"""InversePolarPass: per display pixel, the lens warp, then a lookup in the shaded buffer (bilinear,
or the plan's 4 x 4 filter in (u, v)) or, inside the inset radius, in the inset, sRGB-encoded to
RGBA8. With the annular map the inset and the buffer are blended over the band [r0, r0 + overlap]
(both hold it), so there is no seam at r0. With foveation off it is an identity copy (bilinear
only under a lens)."""

from __future__ import annotations

import warp as wp

from ..display.transform import DisplayTransform, encode_display
from ..foveation import wp_display_to_annulus, wp_filter_weights, wp_lens_panel, wp_lens_source
from .edge_read import EdgeRead, edge_read_args, reads_samples, sample_edges
from .graph import DISPLAY, Context, Pass, Reflection, Resource
from .structs import MODE_CARTESIAN, OPAQUE, EyeCamera, MapParams, TemporalParams, TexelWalk, map_params
from .texels import (bilinear_cell, eye_of, in_inset, inset_pixel_of, jitter_at, jittered_texel_at, shown_at,
                     texel_depth, texel_walk)


@wp.struct
class ResolveArgs:
    eyes: wp.array(dtype=EyeCamera)
    map: MapParams
    temporal: wp.array(dtype=TemporalParams)
    mode: int
    cols: int
    rows: int
    width: int  # display, per eye
    color: wp.array2d(dtype=wp.vec3)
    inset_color: wp.array2d(dtype=wp.vec3)
    walk: TexelWalk  # for the hidden area
    filter: int  # foveation.FILTERS index: 0 bilinear, 1 Catmull-Rom, 2 Gaussian (log-polar buffer only)
    # with TAA: the G-buffers' distances, for the depth of the texel each pixel shows
    depth: wp.array2d(dtype=float)
    material: wp.array2d(dtype=wp.int32)
    inset_depth: wp.array2d(dtype=float)
    inset_material: wp.array2d(dtype=wp.int32)
    display: DisplayTransform  # exposure and tone mapper of the RGBA8 image
    accumulated: int  # 1: the buffer holds each texel's accumulated box average: read at the centres
    box: int  # 1: supersampling (spp > 1, no TAA): a pixel shows its own jittered sample
    edge: EdgeRead  # on: the edge texels' samples read where they were taken (edge_read="samples")


@wp.func
def display_source(x: float, y: float, e: EyeCamera, m: MapParams):
    """Panel pixel -> the point of the undistorted eye image it shows (identity without a lens)."""
    if m.k1 == 0.0 and m.k2 == 0.0:
        return wp.vec2(x, y)
    return wp_lens_source(x, y, e.lens_cx, e.lens_cy, m.lens_norm, m.k1, m.k2)


@wp.func
def sample_bilinear(src: wp.array2d(dtype=wp.vec3), eye: int, cols: int, rows: int, tx: float, ty: float, wrap_rows: int):
    """Bilinear tap at texel coordinates (tx, ty) of one eye (texel centres at integers). Columns
    clamp; rows clamp or wrap (the log-polar angle), so theta = 0 blends first and last rows."""
    if wrap_rows == 0:
        ty = wp.clamp(ty, 0.0, float(rows - 1))
    x0, y0, fx, fy, x1 = bilinear_cell(tx, ty, cols)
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


@wp.func
def panel_point(p: wp.vec2, e: EyeCamera, m: MapParams):
    """display_source's inverse: the panel point that shows undistorted point p (where TAA's
    history, stored per panel pixel, holds a reprojected surface)."""
    if m.k1 == 0.0 and m.k2 == 0.0:
        return p
    return wp_lens_panel(p[0], p[1], e.lens_cx, e.lens_cy, m.lens_norm, m.k1, m.k2)


@wp.func
def sample_filtered(src: wp.array2d(dtype=wp.vec3), eye: int, cols: int, rows: int, tx: float, ty: float, kind: int):
    """4 x 4 separable filter tap at texel coordinates (tx, ty) of one eye (foveation/filters.py):
    columns clamp, rows wrap (the angle). Clamped at 0: Catmull-Rom's lobes may undershoot."""
    tx = wp.clamp(tx, 0.0, float(cols - 1))
    x0 = int(wp.floor(tx))
    y0 = int(wp.floor(ty))
    wx = wp_filter_weights(kind, tx - float(x0))
    wy = wp_filter_weights(kind, ty - float(y0))
    o = eye * cols
    acc = wp.vec3(0.0)
    for i in range(4):
        yy = ((y0 + i - 1) % rows + rows) % rows
        line = wp.vec3(0.0)
        for j in range(4):
            line += wx[j] * src[yy, o + wp.clamp(x0 + j - 1, 0, cols - 1)]
        acc += wy[i] * line
    return wp.vec3(wp.max(acc[0], 0.0), wp.max(acc[1], 0.0), wp.max(acc[2], 0.0))


@wp.func
def buffer_color(a: ResolveArgs, e: EyeCamera, tp: TemporalParams, eye: int, q: wp.vec2, edges: int):
    """The log-polar buffer's colour at undistorted display point q, and (column, row) of the
    texel whose jittered sample is nearest to q. edges: a constant of each kernel, 1 where edge
    samples may be read in place (a.edge.on), so that the others carry no trace of that read."""
    m = a.map
    t = wp_display_to_annulus(q[0], q[1], m.bw, m.bh, e.L, e.log_r0, m.alpha, e.gaze)
    j = jitter_at(e, m, tp, q)
    if a.accumulated != 0:
        j = wp.vec2(0.0)
    tx = t[0] - 0.5 - j[0]  # texel i holds the sample at i + 0.5 + jitter
    ty = t[1] - 0.5 - j[1]
    n = jittered_texel_at(a.mode, t, j, a.cols, a.rows)
    if a.filter == 0:
        if edges != 0 and a.edge.on != 0:
            return sample_edges(a.color, a.edge, e, m, tp, eye, a.cols, a.rows, tx, ty, j), n
        return sample_bilinear(a.color, eye, a.cols, a.rows, tx, ty, 1), n
    return sample_filtered(a.color, eye, a.cols, a.rows, tx, ty, a.filter), n


@wp.func
def display_color(a: ResolveArgs, row: int, c: int, with_depth: int, edges: int):
    """Linear colour the panel pixel (row, c) shows; w < 0: outside the rendered field (black),
    else with_depth != 0 (a constant in each kernel, so the others carry no trace of it): the
    distance to the surface it shows, that of the texel whose jittered sample is nearest to it
    (texel_depth; 0: none), which TAA reprojects; else 1."""
    ex = eye_of(c, a.width)
    eye = ex[0]
    e = a.eyes[eye]
    m = a.map
    tp = a.temporal[0]
    x = c - ex[1]
    no_lens = m.k1 == 0.0 and m.k2 == 0.0
    # TAA's jittered samples are reconstructed at the pixel centre: each frame then shows the same
    # image, filtered, and the history converges to it. A supersampled frame's pixel shows its own
    # sample, so that the mean of its samples is the box filter over the pixel (reconstructed at
    # the centre, the mean was a tent of two pixels, clamped at the image's edges); unjittered
    # samples sit on the pixel centres and are read directly too.
    direct = no_lens and ((tp.jitter[0] == 0.0 and tp.jitter[1] == 0.0) or a.box != 0)
    if a.mode == MODE_CARTESIAN and direct and a.walk.has_hidden == 0:  # the pixel itself: no lookup
        d = float(1.0)
        if with_depth != 0:
            d = texel_depth(a.material, a.depth, row, c)
        return wp.vec4(a.color[row, c][0], a.color[row, c][1], a.color[row, c][2], d)
    q = display_source(float(x) + 0.5, float(row) + 0.5, e, m)
    if not shown_at(a.walk, m, eye, q):
        return wp.vec4(0.0, 0.0, 0.0, -1.0)
    rgb = wp.vec3()
    inset = False
    n = wp.vec2i(0)  # the nearest texel: (column, row) in the eye's buffer, or the inset's (row, column)
    if a.mode == MODE_CARTESIAN:
        jit = jitter_at(e, m, tp, q)
        n = jittered_texel_at(a.mode, q, jit, a.cols, a.rows)
        if direct:
            rgb = a.color[row, c]
        else:
            rgb = sample_bilinear(a.color, eye, a.cols, a.rows, q[0] - 0.5 - jit[0], q[1] - 0.5 - jit[1], 0)
    elif in_inset(e, q):
        side = a.inset_color.shape[0]
        inset = True
        n = inset_pixel_of(e, eye, q, side)
        if direct:
            i = wp.clamp(row - e.inset_y0, 0, side - 1)
            j = wp.clamp(x - e.inset_x0, 0, side - 1)
            rgb = a.inset_color[i, eye * side + j]
        else:
            jit = jitter_at(e, m, tp, q)
            rgb = sample_bilinear(a.inset_color, eye, side, side, q[0] - 0.5 - jit[0] - float(e.inset_x0),
                                  q[1] - 0.5 - jit[1] - float(e.inset_y0), 0)
        if e.overlap > 0.0:  # the annulus's band: towards the buffer, smoothly, as r reaches inset_r
            g = q - e.gaze
            s = (wp.sqrt(wp.dot(g, g)) - (e.inset_r - e.overlap)) / e.overlap
            if s > 0.0:
                s = s * s * (3.0 - 2.0 * s)
                band, unused = buffer_color(a, e, tp, eye, q, edges)
                rgb = rgb * (1.0 - s) + band * s
    else:
        rgb, n = buffer_color(a, e, tp, eye, q, edges)
    d = float(1.0)
    if with_depth != 0:
        if inset:
            d = texel_depth(a.inset_material, a.inset_depth, n[0], n[1])
        else:
            d = texel_depth(a.material, a.depth, n[1], eye * a.cols + n[0])
    return wp.vec4(rgb[0], rgb[1], rgb[2], d)


# Each output in two kernels: without the read of edge samples in place (edge_read.py; off by
# default), whose inlined code held the kernel at 64 registers where the rest takes 40 (sm_90,
# benchmarks/kernel_sass.py), and with it. display_color's `edges` is a literal in each, so the
# compiler drops the read where it is 0.


@wp.func
def resolve_display_at(a: ResolveArgs, out: wp.array2d(dtype=wp.uint32), row: int, c: int, edges: int):
    rgbw = display_color(a, row, c, 0, edges)
    if rgbw[3] < 0.0:
        out[row, c] = OPAQUE  # outside the rendered field: black
        return
    out[row, c] = encode_display(wp.vec3(rgbw[0], rgbw[1], rgbw[2]), a.display)


@wp.kernel
def resolve_display(a: ResolveArgs, out: wp.array2d(dtype=wp.uint32)):
    row, c = wp.tid()
    resolve_display_at(a, out, row, c, 0)


@wp.kernel
def resolve_display_edges(a: ResolveArgs, out: wp.array2d(dtype=wp.uint32)):
    row, c = wp.tid()
    resolve_display_at(a, out, row, c, 1)


@wp.func
def resolve_linear_at(a: ResolveArgs, out: wp.array2d(dtype=wp.vec3), row: int, c: int, edges: int):
    """The colour AOV: what resolve_display shows, before the sRGB encoding and its [0, 1] clip."""
    rgbw = display_color(a, row, c, 0, edges)
    out[row, c] = wp.vec3(rgbw[0], rgbw[1], rgbw[2])


@wp.kernel
def resolve_linear(a: ResolveArgs, out: wp.array2d(dtype=wp.vec3)):
    row, c = wp.tid()
    resolve_linear_at(a, out, row, c, 0)


@wp.kernel
def resolve_linear_edges(a: ResolveArgs, out: wp.array2d(dtype=wp.vec3)):
    row, c = wp.tid()
    resolve_linear_at(a, out, row, c, 1)


@wp.func
def resolve_half_at(a: ResolveArgs, out: wp.array2d(dtype=wp.vec3h), depth: wp.array2d(dtype=float), row: int,
                    c: int, edges: int):
    """The same in half floats, for TAA (half keeps 11 bits, finer than the 8-bit output), and the
    distance to the surface each pixel shows (display_color's), NaN outside the rendered field:
    TAA reprojects it without repeating this pass's display-to-texel map."""
    rgbw = display_color(a, row, c, 1, edges)
    out[row, c] = wp.vec3h(wp.vec3(rgbw[0], rgbw[1], rgbw[2]))
    depth[row, c] = wp.where(rgbw[3] < 0.0, wp.nan, rgbw[3])


@wp.kernel(cuda_max_registers=48)
def resolve_half(a: ResolveArgs, out: wp.array2d(dtype=wp.vec3h), depth: wp.array2d(dtype=float)):
    row, c = wp.tid()
    resolve_half_at(a, out, depth, row, c, 0)


@wp.kernel(cuda_max_registers=48)
def resolve_half_edges(a: ResolveArgs, out: wp.array2d(dtype=wp.vec3h), depth: wp.array2d(dtype=float)):
    row, c = wp.tid()
    resolve_half_at(a, out, depth, row, c, 1)


# (kernel without the edge read, with it) per output
RESOLVE_KERNELS = {"display": (resolve_display, resolve_display_edges), "linear": (resolve_linear, resolve_linear_edges),
                   "half": (resolve_half, resolve_half_edges)}


def resolve_kernel(output: str, a: ResolveArgs):
    """The kernel writing `output` ("display", "linear" or "half") for a's frame: with the read of
    edge samples in place only where a reads them."""
    return RESOLVE_KERNELS[output][int(a.edge.on != 0)]


def resolve_args(ctx: Context) -> ResolveArgs:
    a, p, b = ResolveArgs(), ctx.plan, ctx.buffers
    a.eyes, a.mode, a.cols, a.rows, a.width = ctx.eyes, p.mode, p.cols, p.rows, p.width
    a.map, a.temporal = map_params(p), ctx.temporal_params
    a.color, a.inset_color = b["color"], b["inset_color"]
    a.walk = texel_walk(ctx)
    a.filter = p.filter
    a.display = ctx.display
    a.accumulated = int(p.accumulate)
    a.box = int(p.spp > 1 and not p.taa)
    a.edge = edge_read_args(ctx)
    if p.taa:
        a.depth, a.material = b["depth"], b["material"]
        a.inset_depth, a.inset_material = b["inset_depth"], b["inset_material"]
    return a


class InversePolarPass(Pass):
    name = "inverse"

    def reflect(self, plan) -> Reflection:
        if plan.linear_out:
            # half floats for TAA, which reads them at display size every frame; full floats for the
            # supersampled ground truth, whose samples are summed
            out = Resource("display_linear", DISPLAY, wp.vec3h if plan.taa else wp.vec3,
                           "linear colour before encoding, for TAA or supersampling")
        else:
            out = Resource("display", DISPLAY, wp.uint32, "RGBA8 sRGB, both eyes side by side")
        edges = ("edge_color", "edge_rays") if reads_samples(plan) else ()
        if plan.taa:
            depth = Resource("display_depth", DISPLAY, float,
                             "distance to the surface each pixel shows (0: none, NaN: not shown), for TAA")
            return Reflection(inputs=("eyes", "color", "inset_color", "depth", "material", "inset_depth",
                                      "inset_material", *edges), outputs=(out, depth))
        return Reflection(inputs=("eyes", "color", "inset_color", *edges), outputs=(out,))

    def bind(self, ctx: Context) -> None:
        self.args = resolve_args(ctx)
        b = ctx.buffers
        if ctx.plan.taa:
            self.kernel, self.outs = resolve_kernel("half", self.args), [b["display_linear"], b["display_depth"]]
        elif ctx.plan.linear_out:
            self.kernel, self.outs = resolve_kernel("linear", self.args), [b["display_linear"]]
        else:
            self.kernel, self.outs = resolve_kernel("display", self.args), [b["display"]]

    def execute(self, ctx: Context) -> None:
        wp.launch(self.kernel, dim=(ctx.plan.height, 2 * ctx.plan.width), device=ctx.device,
                  inputs=[self.args, *self.outs])
