"""The inverse pass's read of the periphery's edge texels at their own sample positions
(Renderer(edge_samples=K, edge_read="samples"); docs/edge_samples.md, "The display's read";
numpy twin: edge_read_np.py).

EdgeSamplesPass traces K samples in each edge texel and leaves their mean in the buffer. Read
bilinearly, means at the texels' centres widen a sharp edge to a ramp over two texels and keep
its position quantised to the grid, which slides in a pan: the flicker the samples were meant to
remove. Here a bilinear tap on an edge texel reads, instead of the buffer's colour,

    sum_s w_s(p) c_s      (w: normalised Gaussian of EDGE_READ_SIGMA texels)

at the pixel's point p: the texel's K samples (this frame's) interpolated where the pixel is,
each at the point it was traced (the texel's own at its jitter, the others on edge_pattern's
ring). The bilinear weights still sum the four taps, so the read is continuous and, with no edge
texel under the footprint, is sample_bilinear's.
"""

from __future__ import annotations

import functools

import numpy as np
import warp as wp

from .edge_read_np import EDGE_READ_SIGMA, pattern_table_np
from .graph import Context
from .structs import MODE_LOGPOLAR, EyeCamera, MapParams, TemporalParams
from .texels import bilinear_cell, logpolar_jitter, wrap_row

# Where an edge texel's samples go with the buffer's accumulation or the blur: in place of the
# texel's (accumulated, blurred) colour, this frame's samples alone (False), or on top of it, as
# their detail about their mean (True: benchmarks/periphery_flicker.py's edge.over=1). Without
# either the two are the same read. With the accumulation in a pan the history at an edge texel
# is the worst reprojected and clipped of the buffer, and the samples alone flicker less (CPU,
# 516 px, pan, added flicker 20-40 deg: living room 0.198 against 0.231, Cornell box 0.123
# against 0.221; docs/edge_samples.md). edge_read_args reads both constants when it binds.
EDGE_READ_OVER_BUFFER = False


def edge_samples_on(plan) -> bool:
    """Is EdgeSamplesPass in the graph? K >= 2, the log-polar buffer, direct shading."""
    return plan.edge_samples >= 2 and plan.logpolar and plan.shading == "direct"


def reads_samples(plan) -> bool:
    """Does the inverse pass read the edge texels' samples at their own positions? With the pass
    on, edge_read="samples" and the bilinear reconstruction (the 4 x 4 filters read the means)."""
    return edge_samples_on(plan) and plan.edge_read == "samples" and plan.filter == 0


@functools.cache
def pattern_table(k_max: int, device: str) -> wp.array2d:
    """pattern_table_np(k_max) on the device, once: the edge pass traces its rows and the inverse
    pass reads them, so both see the same points (a table of at most 17 x 16 vec2)."""
    return wp.array(pattern_table_np(k_max).astype(np.float32), dtype=wp.vec2, device=device)


@wp.struct
class EdgeRead:
    on: int  # 0: the inverse pass reads the buffer's colour alone (sample_bilinear)
    k: int  # the most samples per edge texel, its own first: the samples' stride
    inv_two_sigma2: float  # 1 / (2 sigma^2), sigma in texels
    over_buffer: int  # 1: colour + detail; 0: the samples' interpolation alone (EDGE_READ_OVER_BUFFER)
    pattern: wp.array2d(dtype=wp.vec2)  # pattern_table: [n, s] edge_pattern(n)'s point s (0: the centre)
    samples: wp.array2d(dtype=wp.vec3)  # (rows, 2 cols k): texel (row, c)'s sample s at [row, c k + s]
    edge_rays: wp.array2d(dtype=wp.uint8)  # an edge texel's samples less its own; 0: not an edge texel


@wp.func
def sample_point(er: EdgeRead, k: int, s: int, own: wp.vec2):
    """Sample s's offset from the centre of a texel of k samples: its own sample (s = 0) at its jitter."""
    if s == 0:
        return own
    return er.pattern[k, s]


@wp.func
def edge_interpolation(er: EdgeRead, row: int, c: int, p: wp.vec2, own: wp.vec2):
    """sum_s w_s(p) c_s of edge texel (row, c) at p (relative to its centre), over its own count
    of samples (edge_rays + 1); the nearest sample's exponent is taken out so that no weight
    underflows to a zero sum."""
    k = int(er.edge_rays[row, c]) + 1
    d2min = float(1.0e30)
    for s in range(k):
        d = p - sample_point(er, k, s, own)
        d2min = wp.min(d2min, wp.dot(d, d))
    acc = wp.vec3(0.0)
    wsum = float(0.0)
    for s in range(k):
        d = p - sample_point(er, k, s, own)
        w = wp.exp(-(wp.dot(d, d) - d2min) * er.inv_two_sigma2)
        acc += w * er.samples[row, c * er.k + s]
        wsum += w
    return acc / wsum


@wp.func
def edge_mean(er: EdgeRead, row: int, c: int):
    k = int(er.edge_rays[row, c]) + 1
    mean = wp.vec3(0.0)
    for s in range(k):
        mean += er.samples[row, c * er.k + s]
    return mean / float(k)


@wp.func
def edge_tap(src: wp.array2d(dtype=wp.vec3), er: EdgeRead, e: EyeCamera, m: MapParams, tp: TemporalParams,
             row: int, o: int, col: int, p: wp.vec2):
    """Buffer texel (row, o + col)'s value at p (relative to its centre): its colour, or for an
    edge texel its samples' interpolation at p (over_buffer: its colour plus that interpolation's
    detail about the samples' mean), clamped at 0: a filtered colour and this frame's detail may
    disagree."""
    v = src[row, o + col]
    if er.edge_rays[row, o + col] == wp.uint8(0):
        return v
    i = edge_interpolation(er, row, o + col, p, logpolar_jitter(col, row, e, m, tp))
    if er.over_buffer == 0:
        v = i
    else:
        v = v + (i - edge_mean(er, row, o + col))
    return wp.vec3(wp.max(v[0], 0.0), wp.max(v[1], 0.0), wp.max(v[2], 0.0))


@wp.func
def sample_edges(src: wp.array2d(dtype=wp.vec3), er: EdgeRead, e: EyeCamera, m: MapParams, tp: TemporalParams,
                 eye: int, cols: int, rows: int, tx: float, ty: float, j: wp.vec2):
    """sample_bilinear (rows wrapping) at tap coordinates (tx, ty), each tap on an edge texel read
    at the pixel's own point (tx, ty) + j (j: the jitter the tap coordinates took off)."""
    x0, y0, fx, fy, x1 = bilinear_cell(tx, ty, cols)
    px = float(x0) + fx + j[0]  # the clamped tx, exactly (fx = tx - x0 is exact)
    py = ty + j[1]
    ya = wrap_row(y0, rows, MODE_LOGPOLAR)  # the taps' rows; pa and pb below use them before the wrap
    yb = wrap_row(y0 + 1, rows, MODE_LOGPOLAR)
    o = eye * cols
    pa = py - float(y0)
    pb = py - float(y0 + 1)
    top = (edge_tap(src, er, e, m, tp, ya, o, x0, wp.vec2(px - float(x0), pa)) * (1.0 - fx)
           + edge_tap(src, er, e, m, tp, ya, o, x1, wp.vec2(px - float(x1), pa)) * fx)
    bot = (edge_tap(src, er, e, m, tp, yb, o, x0, wp.vec2(px - float(x0), pb)) * (1.0 - fx)
           + edge_tap(src, er, e, m, tp, yb, o, x1, wp.vec2(px - float(x1), pb)) * fx)
    return top * (1.0 - fy) + bot * fy


def edge_read_args(ctx: Context) -> EdgeRead:
    """The inverse pass's EdgeRead: on where the plan reads the edge samples (reads_samples), else
    off with empty arrays; EDGE_READ_SIGMA and EDGE_READ_OVER_BUFFER as they are now."""
    p, er = ctx.plan, EdgeRead()
    er.on = int(reads_samples(p))
    er.k = p.edge_k_max
    er.inv_two_sigma2 = 1.0 / (2.0 * EDGE_READ_SIGMA * EDGE_READ_SIGMA)
    er.over_buffer = int(EDGE_READ_OVER_BUFFER)
    if er.on:
        er.pattern = pattern_table(er.k, str(ctx.device))
        er.samples, er.edge_rays = ctx.buffers["edge_color"], ctx.buffers["edge_rays"]
    return er
