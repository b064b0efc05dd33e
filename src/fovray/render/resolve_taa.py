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
from .taa import (TaaArgs, clip_to_box, moment_box, reprojected_history, surface_at, taa_args, taa_outputs,
                  write_outside, write_pixel, ycocg4)
from .texels import clamp_index, edge_eccentricity, in_inset, jitter_at_eccentricity, shown_at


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
def bilinear_grid_tap(src: wp.array2d(dtype=wp.vec3), gb: GBuffer, eye: int, cols: int, rows: int, tx: float,
                      ty: float, wrap_rows: int, pixels: int):
    """Bilinear colour at texel coordinates (tx, ty) of one eye's buffer, the moments of its
    neighbourhood and their count, and the distance the nearest texel saw. The neighbourhood:
    the 2 x 2 texels the tap blends; where a texel is a display pixel (pixels != 0: the inset, the
    full-resolution frame) the 3 x 3 around the nearest, TemporalAA's display window there (a
    2 x 2 keeps less history, and the fovea flickers: BENCHMARKS.md, "the fused resolve")."""
    c00, c01, c10, c11, cell, f = bilinear_taps(src, eye, cols, rows, tx, ty, wrap_rows)
    n = nearest_of(cell, f)
    m1 = wp.vec3(0.0)
    m2 = wp.vec3(0.0)
    k = float(4.0)
    if pixels != 0:
        m1, m2 = window_moments(src, eye, cols, rows, n)
        k = 9.0
    else:
        m1, m2 = moments(c00, c01, c10, c11)
    return bilinear_blend(c00, c01, c10, c11, f), m1, m2, k, texel_depth(gb, n[1], eye * cols + n[0])


@wp.func
def grid_tap(src: wp.array2d(dtype=wp.vec3), gb: GBuffer, eye: int, cols: int, rows: int, tx: float, ty: float,
             wrap_rows: int, kind: int, pixels: int):
    """bilinear_grid_tap, or with a 4 x 4 filter (kind) the moments of its central 2 x 2."""
    if kind == 0:
        return bilinear_grid_tap(src, gb, eye, cols, rows, tx, ty, wrap_rows, pixels)
    rgb, c00, c01, c10, c11, cell, f = filtered_taps(src, eye, cols, rows, tx, ty, kind)
    m1, m2 = moments(c00, c01, c10, c11)
    n = nearest_of(cell, f)
    return rgb, m1, m2, float(4.0), texel_depth(gb, n[1], eye * cols + n[0])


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
    k = float(0.0)  # colours in the clip's neighbourhood
    cur = wp.vec3(0.0)
    m1 = wp.vec3(0.0)
    m2 = wp.vec3(0.0)
    depth = float(0.0)
    cartesian = a.t.mode == MODE_CARTESIAN
    s = float(1.0)  # the buffer's share of the colour
    if not cartesian and in_inset(e, q):
        side = a.r.inset_color.shape[0]
        cur, m1, m2, k, depth = bilinear_grid_tap(a.r.inset_color, a.t.inset, eye, side, side,
                                                  q[0] - 0.5 - jit[0] - float(e.inset_x0),
                                                  q[1] - 0.5 - jit[1] - float(e.inset_y0), 0, 1)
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
        rgb, b1, b2, bk, bd = grid_tap(a.r.color, a.t.gb, eye, a.r.cols, a.r.rows, t[0] - 0.5 - jit[0],
                                       t[1] - 0.5 - jit[1], wp.where(cartesian, 0, 1),
                                       wp.where(cartesian, 0, a.r.filter), wp.where(cartesian, 1, 0))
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
