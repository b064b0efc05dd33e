"""ResolveTAA: the inverse pass and TemporalAA in one kernel (TaaSettings.fused_resolve).

Per display pixel it reconstructs the colour as the inverse pass does (lens, log-polar map,
bilinear or 4 x 4 filter tap, inset, the annulus's band) and accumulates it as TemporalAA does,
without what the two passes did twice or through memory:
  - no display_linear: this frame's colour stays in registers;
  - the pixel's texel, whose G-buffer depth places its surface point, is the nearest of the
    texels the tap read, not a second display -> texel map;
  - in the log-polar buffer the history is clipped to the colours of the texels the tap read (the
    bilinear footprint's 2 x 2, the central 2 x 2 of a 4 x 4 filter) rather than to a 3 x 3
    display window read again: in the periphery that window lies within one texel's bilinear
    cell, its colours interpolations of the same four texels. Where a texel is a display pixel
    (the inset, the full-resolution frame) a 2 x 2 box is tighter than the window and keeps too
    little history (the fovea flickers), so there the box is the 3 x 3 texels around the nearest,
    the window TemporalAA uses; in the annulus's band, both sets. The box also holds this frame's
    colour, which an interpolation near one bright texel or a filter's overshoot may lie outside.
History, weights, depth rejection, the hidden area and the RGBA8 output are TemporalAA's
(taa.reprojected_history, write_pixel, write_outside), as are its buffers.
"""

from __future__ import annotations

import warp as wp

from ..foveation import wp_display_to_annulus
from .graph import Context, Pass, Reflection
from .inverse import ResolveArgs, bilinear_blend, bilinear_taps, display_source, footprint_taps, resolve_args
from .structs import MODE_CARTESIAN
from .taa import (TaaArgs, clip_to_box, moment_box, reprojected_history, surface_at, taa_args, taa_outputs,
                  texel_depth, write_outside, write_pixel, ycocg4)
from .texels import clamp_index, edge_eccentricity, eye_of, in_inset, jitter_at_eccentricity, shown_at


@wp.struct
class ResolveTaaArgs:
    r: ResolveArgs  # the reconstruction's inputs
    t: TaaArgs  # the accumulation's (its `current` unused)


@wp.func
def moments(c00: wp.vec3, c01: wp.vec3, c10: wp.vec3, c11: wp.vec3):
    """Sums of the four colours' ycocg4 and of their squares (taa.moment_box)."""
    s0 = ycocg4(c00)
    s1 = ycocg4(c01)
    s2 = ycocg4(c10)
    s3 = ycocg4(c11)
    return s0 + s1 + s2 + s3, wp.cw_mul(s0, s0) + wp.cw_mul(s1, s1) + wp.cw_mul(s2, s2) + wp.cw_mul(s3, s3)


@wp.func
def nearest_of(cell: wp.vec4i, f: wp.vec2):
    """(column, row) within the eye of the footprint's texel nearest to the tap: the one
    nearest_jittered_texel finds for the same point (in the inset TemporalAA takes the pixel that
    holds the point, unjittered: the same pixel unless a lens moves the point off its centre)."""
    return wp.vec2i(wp.where(f[0] >= 0.5, cell[1], cell[0]), wp.where(f[1] >= 0.5, cell[3], cell[2]))


@wp.func
def window_moments(src: wp.array2d(dtype=wp.vec3), eye: int, cols: int, rows: int, n: wp.vec2i):
    """moments of the 3 x 3 texels around texel n (column, row) of one eye, the grid clamped."""
    o = eye * cols
    m1 = wp.vec3(0.0)
    m2 = wp.vec3(0.0)
    for dy in range(-1, 2):
        yy = clamp_index(n[1] + dy, rows)
        for dx in range(-1, 2):
            v = ycocg4(src[yy, o + clamp_index(n[0] + dx, cols)])
            m1 += v
            m2 += wp.cw_mul(v, v)
    return m1, m2


@wp.func
def pixel_grid_tap(src: wp.array2d(dtype=wp.vec3), material: wp.array2d(dtype=wp.int32),
                   depth: wp.array2d(dtype=float), eye: int, cols: int, rows: int, tx: float, ty: float):
    """Bilinear colour at texel coordinates (tx, ty) of a grid whose texels are display pixels (the
    inset, the full-resolution frame), the moments of the 3 x 3 texels around the nearest and
    their count, and the distance the nearest saw. The 3 x 3 is TemporalAA's display window there:
    the 2 x 2 the tap blends is a tighter box, which keeps less history, and the fovea flickers."""
    c00, c01, c10, c11, cell, f = bilinear_taps(src, eye, cols, rows, tx, ty, 0)
    n = nearest_of(cell, f)
    m1, m2 = window_moments(src, eye, cols, rows, n)
    return (bilinear_blend(c00, c01, c10, c11, f), m1, m2, float(9.0),
            texel_depth(material, depth, n[1], eye * cols + n[0]))


@wp.func
def buffer_tap(a: ResolveTaaArgs, eye: int, tx: float, ty: float):
    """The log-polar buffer's colour at texel coordinates (tx, ty) (bilinear or the plan's 4 x 4
    filter), the moments of the 2 x 2 texels around the point and their count, and the distance
    the nearest of them saw."""
    rgb, c00, c01, c10, c11, cell, f = footprint_taps(a.r.color, eye, a.r.cols, a.r.rows, tx, ty, a.r.filter)
    m1, m2 = moments(c00, c01, c10, c11)
    n = nearest_of(cell, f)
    return rgb, m1, m2, float(4.0), texel_depth(a.t.gb.material, a.t.gb.depth, n[1], eye * a.r.cols + n[0])


@wp.kernel
def resolve_taa(a: ResolveTaaArgs, out: wp.array2d(dtype=wp.uint32)):
    row, c = wp.tid()
    # never negative (the compiler cannot know it of a thread index): no index wrap below
    row = wp.max(row, 0)
    c = wp.max(c, 0)
    ex = eye_of(c, a.t.width)
    eye = ex[0]
    xo = ex[1]
    e = a.t.eyes[eye]
    x = c - xo
    q = display_source(float(x) + 0.5, float(row) + 0.5, e)
    if not shown_at(a.t.walk, e, eye, q):
        write_outside(a.t, row, c, out)
        return
    ecc = edge_eccentricity(e, q)
    # jittered samples are reconstructed at the pixel centre (inverse.display_color says why)
    jit = jitter_at_eccentricity(e, ecc)
    k = float(0.0)  # colours in the clip's neighbourhood
    cur = wp.vec3(0.0)
    m1 = wp.vec3(0.0)
    m2 = wp.vec3(0.0)
    depth = float(0.0)
    cartesian = a.t.mode == MODE_CARTESIAN
    inset = not cartesian and in_inset(e, q)
    s = float(1.0)  # the log-polar buffer's share of the colour
    if cartesian or inset:
        # one tap for both grids of display pixels: the kernel holds one copy of its code
        src = a.r.color
        material = a.t.gb.material
        dist = a.t.gb.depth
        cols = a.r.cols
        rows = a.r.rows
        o = wp.vec2(0.0)
        if inset:
            src = a.r.inset_color
            material = a.t.inset.material
            dist = a.t.inset.depth
            cols = a.r.inset_color.shape[0]
            rows = cols
            o = wp.vec2(float(e.inset_x0), float(e.inset_y0))
        # texel i holds the sample at i + 0.5 + jitter
        cur, m1, m2, k, depth = pixel_grid_tap(src, material, dist, eye, cols, rows, q[0] - 0.5 - jit[0] - o[0],
                                               q[1] - 0.5 - jit[1] - o[1])
        s = 0.0
        if inset and e.overlap > 0.0:  # the annulus's band: towards the buffer, smoothly, as r reaches inset_r
            d = q - e.gaze
            s = wp.max((wp.sqrt(wp.dot(d, d)) - (e.inset_r - e.overlap)) / e.overlap, 0.0)
            s = s * s * (3.0 - 2.0 * s)
    # one buffer tap for the periphery and the band alike
    if s > 0.0:
        t = wp_display_to_annulus(q[0], q[1], e.bw, e.bh, e.L, e.log_r0, e.alpha, e.gaze)
        rgb, b1, b2, bk, bd = buffer_tap(a, eye, t[0] - 0.5 - jit[0], t[1] - 0.5 - jit[1])
        if s < 1.0:  # the band: the depth stays the inset's (as TemporalAA's surface_under), the box spans both
            cur = cur * (1.0 - s) + rgb * s
            m1 += b1
            m2 += b2
            k += bk
        else:
            cur, m1, m2, k, depth = rgb, b1, b2, bk, bd
    hit = surface_at(e, q, depth)
    hw = reprojected_history(a.t, e, eye, xo, x, row, ecc, hit)
    result = cur
    if hw[3] < 1.0:
        # the box grown to hold this frame's colour: an interpolation near one bright texel, or a
        # 4 x 4 filter's overshoot, lies outside mean +- gamma sigma of a few texels, and a still
        # image would be clipped away from itself
        lo, hi = moment_box(a.t.gamma, m1, m2, 1.0 / k)
        cy = ycocg4(cur)
        h = clip_to_box(wp.min(lo, cy), wp.max(hi, cy), wp.vec3(hw[0], hw[1], hw[2]))
        result = h + hw[3] * (cur - h)
    write_pixel(a.t, row, c, result, hit, out)


class ResolveTAA(Pass):
    """Replaces InversePolarPass and TemporalAA where TaaSettings.fused_resolve is on."""

    name = "resolve+taa"

    def enabled(self, plan) -> bool:
        return plan.taa and plan.fused_resolve

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "eyes_prev", "color", "inset_color", "depth", "material",
                                  "inset_depth", "inset_material"), outputs=taa_outputs())

    def bind(self, ctx: Context) -> None:
        r = resolve_args(ctx)
        self.args = []
        for t in taa_args(ctx, None):
            a = ResolveTaaArgs()
            a.r, a.t = r, t
            self.args.append(a)

    def execute(self, ctx: Context) -> None:
        wp.launch(resolve_taa, dim=(ctx.plan.height, 2 * ctx.plan.width), device=ctx.device,
                  inputs=[self.args[ctx.scratch["parity"]], ctx.buffers["display"]])
