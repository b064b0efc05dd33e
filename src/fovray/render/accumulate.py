"""BufferAccumulation: temporal accumulation in the log-polar buffer, where the periphery's samples
live (Koskela et al. 2019), after shading and the inset fill, before the blur and the inverse pass.

Each texel's surface point (the G-buffer's hit; a far point along its ray for a miss) is
reprojected into last frame's buffer with last frame's eye and gaze (reproject.py): the grid
moves with the gaze, so a saccade reprojects instead of resetting. The history of the texel's
centre (the point's reprojection less this frame's jitter: fetching at the jittered point itself
would resample the history every frame) is fetched bilinearly (theta wraps) from the taps whose
surface the texel's 3 x 3 neighbourhood still sees (disocclusion: distance and normal; a texel
across an edge legitimately saw either side as its jitter moved), clipped in YCoCg to mean +-
gamma sigma of this frame's 3 x 3 texels (theta wraps; the box always holds the texel's own
value), and blended with this frame's value at the texel centre. This frame's weight falls with
the texel's size (a large texel aliases most, and moves least in texels), rises with the motion
in texels (a resampled history blurs), and never reaches 1 beyond the inset: the history is never
dropped there. With `warmup` 1 / (frames of history + 1) bounds it from below (SVGF's).

The pass owns ping-pong histories: colour, luminance moments (mean, mean square, frames; the
denoiser's variance, denoise.py), and the surface each texel showed. With `demodulate` (the
denoiser on) the colour history is illumination (colour / albedo) and the denoiser remodulates.

Cost (issue 31: 0.1 ms at Quest 3 / 0.25; 0.479 ms on the H100 in run 20, 108 registers, 2,940
warp instructions a warp). `benchmarks/kernel_sass.py fovray.render.accumulate accumulate_kernel`
(sm_90, built with no GPU): 108 -> 72 registers (16 -> 28 warps an SM at 128-thread blocks),
4815 -> 3172 static SASS, 72 -> 39 stores, 124 -> 110 MUFU, every frame bit-identical
(benchmarks/accum_digests.py).
From: flat buffer views and one index a texel (each 2D access paid its own negative-index wrap
and two multiplies), a 1D launch (no 64-bit division a thread), the record written before the
3 x 3 walk and the weight computed before it (less live across it), the taps' normal match as 4
bits, row and column offsets found once per walk and fetch, the Catmull-Rom surface test after
its 16 taps, this frame's value from the walk's colours, not 4 more taps, the column's spacing
once, no branch a texel in the walk, at_centre or the bilinear history (Warp re-selects every
value an if assigns). On an H200 the pass took 0.240 ms at Quest 3 / 0.25 and 0.109 at 0.1 after
these, 0.475 and 0.204 before (run 21). docs/periphery.md, "The accumulation's diet", has each
step's figures; gpu_batch.py accum-caps times LaunchSettings.accumulate_max_registers and
accumulate_block_dim. The second diet (run 22's Nsight: 1,980 warp instructions a texel, 221 us):
demodulate and the cell clip as kernel constants (variants), the taps' normals tested in a walk of
their own before the colours', the row without an integer division, the cameras read where used,
same_surface without branches; 3172 -> 2707 static SASS at 64 registers with no spill (the
default cap now; the compiler alone takes 84), every frame bit-identical on the CPU and on an
H200, and the pass 7-11 % faster there (run 23; docs/periphery.md, "The accumulation's second
diet")."""

from __future__ import annotations

import functools
import warp as wp

from ..display.transform import wp_luminance
from ..foveation import wp_annulus_spacing
# CELL_CLIPS, HISTORY_NAMES, MAX_ROWS and AccumulationSettings are this module's names too (what importers use)
from .accumulate_args import (CELL_CLIPS, HISTORY_NAMES, MAX_FRAMES, MAX_ROWS, AccumArgs, AccumulationSettings,
                              accumulation_args, accumulation_outputs)
from .graph import Context, Pass, Reflection
from .reproject import FAR, wp_reproject, wrap_dv
from .settings import LaunchSettings
from .structs import MAT_SKIPPED, MODE_LOGPOLAR
from .taa import from_ycocg4, ycocg4
from .texels import (buffer_jitter_spaced, clamp_index, eye_jitter, eye_of, eye_ray, raygen_cartesian,
                     raygen_logpolar_jittered, wrap_row)


@wp.func
def texel(a: AccumArgs, row: int, c: int):
    """The flat index of texel (row, c) in every buffer, not negative as the compiler sees it (so
    that no access adds Warp's wrap of negative indices)."""
    return wp.max(row * a.pitch + c, 0)


@wp.func
def row_of(i: int, pitch: int, inv_pitch: float):
    """i / pitch (0 <= i < 2^31, a quotient under MAX_ROWS; inv_pitch = 1 / pitch as a float)
    without an integer division, which cost 27 instructions (sm_90) ahead of every address: the
    float quotient (3 roundings of a part in 2^24 each) is within one of it there, and one step
    either way makes it exact (tests/render/test_accumulate_launch.py: against numpy)."""
    row = int(float(i) * inv_pitch)
    c = i - row * pitch
    return wp.where(c < 0, row - 1, wp.where(c >= pitch, row + 1, row))


@wp.func
def demodulated(a: AccumArgs, dm: int, i: int):
    """Texel i's colour, divided by its albedo where dm (the kernel's `demodulate`, a constant
    there) is 1 (a miss or black keeps it)."""
    return demodulated_as(a, dm, i, a.material[i])


@wp.func
def demodulated_as(a: AccumArgs, dm: int, i: int, mat: int):
    """demodulated, given the texel's material (already loaded)."""
    col = a.color[i]
    if dm == 0 or mat < 0:
        return col
    al = a.albedo[i]
    return wp.vec3(col[0] / wp.max(al[0], 1.0e-3), col[1] / wp.max(al[1], 1.0e-3), col[2] / wp.max(al[2], 1.0e-3))


@wp.func
def bilinear_footprint(tx: float, ty: float):
    """The bilinear footprint of texel coordinates (tx, ty), texel i's sample at i: its first tap
    (x0, y0) and the fraction (fx, fy) past it."""
    fx0 = wp.floor(tx)
    fy0 = wp.floor(ty)
    return int(fx0), int(fy0), tx - fx0, ty - fy0


@wp.func
def footprint_texels(a: AccumArgs, o: int, x0: int, y0: int):
    """The texel() of each of a footprint's 4 taps (in the eye whose columns start at o: columns
    clamped, rows wrapped in theta; the first row's two, then the next's), its 2 rows and 2
    columns found once."""
    r0 = wrap_row(y0, a.rows, a.mode) * a.pitch
    r1 = wrap_row(y0 + 1, a.rows, a.mode) * a.pitch
    c0 = o + wp.min(x0, a.cols - 1)
    c1 = o + wp.min(x0 + 1, a.cols - 1)
    return wp.vec4i(wp.max(r0 + c0, 0), wp.max(r0 + c1, 0), wp.max(r1 + c0, 0), wp.max(r1 + c1, 0))


@wp.func
def tap_weight(fx: float, fy: float, k: int):
    """Tap k's bilinear weight (footprint_texels' order)."""
    return wp.where(k % 2 == 1, fx, 1.0 - fx) * wp.where(k / 2 == 1, fy, 1.0 - fy)


@wp.func
def at_centre(a: AccumArgs, dm: int, eye: int, col: int, row: int, jitter: wp.vec2):
    """This frame's colour at the texel's centre: the bilinear mean of the jittered samples about
    it (texel i holds the sample at i + 0.5 + jitter). Smooth shading then reads the same every
    frame whatever the jitter, and only what a texel cannot resolve (edges, texture) varies, which
    the history averages."""
    tx = wp.clamp(float(col) - jitter[0], 0.0, float(a.cols - 1))
    x0, y0, fx, fy = bilinear_footprint(tx, float(row) - jitter[1])
    o = eye * a.cols
    acc = wp.vec3(0.0)
    wsum = float(0.0)
    taps = footprint_texels(a, o, x0, y0)
    for k in range(4):  # no branch (neighbourhood's way): an untraced tap's colour is selected to 0
        w = tap_weight(fx, fy, k)
        m = a.material[taps[k]]
        traced = m != MAT_SKIPPED
        acc += w * wp.where(traced, demodulated_as(a, dm, taps[k], m), wp.vec3(0.0))
        wsum += wp.where(traced, w, 0.0)
    if wsum <= 0.0:
        return demodulated(a, dm, texel(a, row, o + col))
    return acc / wsum


@wp.func
def cell_clips(mode: int, span: wp.vec2, depth_tol: float):
    """Does AccumulationSettings.cell_clip (its index in CELL_CLIPS) apply where the 3 x 3 texels'
    distances span `span` (a miss counts as FAR)?"""
    if mode == 1:
        return span[1] >= 0.5 * FAR and span[0] < 0.5 * FAR
    if mode == 2:
        return span[1] > span[0] * (1.0 + depth_tol)
    return mode == 3


@wp.struct
class Neighbourhood:
    """What this frame's 3 x 3 texels about a texel say about its history, from one walk over
    them: the distances they see from last frame's eye (a texel across an edge sees either side
    as its jitter moves: history from either is its anti-aliased mean, not a disocclusion), which
    of the history footprint's 4 taps' normals match one of theirs, and the YCoCg box
    the history is clipped to (with AccumulationSettings.cell_clip, within the 2 x 2 cell's range
    where it applies)."""

    span: wp.vec2  # min, max distance (a miss counts as FAR)
    # bit k: tap k's normal is within normal_cos of a 3 x 3 texel's (bits, not the largest cosine:
    # 4 registers fewer, since the cosine is only compared)
    normal: int
    lo: wp.vec3  # the clip box in YCoCg: mean +- gamma sigma, always holding the texel's own value
    hi: wp.vec3


@wp.func
def tents(x0: int, c: int, f: float):
    """The bilinear weights along one axis of the texels c - 1, c, c + 1, for a footprint from
    x0 (c - 1 or c) a fraction f on: tap_weight's, and 0 off the footprint."""
    return wp.vec3(wp.where(x0 < c, 1.0 - f, 0.0), wp.where(x0 < c, f, 1.0 - f), wp.where(x0 < c, 0.0, f))


@wp.func
def neighbourhood(a: AccumArgs, dm: int, cc: int, eye: int, col: int, row: int, jitter: wp.vec2, origin: wp.vec3,
                  taps: wp.vec4i):
    """This frame's value at texel (row, col) of one eye and its Neighbourhood (rows wrap in theta;
    untraced texels do not count), given this frame's jitter, last frame's eye `origin` and the
    history footprint's 4 taps (their texel(): their normals are read here); dm and cc are the
    kernel's constants (demodulated's, the cell clip's index). The value is at_centre's (with
    `resample`; else the texel's own): its footprint, about the texel's centre less a jitter
    within half a texel, lies within the 3 x 3 and holds the texel, and the walk meets its taps in
    at_centre's order, so the sums are at_centre's."""
    x0 = col
    y0 = row
    fx = float(0.0)
    fy = float(0.0)
    if a.resample != 0:  # else the texel's own weighs 1 (exactly), the others 0
        tx = wp.clamp(float(col) - jitter[0], 0.0, float(a.cols - 1))
        x0, y0, fx, fy = bilinear_footprint(tx, float(row) - jitter[1])
    wx = tents(x0, col, fx)
    wy = tents(y0, row, fy)
    acc = wp.vec3(0.0)
    wsum = float(0.0)
    lo = float(1.0e30)
    hi = float(-1.0e30)
    m1 = wp.vec3(0.0)
    m2 = wp.vec3(0.0)
    o = eye * a.cols
    clo = wp.vec3(1.0e30)
    chi = wp.vec3(-1.0e30)
    # the 3 rows' and 3 columns' flat offsets once, not per texel
    ry = wp.vec3i(wrap_row(row - 1, a.rows, a.mode) * a.pitch, row * a.pitch,
                  wrap_row(row + 1, a.rows, a.mode) * a.pitch)
    cx = wp.vec3i(o + clamp_index(col - 1, a.cols), o + col, o + clamp_index(col + 1, a.cols))
    # The taps' normals first, in a walk of their own: the 4 normals (12 registers) are then not
    # live across the colours' walk, which takes the materials as 2 bits a texel (mats' bit k:
    # traced, with their count from bit 20 on, a sum, not an or; best's bit 4 + k: a hit, above
    # the taps' 4)
    best = wp.where(a.normal_cos <= -1.0, 15, 0)  # as the largest cosine, from -1, was compared
    n0 = a.history.normal[taps[0]]
    n1 = a.history.normal[taps[1]]
    n2 = a.history.normal[taps[2]]
    n3 = a.history.normal[taps[3]]
    c = a.normal_cos
    mats = int(0)
    for k in range(9):
        i = wp.max(ry[k / 3] + cx[k % 3], 0)  # texel()
        m = a.material[i]
        mats = mats + wp.where(m != MAT_SKIPPED, (1 << k) + (1 << 20), 0)
        q = a.normal[i]
        bits = (wp.where(wp.dot(q, n0) >= c, 1, 0) | wp.where(wp.dot(q, n1) >= c, 2, 0)
                | wp.where(wp.dot(q, n2) >= c, 4, 0) | wp.where(wp.dot(q, n3) >= c, 8, 0))
        best = best | wp.where(m >= 0, bits | (1 << (4 + k)), 0)
    # No branch a texel: what an untraced one (or a miss's surface) would add is selected away, so
    # that each sum is not re-selected after an if (Warp's codegen: a select per value an if
    # assigns, some 20 a texel); its colour and surface are read but never used
    for k in range(9):
        i = wp.max(ry[k / 3] + cx[k % 3], 0)  # texel()
        traced = k == 4 or (mats & (1 << k)) != 0  # the texel itself is (else it restarted): no select
        hit = (best & (1 << (4 + k))) != 0
        v = wp.where(traced, demodulated_as(a, dm, i, wp.where(hit, 0, -1)), wp.vec3(0.0))
        w = wx[k % 3] * wy[k / 3]  # 0 off the footprint
        acc += w * v  # 0 where untraced: adds exactly nothing
        wsum += wp.where(traced, w, 0.0)
        t = ycocg4(v)
        m1 += t
        m2 += wp.cw_mul(t, t)
        # the texel and the next in u, v and both (none of it is built without a cell clip)
        if cc != 0 and (k == 4 or k == 5 or k == 7 or k == 8):
            clo = wp.min(clo, wp.where(traced, t, wp.vec3(1.0e30)))
            chi = wp.max(chi, wp.where(traced, t, wp.vec3(-1.0e30)))
        d = wp.where(hit, wp.length(a.position[i] - origin), FAR)  # a miss counts as FAR
        lo = wp.min(lo, wp.where(traced, d, 1.0e30))
        hi = wp.max(hi, wp.where(traced, d, -1.0e30))
    cur = acc
    if a.resample != 0:
        cur = acc / wsum  # the texel itself weighs at least 1/4
    nb = Neighbourhood()
    nb.span = wp.vec2(lo, hi)
    nb.normal = best & 15
    cy = ycocg4(cur)
    # n >= 1: the texel itself is traced (the caller restarts an untraced one); a count, as the
    # sum of 1.0 a traced texel it was
    n = float(mats >> 20)
    mean = m1 / n
    var = m2 / n - wp.cw_mul(mean, mean)
    r = a.gamma * wp.vec3(wp.sqrt(wp.max(var[0], 0.0)), wp.sqrt(wp.max(var[1], 0.0)), wp.sqrt(wp.max(var[2], 0.0)))
    # the box always holds this texel's own value: a texel unlike its neighbours (a lamp, a thin
    # line: common where texels are large) would otherwise be pulled to their mean every frame
    nb.lo = wp.vec3(wp.min(mean[0] - r[0], cy[0]), wp.min(mean[1] - r[1], cy[1]), wp.min(mean[2] - r[2], cy[2]))
    nb.hi = wp.vec3(wp.max(mean[0] + r[0], cy[0]), wp.max(mean[1] + r[1], cy[1]), wp.max(mean[2] + r[2], cy[2]))
    if cell_clips(cc, nb.span, a.depth_tol):  # both boxes hold cy: never empty
        nb.lo = wp.max(nb.lo, wp.min(clo, cy))
        nb.hi = wp.min(nb.hi, wp.max(chi, cy))
    return cur, nb


@wp.func
def same_surface(a: AccumArgs, i: int, origin: wp.vec3, near: float, far: float, normal_ok: bool):
    """Did history tap i show a surface this texel's neighbourhood still sees (its distance
    within [near, far], the neighbourhood's span widened by depth_tol; its normal one of theirs:
    `normal_ok`)? If not (-2) it was disoccluded; if so, its distance from `origin` (-1: a miss's
    record), which other_surface takes. No branch: as three early returns it was a branch a tap,
    each recomputing the span's bounds."""
    s = a.history.surface[i]
    hit = s[3] > 0.5
    d = wp.where(hit, wp.length(wp.vec3(s[0], s[1], s[2]) - origin), FAR)
    gone = s[3] < -0.5 or d < near or d > far  # -0.5: no surface (untraced)
    return wp.where(gone, -2.0, wp.where(hit, wp.where(normal_ok, d, -2.0), -1.0))


@wp.func
def catmull_rom(t: float):
    """Catmull-Rom weights of the taps at -1, 0, 1, 2 about a sample a fraction t past tap 0."""
    t2 = t * t
    t3 = t2 * t
    return wp.vec4(0.5 * (2.0 * t2 - t3 - t), 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0), 0.5 * (4.0 * t2 - 3.0 * t3 + t),
                   0.5 * (t3 - t2))


@wp.func
def history_sharp(a: AccumArgs, o: int, x0: int, y0: int, fx: float, fy: float, lo: wp.vec3, hi: wp.vec3):
    """The history at the sample by Catmull-Rom over its 4 x 4 taps, clamped to the range of the
    2 x 2 it lies in (no ringing past what bilinear could give); w < 0: a tap holds no surface
    (untraced, or under the inset), so the caller keeps the bilinear fetch. A bilinear fetch
    repeated every frame a surface moves blurs the history by a tent a frame; this one does not."""
    wx = catmull_rom(fx)
    wy = catmull_rom(fy)
    acc = wp.vec3(0.0)
    # every tap read, the surfaces' test once after: no branch a tap (a footprint beside an
    # untraced texel, the only one that ends early, is rare)
    untraced = float(0.0)
    # the 4 rows' and 4 columns' flat offsets once, not per tap
    ry = wp.vec4i(wrap_row(y0 - 1, a.rows, a.mode) * a.pitch, wrap_row(y0, a.rows, a.mode) * a.pitch,
                  wrap_row(y0 + 1, a.rows, a.mode) * a.pitch, wrap_row(y0 + 2, a.rows, a.mode) * a.pitch)
    cx = wp.vec4i(o + clamp_index(x0 - 1, a.cols), o + clamp_index(x0, a.cols), o + clamp_index(x0 + 1, a.cols),
                  o + clamp_index(x0 + 2, a.cols))
    for k in range(16):
        i = k % 4
        j = k / 4
        t = wp.max(ry[j] + cx[i], 0)  # texel()
        untraced = wp.min(untraced, a.history.surface[t][3])
        acc += (wx[i] * wy[j]) * a.history.color[t]
    if untraced < -0.5:
        return wp.vec4(0.0, 0.0, 0.0, -1.0)
    c = wp.vec3(wp.clamp(acc[0], lo[0], hi[0]), wp.clamp(acc[1], lo[1], hi[1]), wp.clamp(acc[2], lo[2], hi[2]))
    return wp.vec4(c[0], c[1], c[2], 1.0)


@wp.func
def history_fetch(a: AccumArgs, eye: int, x0: int, y0: int, fx: float, fy: float, origin: wp.vec3, nb: Neighbourhood):
    """Bilinear history (colour, luminance moments, weight) over the footprint (x0, y0, fx, fy) of
    one eye, from the taps whose surface the texel still sees (nb): a tap of a surface now gone
    would ghost. Also the heaviest of those taps (its texel()): whose surface the history mostly
    shows, and its distance (same_surface's)."""
    o = eye * a.cols
    rgb = wp.vec3(0.0)
    mom = wp.vec3(0.0)
    wsum = float(0.0)
    best = float(0.0)
    bi = int(0)
    bd = float(-1.0)
    lo = wp.vec3(1.0e30)
    hi = wp.vec3(-1.0e30)
    kept = int(0)
    taps = footprint_texels(a, o, x0, y0)
    near = nb.span[0] * (1.0 - a.depth_tol)
    far = nb.span[1] * (1.0 + a.depth_tol)
    for k in range(4):  # no branch a tap (neighbourhood's way): what a tap not kept adds is selected away
        w = tap_weight(fx, fy, k)
        i = taps[k]
        d = wp.where(w > 0.0, same_surface(a, i, origin, near, far, (nb.normal & (1 << k)) != 0), -2.0)
        ok = d > -1.5
        h = wp.where(ok, a.history.color[i], wp.vec3(0.0))
        wk = wp.where(ok, w, 0.0)
        rgb += wk * h
        mom += wk * wp.where(ok, a.history.moments[i], wp.vec3(0.0))
        wsum += wk
        lo = wp.min(lo, wp.where(ok, h, wp.vec3(1.0e30)))
        hi = wp.max(hi, wp.where(ok, h, wp.vec3(-1.0e30)))
        kept += wp.where(ok or w <= 0.0, 1, 0)  # a tap the sample does not reach cannot be another surface
        better = ok and w > best
        best = wp.where(better, w, best)
        bi = wp.where(better, i, bi)
        bd = wp.where(better, d, bd)
    if a.sharp != 0 and kept == 4:  # one surface under the whole footprint: the sharp fetch
        sh = history_sharp(a, o, x0, y0, fx, fy, lo, hi)
        if sh[3] > 0.0:
            rgb = wsum * wp.vec3(sh[0], sh[1], sh[2])
    return rgb, mom, wsum, bi, bd


@wp.func
def other_surface(a: AccumArgs, ds: float, hit: bool, dp: float):
    """Is the history record at distance ds from last frame's eye (-1: a miss's; same_surface's)
    another surface than this frame's point (`hit` or a miss, at distance dp): hit or miss, or a
    distance beyond depth_tol?"""
    if (ds >= 0.0) != hit:
        return True
    if not hit:
        return False
    return wp.abs(ds - dp) > a.depth_tol * dp


@wp.func
def clipped(h: wp.vec3, nb: Neighbourhood):
    """History h clipped to the neighbourhood's YCoCg box."""
    hy = ycocg4(h)
    return from_ycocg4(wp.vec3(wp.clamp(hy[0], nb.lo[0], nb.hi[0]), wp.clamp(hy[1], nb.lo[1], nb.hi[1]),
                               wp.clamp(hy[2], nb.lo[2], nb.hi[2])))


@wp.func
def write_fresh(a: AccumArgs, i: int, cur: wp.vec3):
    """A history that starts at this frame's value."""
    lum = wp_luminance(cur)
    a.next.color[i] = cur
    a.next.moments[i] = wp.vec3(lum, lum * lum, 1.0)


@wp.func
def write_restart(a: AccumArgs, i: int, cur: wp.vec3, p: wp.vec4, n: wp.vec3):
    write_fresh(a, i, cur)
    a.next.surface[i] = p
    a.next.normal[i] = n


@functools.cache
def accumulate_kernel(max_registers: int | None = None, block_dim: int = LaunchSettings.accumulate_block_dim,
                      demodulate: bool = False, cell_clip: int = 0):
    """The accumulation's kernel (a thread a texel, both eyes' rows flat) at a CUDA register cap
    (LaunchSettings.accumulate_max_registers; None: the compiler's choice) for launches of
    `block_dim` threads a block, in a module of its own (a block size apart, so that the kernel
    cache builds each variant under its own hash; the code is the same). `demodulate` (the
    denoiser's illumination history) and `cell_clip` (AccumulationSettings.cell_clip's index in
    CELL_CLIPS) are compile-time constants: as runtime flags the albedo's loads and divisions
    were if-converted into every texel of the walk whether used or not (sm_90: 395 instructions,
    some 180 executed a warp), and the cell clip's box kept 6 registers across it. Its body is
    here, not a wp.func the kernel calls: that cost 76 instructions more (sm_90)."""
    def accumulate_buffer(a: AccumArgs):
        dm = wp.static(int(demodulate))
        cc = wp.static(cell_clip)
        # a launch of one dimension: a 2D launch's thread index costs a 64-bit division (Warp's
        # size_t), row_of none
        i = wp.tid()
        row = row_of(i, a.pitch, a.inv_pitch)
        c = i - row * a.pitch
        ex = eye_of(c, a.cols)
        eye = ex[0]
        col = c - ex[1]
        # the eyes' cameras read where each part is used (a struct a call takes, its fields that
        # call's), not copied up front: the copy loaded every field the miss's ray and the
        # reprojection use before the first branch (50 loads, the prelude's peak of registers)
        tp = a.temporal[0]
        jit = wp.vec2(0.0)
        size = float(1.0)  # the texel's size, display pixels (1 in a Cartesian buffer)
        if a.mode == MODE_LOGPOLAR:
            # the column's spacing once: the jitter's bound and the texel's size (wp_texel_size) both take it
            sp = wp_annulus_spacing(float(col) + 0.5, a.map.bw, a.map.bh, a.eyes[eye].L, a.eyes[eye].log_r0,
                                    a.map.inv_alpha)
            jit = buffer_jitter_spaced(a.eyes[eye], tp, sp)
            size = wp.max(sp[0], sp[1])
        else:
            jit = eye_jitter(a.eyes[eye], tp)
        mat = a.material[i]
        n = wp.vec3(0.0)
        p = wp.vec4(0.0, 0.0, 0.0, -1.0)
        uvok = wp.vec3(0.0)
        restart = mat == MAT_SKIPPED or col < a.eyes[eye].inset_c0  # no ray, or a texel the inset fills: no history
        if not restart:
            if mat >= 0:
                q = a.position[i]
                n = a.normal[i]
                p = wp.vec4(q[0], q[1], q[2], 1.0)
            else:  # a miss: the far point along this frame's ray (the jittered sample's)
                e = a.eyes[eye]
                s = wp.vec2(0.0)
                if a.mode == MODE_LOGPOLAR:
                    s = raygen_logpolar_jittered(col, row, e, a.map, tp, jit)  # the jitter is buffer_jitter's
                else:
                    s = raygen_cartesian(col, row, e, a.map, tp)
                q = e.origin + FAR * eye_ray(e, s)
                p = wp.vec4(q[0], q[1], q[2], 0.0)
            if tp.reproject == 0:
                restart = True
            else:
                uvok = wp_reproject(wp.vec3(p[0], p[1], p[2]), a.prev[eye], a.map, a.mode)
                restart = uvok[2] < 0.5 or uvok[0] >= a.map.bw
        if restart:  # this frame's value alone: at_centre's 4 taps, not the 3 x 3 walk
            cur = demodulated(a, dm, i)
            if a.resample != 0:
                cur = at_centre(a, dm, eye, col, row, jit)
            write_restart(a, i, cur, p, n)
            return
        po = a.prev[eye].origin  # last frame's eye
        # This frame's surface is the record (what the disocclusion test checks next frame) unless
        # the history kept shows another (below); written now, so that p and n do not stay live
        a.next.surface[i] = p
        a.next.normal[i] = n
        hit = p[3] > 0.5
        dp = float(0.0)
        if hit:
            dp = wp.length(wp.vec3(p[0], p[1], p[2]) - po)
        # this frame's weight: it falls with the texel's size and rises with how far the surface
        # moved in texels (this frame's sample sits at the texel centre + jitter); all that uses the
        # reprojection comes before the walk, which then keeps none of it live
        du = uvok[0] - (float(col) + 0.5 + jit[0])
        dv = uvok[1] - (float(row) + 0.5 + jit[1])
        if a.mode == MODE_LOGPOLAR:
            dv = wrap_dv(dv, a.map.bh)
        moved = wp.sqrt(du * du + dv * dv)
        w = wp.clamp(a.w_current / size, a.w_floor, a.w_current)
        w = w + (a.w_motion - w) * wp.min(moved * a.inv_motion_texels, 1.0)
        # the point is this frame's jittered sample, at the texel centre + jitter: the history of the
        # texel centre lies as far from where the point was (fetching at the point itself would
        # resample the history by the jitter every frame, a blur even when nothing moves)
        hu = uvok[0] - jit[0]
        hv = uvok[1] - jit[1]
        if a.mode == MODE_LOGPOLAR:
            if hv < 0.0:
                hv = hv + a.map.bh
            elif hv >= a.map.bh:
                hv = hv - a.map.bh
        x0, y0, fx, fy = bilinear_footprint(wp.clamp(hu - 0.5, 0.0, float(a.cols - 1)), hv - 0.5)
        # one walk over the 3 x 3 texels serves the disocclusion test of all 4 taps and the clip
        o = eye * a.cols
        cur, nb = neighbourhood(a, dm, cc, eye, col, row, jit, po, footprint_texels(a, o, x0, y0))
        rgb, mom, wsum, bi, bd = history_fetch(a, eye, x0, y0, fx, fy, po, nb)
        if wsum < 0.5:  # most of the footprint shows another surface: disoccluded
            write_fresh(a, i, cur)
            return
        h = rgb / wsum
        m = mom / wsum
        frames = m[2]
        w = wp.max(w, a.warmup / (frames + 1.0))
        h = clipped(h, nb)
        acc = h + w * (cur - h)
        acc = wp.vec3(wp.max(acc[0], 0.0), wp.max(acc[1], 0.0), wp.max(acc[2], 0.0))
        lum = wp_luminance(cur)
        wm = wp.max(a.w_moments, 1.0 / (frames + 1.0))
        a.next.color[i] = acc
        a.next.moments[i] = wp.vec3(m[0] + wm * (lum - m[0]), m[1] + wm * (lum * lum - m[1]),
                                    wp.min(frames + 1.0, MAX_FRAMES))
        # The record must be the surface the colour shows. A history kept across an edge (the 3 x 3
        # span still sees its surface) shows the tap's surface, not this texel's new one: recording
        # the new one let a moving object's history pass as the wall's ever after, left to the
        # variance clip alone, which a textured wall keeps wide (tests/render/test_ghosting.py). A
        # static edge keeps a surface its neighbourhood always sees: nothing changes there.
        if other_surface(a, bd, hit, dp):
            a.next.surface[i] = a.history.surface[bi]
            a.next.normal[i] = a.history.normal[bi]

    from .device import capped_kernel

    suffix = ("_dm" if demodulate else "") + (f"_clip{cell_clip}" if cell_clip else "")
    return capped_kernel(accumulate_buffer, "accumulate_buffer", max_registers,
                         suffix + ("" if block_dim == LaunchSettings.accumulate_block_dim else f"_b{block_dim}"))


class BufferAccumulation(Pass):
    name = "accumulate"

    def enabled(self, plan) -> bool:
        return plan.accumulate or plan.denoise

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "eyes_prev", "color", "position", "normal", "albedo", "material"),
                          outputs=accumulation_outputs())

    def bind(self, ctx: Context) -> None:
        self.settings = ctx.accumulation or AccumulationSettings()
        self.args = accumulation_args(ctx, self.settings)
        launch = ctx.launch  # the kernel's constants are the frame's settings: chosen once, not a frame
        self.kernel = accumulate_kernel(launch.accumulate_max_registers, launch.accumulate_block_dim,
                                        bool(ctx.plan.denoise), CELL_CLIPS.index(self.settings.cell_clip))

    def execute(self, ctx: Context) -> None:
        parity, p, b = ctx.frame.parity, ctx.plan, ctx.buffers
        wp.launch(self.kernel, dim=p.rows * 2 * p.cols, device=ctx.device,
                  block_dim=ctx.launch.accumulate_block_dim, inputs=[self.args[parity]])
        if not p.denoise:  # else the denoiser writes `color` from the history (remodulated: denoise.py)
            wp.copy(b["color"], b[f"accum_color_{1 - parity}"])  # a device copy, not a kernel

