"""Where each thread's texel is and which ray it takes: shared by the trace, shade, fill and
resample kernels. A buffer texel -> a display point -> the eye's ray (display/pinhole.py)."""

from __future__ import annotations

import warp as wp

from ..foveation import INSET_MARGIN, wp_annulus_spacing, wp_annulus_to_display
from ..display.pinhole import wp_world_direction
from .settings import resident_threads
from .structs import MODE_LOGPOLAR, EyeCamera, GBuffer, MapParams, TemporalParams, TexelWalk


@wp.func
def clamp_index(i: int, n: int):
    """i clamped to [0, n) (n >= 1). The lower bound last: the compiler then knows the index is
    not negative and drops the wrap Warp's array access adds for negative indices."""
    return wp.max(wp.min(i, n - 1), 0)


@wp.func
def wrap_row(y: int, rows: int, mode: int):
    """Row y one step outside [0, rows) brought back: wrapped in the log-polar buffer (theta),
    clamped in a Cartesian one."""
    if mode == MODE_LOGPOLAR:
        if y < 0:
            return y + rows
        if y >= rows:
            return y - rows
        return y
    return clamp_index(y, rows)


@wp.func
def eye_of(c: int, width: int):
    """(eye, the eye's first column) of column c of a row holding both eyes side by side, each
    `width` wide (c < 2 width): a comparison, not an integer division, which costs more than a
    display pass's whole lookup; the max lets the compiler see the column is not negative."""
    return wp.vec2i(wp.where(c < width, 0, 1), wp.where(c < width, 0, wp.max(width, 0)))


@wp.func
def edge_eccentricity(e: EyeCamera, m: MapParams, p: wp.vec2):
    """0 at the gaze, 1 at half the display's width from it and beyond: where TAA's blend weight
    and the jitter's fade ramp, which must agree."""
    return wp.clamp(wp.length(p - e.gaze) / (0.5 * m.width), 0.0, 1.0)


@wp.func
def eye_jitter(e: EyeCamera, t: TemporalParams):
    """This eye's jitter: the frame's, shifted by the eye's jitter_shift and wrapped into
    [-0.5, 0.5) (a Cranley-Patterson rotation: each eye still runs through a low-discrepancy
    sequence). No jitter stays none."""
    j = t.jitter
    if (e.jitter_shift[0] == 0.0 and e.jitter_shift[1] == 0.0) or (j[0] == 0.0 and j[1] == 0.0):
        return j
    x = j[0] + e.jitter_shift[0]
    y = j[1] + e.jitter_shift[1]
    if x >= 0.5:
        x = x - 1.0
    if y >= 0.5:
        y = y - 1.0
    return wp.vec2(x, y)


@wp.func
def buffer_jitter(e: EyeCamera, m: MapParams, t: TemporalParams, col: int):
    """The jitter of the log-polar buffer's column col, in texels: the eye's, times buffer_jitter,
    its box along each axis spanning at most buffer_jitter_px display pixels (the texel's spacing
    there: the offset times min(1, px / spacing)). The
    history averages the samples over the jitter's box, a blur as wide as the box: where texels
    span many pixels a box of the whole texel blurs what the inverse pass could resolve. The
    columns' spacings differ little, so a texel's neighbours' samples lie about as far from their
    centres (at_centre's resample)."""
    j = eye_jitter(e, t) * t.buffer_jitter
    if t.buffer_jitter_px == 0.0 or (j[0] == 0.0 and j[1] == 0.0):
        return j
    return spaced_jitter(j, t, wp_annulus_spacing(float(col) + 0.5, m.bw, m.bh, e.L, e.log_r0, m.inv_alpha))


@wp.func
def buffer_jitter_spaced(e: EyeCamera, t: TemporalParams, s: wp.vec2):
    """buffer_jitter, given its column's spacing s (wp_annulus_spacing at the column's centre),
    for a caller that needs the spacing too (the accumulation's texel size)."""
    j = eye_jitter(e, t) * t.buffer_jitter
    if t.buffer_jitter_px == 0.0 or (j[0] == 0.0 and j[1] == 0.0):
        return j
    return spaced_jitter(j, t, s)


@wp.func
def spaced_jitter(j: wp.vec2, t: TemporalParams, s: wp.vec2):
    return wp.vec2(j[0] * wp.min(1.0, t.buffer_jitter_px / s[0]), j[1] * wp.min(1.0, t.buffer_jitter_px / s[1]))


@wp.func
def jitter_at(e: EyeCamera, m: MapParams, t: TemporalParams, p: wp.vec2):
    """This frame's jitter for a sample near display point p. It fades from the gaze to the
    display's edge as far as TAA's history does there (the image moving at the edge: TaaSettings.
    motion_px): jitter that no history averages is flicker."""
    j = eye_jitter(e, t)
    if t.jitter_fade == 0.0:  # every frame without TAA in motion: skip the distance (the display pass's per-pixel cost)
        return j
    return j * (1.0 - edge_eccentricity(e, m, p) * t.jitter_fade)


@wp.func
def jitter_at_eccentricity(t: TemporalParams, ecc: float):
    """jitter_at for a point whose edge_eccentricity is known (TAA needs it for its weight too)."""
    return t.jitter * (1.0 - ecc * t.jitter_fade)


@wp.func
def raygen_cartesian(col: int, row: int, e: EyeCamera, m: MapParams, t: TemporalParams):
    p = wp.vec2(float(col) + 0.5, float(row) + 0.5)
    return p + jitter_at(e, m, t, p)


@wp.func
def bilinear_cell(tx: float, ty: float, cols: int):
    """A bilinear tap's cell at texel coordinates (tx, ty), texel centres at integers: (x0, y0, fx,
    fy, x1), the column clamped into [0, cols - 1]; rows are the caller's (clamped or wrapped)."""
    tx = wp.clamp(tx, 0.0, float(cols - 1))
    x0 = int(wp.floor(tx))
    y0 = int(wp.floor(ty))
    return x0, y0, tx - float(x0), ty - float(y0), wp.min(x0 + 1, cols - 1)


@wp.func
def logpolar_jitter(col: int, row: int, e: EyeCamera, m: MapParams, t: TemporalParams):
    """The offset of log-polar texel (col, row)'s own sample from its centre, in texels (what
    raygen_logpolar traces; the inverse pass's edge read places the sample there)."""
    return faded_jitter(col, row, e, m, t, buffer_jitter(e, m, t, col))


@wp.func
def faded_jitter(col: int, row: int, e: EyeCamera, m: MapParams, t: TemporalParams, j: wp.vec2):
    """logpolar_jitter, given the column's buffer_jitter j (a caller that has it)."""
    # jitter_fade is 0 with the accumulation, buffer_jitter 1 without
    if t.jitter_fade != 0.0 and (j[0] != 0.0 or j[1] != 0.0):
        # the fade depends on where the texel's centre lands: one more mapping, only in motion
        j = jitter_at(e, m, t, wp_annulus_to_display(float(col) + 0.5, float(row) + 0.5, m.bw, m.bh, e.L, e.log_r0,
                                                     m.inv_alpha, e.gaze))
    return j


@wp.func
def raygen_logpolar(col: int, row: int, e: EyeCamera, m: MapParams, t: TemporalParams):
    return raygen_logpolar_jittered(col, row, e, m, t, buffer_jitter(e, m, t, col))


@wp.func
def raygen_logpolar_jittered(col: int, row: int, e: EyeCamera, m: MapParams, t: TemporalParams, buffer_j: wp.vec2):
    """raygen_logpolar, given the column's buffer_jitter (a caller that has it)."""
    j = faded_jitter(col, row, e, m, t, buffer_j)
    return wp_annulus_to_display(float(col) + 0.5 + j[0], float(row) + 0.5 + j[1], m.bw, m.bh, e.L, e.log_r0,
                                 m.inv_alpha, e.gaze)


@wp.func
def logpolar_spread(col: int, e: EyeCamera, m: MapParams):
    """The ray cone of a log-polar texel in column col (radians, for texture LOD): its larger
    spacing, at least a display pixel, as an angle on the axis."""
    sp = wp_annulus_spacing(float(col) + 0.5, m.bw, m.bh, e.L, e.log_r0, m.inv_alpha)
    return wp.max(wp.max(sp[0], sp[1]), 1.0) * e.inv_fy


@wp.func
def texel_margin(col: int, e: EyeCamera, m: MapParams):
    """Two texel spacings (three for the 4 x 4 filters) and a pixel: how far the inverse pass's
    taps reach from a texel."""
    spacing = wp_annulus_spacing(float(col) + 0.5, m.bw, m.bh, e.L, e.log_r0, m.inv_alpha)
    return (2.0 + m.extra_reach) * wp.max(spacing[0], spacing[1]) + 1.0


@wp.func
def logpolar_texel_needed(col: int, p: wp.vec2, e: EyeCamera, m: MapParams):
    """A texel is traced if its display point, grown by its margin, touches the display: the
    inverse pass's bilinear taps at the display's edge must all be traced."""
    margin = texel_margin(col, e, m)
    return p[0] > -margin and p[0] < m.width + margin and p[1] > -margin and p[1] < m.height + margin


@wp.func
def visible_at(w: TexelWalk, eye: int, p: wp.vec2):
    """Is display point p outside the hidden area (what the lens never shows)?"""
    if w.has_hidden == 0:
        return True
    x = clamp_index(int(wp.floor(p[0])), w.width)
    y = clamp_index(int(wp.floor(p[1])), w.height)
    return w.hidden[y, eye * w.width + x] == wp.uint8(0)


@wp.func
def shown_at(w: TexelWalk, m: MapParams, eye: int, q: wp.vec2):
    """Is undistorted point q in the rendered field: inside the lens's image and outside the hidden
    area? (What the inverse pass shows black, and TAA keeps black.)"""
    if q[0] < 0.0 or q[0] > m.width or q[1] < 0.0 or q[1] > m.height:
        return False
    return visible_at(w, eye, q)


@wp.func
def visible_near(w: TexelWalk, eye: int, p: wp.vec2, r: float):
    """Does any visible pixel lie within about r of p (the point and eight around it)? A texel
    whose bilinear taps reach a visible pixel must be traced."""
    if w.has_hidden == 0:
        return True
    if visible_at(w, eye, p):
        return True
    for k in range(8):
        a = 0.7853981633974483 * float(k)
        if visible_at(w, eye, p + r * wp.vec2(wp.cos(a), wp.sin(a))):
            return True
    return False


@wp.func
def eye_ray(e: EyeCamera, p: wp.vec2):
    return wp_world_direction(p[0], p[1], e.cx, e.cy, e.inv_fx, e.inv_fy, e.forward, e.right, e.up)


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
def launch_texel(tid: int, walk: TexelWalk, gb: GBuffer, inset: GBuffer):
    """Thread of a trace or shade launch -> (row, column, 1 for an inset texel else 0): threads
    [0, n_buffer) take the buffer, the rest the inset. Row -1: no texel."""
    is_inset = int(0)
    rows = gb.material.shape[0]
    cols2 = gb.material.shape[1]
    if tid >= walk.n_buffer:
        tid = tid - walk.n_buffer
        is_inset = 1
        rows = inset.material.shape[0]
        cols2 = inset.material.shape[1]
    if walk.pair_eyes == 0:
        t = texel_of(tid, rows, cols2, walk.tile_w, walk.tile_h)
        return wp.vec3i(t[0], t[1], is_inset)
    # the two eyes' rays through the same texel differ by the IPD only: in neighbouring lanes of
    # a warp they take the same path through the BVH (the seed's reason for one stereo launch)
    half = cols2 / 2
    t = texel_of(tid / 2, rows, half, walk.tile_w, walk.tile_h)
    if t[0] < 0:
        return wp.vec3i(-1, -1, is_inset)
    return wp.vec3i(t[0], (tid % 2) * half + t[1], is_inset)


@wp.func
def inset_point(e: EyeCamera, m: MapParams, t: TemporalParams, row: int, col: int):
    """Inset texel (row, col) of one eye -> the centre of the display pixel it holds."""
    p = wp.vec2(float(e.inset_x0 + col) + 0.5, float(e.inset_y0 + row) + 0.5)
    return p + jitter_at(e, m, t, p)


@wp.func
def inset_texel_needed(e: EyeCamera, m: MapParams, p: wp.vec2):
    """Traced if on the display and within the inset radius (+ the margin its bilinear taps need)."""
    d = p - e.gaze
    rr = e.inset_r + INSET_MARGIN
    return e.inset_r > 0.0 and wp.dot(d, d) < rr * rr and p[0] > 0.0 and p[0] < m.width and p[1] > 0.0 and p[1] < m.height


@wp.func
def in_inset(e: EyeCamera, q: wp.vec2):
    d = q - e.gaze
    return e.inset_r > 0.0 and wp.dot(d, d) < e.inset_r * e.inset_r


@wp.func
def inset_pixel_of(e: EyeCamera, eye: int, q: wp.vec2, side: int):
    """(row, column) of the inset texel holding the display pixel that contains point q."""
    i = clamp_index(int(wp.floor(q[1])) - e.inset_y0, side)
    return wp.vec2i(i, eye * side + clamp_index(int(wp.floor(q[0])) - e.inset_x0, side))


@wp.func
def copy_texel(src: GBuffer, i: int, j: int, dst: GBuffer, row: int, c: int):
    dst.position[row, c] = src.position[i, j]
    dst.normal[row, c] = src.normal[i, j]
    dst.albedo[row, c] = src.albedo[i, j]
    dst.depth[row, c] = src.depth[i, j]
    dst.material[row, c] = src.material[i, j]
    dst.geo_normal[row, c] = src.geo_normal[i, j]


@wp.func
def mark_untraced(gb: GBuffer, row: int, c: int, material: int):
    gb.material[row, c] = material
    gb.depth[row, c] = wp.inf
    gb.position[row, c] = wp.vec3(wp.nan)


def launch_size(dim: tuple[int, int], tile: tuple[int, int]) -> int:
    """Threads for a (rows, cols) buffer walked in tiles (whole tiles, the excess returns early)."""
    tw, th = tile
    if tw == 0:
        return dim[0] * dim[1]
    return -(-dim[0] // th) * th * (-(-dim[1] // tw) * tw)


def texel_walk(ctx) -> TexelWalk:
    """The trace and shade launches' struct, from the plan and the launch settings: which thread
    takes which texel (the buffer's tiles, then the inset's), and for a persistent trace launch how
    many threads it holds and their counter. Each pass that walks texels binds its own."""
    plan, launch, device = ctx.plan, ctx.launch, ctx.device

    def threads(rows: int, cols: int) -> int:
        if launch.pair_eyes:
            return 2 * launch_size((rows, cols), launch.tile)
        return launch_size((rows, 2 * cols), launch.tile)

    w = TexelWalk()
    w.mode, w.cols, w.n_buffer, w.pair_eyes = plan.mode, plan.cols, threads(plan.rows, plan.cols), int(launch.pair_eyes)
    w.tile_w, w.tile_h = launch.tile
    w.width, w.height = plan.width, plan.height
    w.hidden, w.has_hidden = ctx.hidden, int(ctx.has_hidden)
    w.n_items = w.n_buffer + (threads(plan.inset_side, plan.inset_side) if plan.inset_side else 0)
    w.n_resident = min(w.n_items, resident_threads(launch, wp.get_device(device).sm_count))
    w.work = wp.zeros(1, dtype=wp.int32, device=device)
    return w


@wp.func
def jittered_texel_at(mode: int, t: wp.vec2, jit: wp.vec2, cols: int, rows: int):
    """(column, row) of the texel whose jittered sample is nearest to buffer point t (the display
    point already mapped: wp_display_to_annulus, or itself for a Cartesian buffer)."""
    i = clamp_index(int(wp.floor(t[0] - jit[0])), cols)
    j = int(wp.floor(t[1] - jit[1]))
    if mode == MODE_LOGPOLAR:
        # the angle's row: t[1] is in [0, rows] and the jitter within half a texel, so j is in
        # [-1, rows] and one step of wrap each way is the modulo (two integer divisions saved)
        if j < 0:
            j += rows
        elif j >= rows:
            j -= rows
    else:
        j = wp.clamp(j, 0, rows - 1)
    return wp.vec2i(i, j)


@wp.func
def texel_depth(material: wp.array2d(dtype=wp.int32), depth: wp.array2d(dtype=float), row: int, col: int):
    """The distance texel (row, col) of a G-buffer saw; 0: no surface (a miss, untraced)."""
    if material[row, col] >= 0:
        return depth[row, col]
    return float(0.0)
