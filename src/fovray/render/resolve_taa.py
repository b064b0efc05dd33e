"""ResolveTAA: the inverse pass and TemporalAA in one kernel (TaaSettings.fused_resolve).

Per display pixel it reconstructs the colour as the inverse pass does (lens, log-polar map,
bilinear or 4 x 4 filter tap, inset, the annulus's band) and accumulates it as TemporalAA does,
with three things the two passes did twice or through memory left out:
  - no display_linear: this frame's colour stays in registers;
  - the pixel's texel, whose G-buffer depth places its surface point, is the nearest of the
    texels the tap read, not a second display -> texel map;
  - the history is clipped to those texels' colours (the bilinear footprint's 2 x 2; the central
    2 x 2 of a 4 x 4 filter; the inset's 2 x 2 pixels; in the annulus's band both sets) rather than
    to a 3 x 3 display neighbourhood read again. In the periphery a 3 x 3 display window lies
    within one texel's bilinear cell, its colours interpolations of the same four texels, so they
    are the neighbourhood there; near the gaze, where a texel is a pixel, the clip box is a 2 x 2
    instead of a 3 x 3 window (tighter: less history kept at edges). An unjittered tap is a
    bilinear one with zero weights: its box is the pixel and its right and lower neighbours.
History, weights, depth rejection, the hidden area and the RGBA8 output are TemporalAA's
(taa.reprojected_history, write_pixel, write_outside), as are its buffers.
"""

from __future__ import annotations

import warp as wp

from ..foveation import wp_display_to_annulus
from .graph import Context, Pass, Reflection
from .inverse import ResolveArgs, bilinear_blend, bilinear_taps, display_source, filtered_taps, resolve_args
from .structs import MODE_CARTESIAN, GBuffer
from .taa import (TaaArgs, clip_to_moments, reprojected_history, surface_at, taa_args, taa_outputs, write_outside,
                  write_pixel, ycocg4)
from .texels import edge_eccentricity, in_inset, jitter_at_eccentricity, shown_at


@wp.struct
class ResolveTaaArgs:
    r: ResolveArgs  # the reconstruction's inputs
    t: TaaArgs  # the accumulation's (its `current` unused)


@wp.func
def moments(c00: wp.vec3, c01: wp.vec3, c10: wp.vec3, c11: wp.vec3):
    """Sums of the four colours' ycocg4 and of their squares (clip_to_moments)."""
    s0 = ycocg4(c00)
    s1 = ycocg4(c01)
    s2 = ycocg4(c10)
    s3 = ycocg4(c11)
    return s0 + s1 + s2 + s3, wp.cw_mul(s0, s0) + wp.cw_mul(s1, s1) + wp.cw_mul(s2, s2) + wp.cw_mul(s3, s3)


@wp.func
def texel_depth(gb: GBuffer, row: int, col: int):
    """The distance texel (row, col) saw; 0: no surface (a miss, untraced)."""
    if gb.material[row, col] >= 0:
        return gb.depth[row, col]
    return float(0.0)


@wp.func
def nearest_of(cell: wp.vec4i, f: wp.vec2):
    """(column, row) within the eye of the footprint's texel nearest to the tap: the one
    nearest_jittered_texel finds for the same point."""
    return wp.vec2i(wp.where(f[0] >= 0.5, cell[1], cell[0]), wp.where(f[1] >= 0.5, cell[3], cell[2]))


@wp.func
def bilinear_grid_tap(src: wp.array2d(dtype=wp.vec3), gb: GBuffer, eye: int, cols: int, rows: int, tx: float,
                      ty: float, wrap_rows: int):
    """Bilinear colour at texel coordinates (tx, ty) of one eye's buffer, the moments of the 2 x 2
    texels it blends, and the distance the nearest of them saw."""
    c00, c01, c10, c11, cell, f = bilinear_taps(src, eye, cols, rows, tx, ty, wrap_rows)
    m1, m2 = moments(c00, c01, c10, c11)
    n = nearest_of(cell, f)
    return bilinear_blend(c00, c01, c10, c11, f), m1, m2, texel_depth(gb, n[1], eye * cols + n[0])


@wp.func
def grid_tap(src: wp.array2d(dtype=wp.vec3), gb: GBuffer, eye: int, cols: int, rows: int, tx: float, ty: float,
             wrap_rows: int, kind: int):
    """bilinear_grid_tap, or with a 4 x 4 filter (kind) the moments of its central 2 x 2."""
    if kind == 0:
        return bilinear_grid_tap(src, gb, eye, cols, rows, tx, ty, wrap_rows)
    rgb, c00, c01, c10, c11, cell, f = filtered_taps(src, eye, cols, rows, tx, ty, kind)
    m1, m2 = moments(c00, c01, c10, c11)
    n = nearest_of(cell, f)
    return rgb, m1, m2, texel_depth(gb, n[1], eye * cols + n[0])


@wp.kernel
def resolve_taa(a: ResolveTaaArgs, out: wp.array2d(dtype=wp.uint32)):
    row, c = wp.tid()
    # never negative (the compiler cannot know it of a thread index): no index wrap below
    row = wp.max(row, 0)
    c = wp.max(c, 0)
    w = a.t.width
    eye = wp.where(c < w, 0, 1)
    xo = wp.where(c < w, 0, wp.max(w, 0))
    e = a.t.eyes[eye]
    x = c - xo
    q = display_source(float(x) + 0.5, float(row) + 0.5, e)
    if not shown_at(a.t.walk, e, eye, q):
        write_outside(a.t, row, c, out)
        return
    ecc = edge_eccentricity(e, q)
    # jittered samples are reconstructed at the pixel centre (inverse.display_color says why)
    jit = jitter_at_eccentricity(e, ecc)
    inv_n = 0.25
    cur = wp.vec3(0.0)
    m1 = wp.vec3(0.0)
    m2 = wp.vec3(0.0)
    depth = float(0.0)
    cartesian = a.t.mode == MODE_CARTESIAN
    s = float(1.0)  # the buffer's share of the colour
    if not cartesian and in_inset(e, q):
        side = a.r.inset_color.shape[0]
        cur, m1, m2, depth = bilinear_grid_tap(a.r.inset_color, a.t.inset, eye, side, side,
                                               q[0] - 0.5 - jit[0] - float(e.inset_x0),
                                               q[1] - 0.5 - jit[1] - float(e.inset_y0), 0)
        s = 0.0
        if e.overlap > 0.0:  # the annulus's band: towards the buffer, smoothly, as r reaches inset_r
            d = q - e.gaze
            s = wp.max((wp.sqrt(wp.dot(d, d)) - (e.inset_r - e.overlap)) / e.overlap, 0.0)
            s = s * s * (3.0 - 2.0 * s)
    # one buffer tap for the periphery and the band alike: the kernel holds one copy of its code
    if s > 0.0:
        t = q
        if not cartesian:
            t = wp_display_to_annulus(q[0], q[1], e.bw, e.bh, e.L, e.log_r0, e.alpha, e.gaze)
        # texel i holds the sample at i + 0.5 + jitter; the display grid's rows clamp, the angle's wrap
        rgb, b1, b2, bd = grid_tap(a.r.color, a.t.gb, eye, a.r.cols, a.r.rows, t[0] - 0.5 - jit[0],
                                   t[1] - 0.5 - jit[1], wp.where(cartesian, 0, 1), wp.where(cartesian, 0, a.r.filter))
        if s < 1.0:  # the band: the depth stays the inset's (as TemporalAA's surface_under), the box spans both
            cur = cur * (1.0 - s) + rgb * s
            m1 += b1
            m2 += b2
            inv_n = 0.125
        else:
            cur, m1, m2, depth = rgb, b1, b2, bd
    hit = surface_at(e, q, depth)
    hw = reprojected_history(a.t, e, eye, xo, x, row, ecc, hit)
    result = cur
    if hw[3] < 1.0:
        h = clip_to_moments(a.t.gamma, m1, m2, inv_n, wp.vec3(hw[0], hw[1], hw[2]))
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
