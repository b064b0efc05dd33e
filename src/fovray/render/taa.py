"""TemporalAA: the displayed image accumulates over frames whose samples are jittered within
their texels, so the periphery's coarse grid and the 1-spp full frame stop crawling and sparkling
under a moving head.

History lives in display space. Each pixel's surface point (the G-buffer hit under it) is
projected with last frame's eyes to find where it was; the history there is used unless it shows
another surface (depth rejection: disocclusion) and is clipped to the current pixel and its four
neighbours in YCoCg (variance clipping: no ghosting). This frame's weight grows from the gaze to the
display's edge, where a still image gains most from history; where the image moves it grows to
1 there, since a moving, blurred periphery loses more to history's lag than it gains
(BENCHMARKS.md, "TAA's weights"); the fovea keeps its history in motion. The jitter fades with
the history (texels.jitter_at): jitter that no history averages is flicker. A saccade moves the
log-polar grid's centre: the renderer resets the history then.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..errors import FovrayError
from ..display.pinhole import project, world_directions, wp_project
from ..display.transform import DisplayTransform, encode_display
from .graph import DISPLAY, Context, Pass, Reflection, Resource
from .inverse import display_source, panel_point
from .settings import number
from .structs import OPAQUE, EyeCamera, MapParams, TemporalParams, map_params
from .texels import clamp_index, edge_eccentricity, eye_of, eye_ray, in_inset


@dataclass(frozen=True)
class TaaSettings:
    current_fovea: float = 0.25  # weight of this frame at the gaze (less history: stays sharp)
    current_periphery: float = 0.08  # at half the display's width from the gaze and beyond, still
    motion_px: float = 2.0  # there, this frame's weight reaches 1 (and the jitter 0) where the image moved this far (0: off)
    gamma: float = 1.25  # variance clip: history within mean +- gamma sigma of the neighbourhood
    depth_tolerance: float = 0.05  # relative: history from a surface this much nearer/farther is rejected
    saccade_deg: float = 2.0  # a gaze jump larger than this resets the history
    jitter: bool = True  # off: every frame samples the texel centres (for tests of the reprojection)
    # foveated: accumulate in the log-polar buffer (render/accumulate.py), jitter its grid unfaded
    # and leave the display history to the inset and its blend band; off: display space alone
    accumulate: bool = True
    # with the accumulation, the log-polar grid's jitter as a fraction of the texel (its box over
    # the texel, which the history averages, is a blur as wide as the texel)...
    buffer_jitter: float = 1.0
    # ...and its box spans at most this many display pixels along each axis (0: no bound), less of
    # the texel where texels are larger.
    # Half a pixel: along `pan`, static error beyond 10 deg 8 to 18 % lower than the whole texel's
    # on the Cornell box and the rooms, 2 to 5 % on the objects (docs/periphery.md, "The first blur")
    buffer_jitter_px: float = 0.5

    def __post_init__(self):
        for name, lo, hi in (("current_fovea", 1e-3, 1.0), ("current_periphery", 1e-3, 1.0), ("motion_px", 0.0, 1e4),
                             ("gamma", 1e-3, 1e9), ("depth_tolerance", 1e-6, 1e3), ("saccade_deg", 0.0, 360.0),
                             ("buffer_jitter", 0.0, 1.0), ("buffer_jitter_px", 0.0, 1e4)):
            number(getattr(self, name), f"TaaSettings.{name}", lo, hi)
        if not isinstance(self.jitter, bool):
            raise FovrayError(f"TaaSettings.jitter {self.jitter!r} is not usable: allowed True or False")
        if not isinstance(self.accumulate, bool):
            raise FovrayError(f"TaaSettings.accumulate {self.accumulate!r} is not usable: allowed True or False")


def is_saccade(eyes, gaze_px, last_gaze, settings: TaaSettings) -> bool:
    """A gaze jump above the threshold (or no last gaze): the log-polar grid's centre moved, so
    the history is stale."""
    if last_gaze is None:
        return True
    limit = math.radians(settings.saccade_deg)
    return any(math.hypot(g[0] - p[0], g[1] - p[1]) / e.focal_px > limit for e, g, p in zip(eyes, gaze_px, last_gaze))


def edge_motion_px(eyes, last_eyes, gaze_px, width: int, height: int) -> float:
    """How far the image moved since last frame at half the display's width from the gaze (the
    mean over eight far points and both eyes): where TAA's history fades (TaaSettings.motion_px)."""
    a = np.arange(8) * (np.pi / 4)
    moved = []
    for e, p, g in zip(eyes, last_eyes, gaze_px):
        x = np.clip(g[0] + 0.5 * width * np.cos(a), 0.5, width - 0.5)
        y = np.clip(g[1] + 0.5 * width * np.sin(a), 0.5, height - 0.5)
        far = e.position + 1e4 * world_directions(x, y, e.k, e.forward, e.right, e.up)
        px, py, _ = project(far, p.k, p.position, p.forward, p.right, p.up)
        moved.append(np.nan_to_num(np.hypot(px - x, py - y), nan=1e9))
    return float(np.mean(moved))


@wp.struct
class TaaHistory:
    """One parity's history (taa_history_*, taa_depth_*): a frame reads one, writes the other."""

    color: wp.array(dtype=wp.vec3h)
    depth: wp.array(dtype=wp.float16)  # distance to the surface each pixel shows


@wp.struct
class TaaArgs:
    eyes: wp.array(dtype=EyeCamera)
    prev: wp.array(dtype=EyeCamera)  # last frame's (TemporalState.prev)
    map: MapParams
    temporal: wp.array(dtype=TemporalParams)
    width: int
    height: int
    depth: wp.array(dtype=float)  # the inverse pass's display_depth: each pixel's surface, NaN: not shown
    # half floats: a history and its depth read and written per pixel, and this frame's five-pixel
    # neighbourhood read, in half the bytes (the pass is compute bound on the H200 even so: run 3).
    # The display-sized arrays are flat views, indexed row * pitch + column: one 32-bit index and
    # one wide multiply an access, where a 2D index costs two wide multiplies and their carries
    pitch: int  # both eyes' columns
    current: wp.array(dtype=wp.vec3h)  # this frame, linear, display layout
    history: TaaHistory  # read
    next: TaaHistory  # written
    w_fovea: float
    w_periphery: float
    gamma: float
    depth_tol: float
    inv_motion_px: float
    display: DisplayTransform  # exposure and tone mapper of the RGBA8 image (the history stays linear)
    accumulated: int  # 1: the log-polar buffer was accumulated (accumulate.py): beyond the inset, no display history


@wp.func
def eye_column(xo: int, i: int, n: int):
    """Column i, clamped to [0, n), of the eye whose columns start at xo: the last max (never
    binding) lets the compiler see the sum is not negative, as clamp_index does."""
    return wp.max(xo + clamp_index(i, n), 0)


@wp.func
def ycocg4(c: wp.vec3):
    """(4 Y, 2 Co, 4 Cg): YCoCg with each channel scaled by a power of two, which costs five
    operations instead of eight and changes nothing of a per-channel clip of mean +- gamma sigma."""
    t = c[0] + c[2]
    g2 = 2.0 * c[1]
    return wp.vec3(t + g2, c[0] - c[2], g2 - t)


@wp.func
def from_ycocg4(s: wp.vec3):
    d = 0.25 * (s[0] - s[2])  # Y - Cg
    return wp.vec3(d + 0.5 * s[1], 0.25 * (s[0] + s[2]), d - 0.5 * s[1])


@wp.func
def surface_at(e: EyeCamera, q: wp.vec2, depth: float):
    """(World point, distance) the pixel at panel point q shows, given the distance its texel saw
    (the inverse pass's display_depth; 0: none, and the point is then a far point along its ray).
    The point is on the pixel's own ray at its texel's depth: a coarse periphery texel covers many
    pixels, and its one hit point would send all of them to the same place in the history."""
    d = eye_ray(e, q)
    if depth > 0.0:
        p = e.origin + depth * d  # d is a unit vector: depth is the distance
        return wp.vec4(p[0], p[1], p[2], depth)
    f = e.origin + 1.0e4 * d
    return wp.vec4(f[0], f[1], f[2], 0.0)


@wp.func
def history_corner(a: TaaArgs, y: int, x: int, w: float, hd: float, lo: float, hi: float):
    """One bilinear tap of the history (w x colour, w), or nothing where its depth hd is outside
    [lo, hi]: it shows another surface."""
    if w > 0.0 and hd >= lo and hd <= hi:  # NaN (outside the rendered field) is in no window
        h = wp.vec3(a.history.color[y * a.pitch + x])
        return wp.vec4(w * h[0], w * h[1], w * h[2], w)
    return wp.vec4(0.0)


@wp.func
def history_tap(a: TaaArgs, xo: int, px: float, py: float, hit: float, expected: float):
    """Bilinear history at (px, py) of the eye whose columns start at xo, from the taps that show
    the same surface (w = their weight): a tap across a depth edge would bleed the occluder into
    the revealed background."""
    tx = px - 0.5
    ty = py - 0.5
    fx0 = wp.floor(tx)
    fy0 = wp.floor(ty)
    fx = tx - fx0
    fy = ty - fy0
    x0 = int(fx0)
    y0 = int(fy0)
    xa = eye_column(xo, x0, a.width)
    xb = eye_column(xo, x0 + 1, a.width)
    ya = clamp_index(y0, a.height)
    yb = clamp_index(y0 + 1, a.height)
    # the depths that show this surface: within the tolerance of the expected distance, or for a
    # far point (no surface) the background's inf alone
    lo = wp.inf
    hi = wp.inf
    if hit > 0.0:
        tol = a.depth_tol * expected
        lo = expected - tol
        hi = expected + tol
    # the four depths read before any branch: their loads overlap
    ra = ya * a.pitch
    rb = yb * a.pitch
    d00 = float(a.history.depth[ra + xa])
    d01 = float(a.history.depth[ra + xb])
    d10 = float(a.history.depth[rb + xa])
    d11 = float(a.history.depth[rb + xb])
    acc = history_corner(a, ya, xa, (1.0 - fx) * (1.0 - fy), d00, lo, hi)
    acc += history_corner(a, ya, xb, fx * (1.0 - fy), d01, lo, hi)
    acc += history_corner(a, yb, xa, (1.0 - fx) * fy, d10, lo, hi)
    acc += history_corner(a, yb, xb, fx * fy, d11, lo, hi)
    return acc


@wp.func
def clip_to_neighbourhood(a: TaaArgs, xo: int, x: int, row: int, cur: wp.vec3, h: wp.vec3):
    """History h clipped to mean +- gamma sigma, in YCoCg, of this frame's pixel (cur) and its four
    edge neighbours: 12 half-float loads where the 3 x 3 box takes 24, 10 % of the pass on the H100.
    At Quest 3 size it flickers no more than the 3 x 3 box (BENCHMARKS.md, "TAA's settings at
    Quest 3 size"); at an eighth of that, where a pixel spans eight times the angle, it adds 2 to
    7 % at 10-20 deg."""
    s = ycocg4(cur)
    m1 = s
    m2 = wp.cw_mul(s, s)
    for k in range(4):
        dx = wp.where(k < 2, 2 * k - 1, 0)
        dy = wp.where(k < 2, 0, 2 * k - 5)
        v = wp.vec3(a.current[clamp_index(row + dy, a.height) * a.pitch + eye_column(xo, x + dx, a.width)])
        t = ycocg4(v)
        m1 += t
        m2 += wp.cw_mul(t, t)
    return clip_to_moments(a.gamma, m1, m2, 1.0 / 5.0, h)


@wp.func
def clip_to_moments(gamma: float, m1: wp.vec3, m2: wp.vec3, inv_n: float, h: wp.vec3):
    """History h clipped to mean +- gamma sigma of n colours whose ycocg4 sum to m1 and whose
    squares sum to m2, per ycocg4 channel."""
    mean = m1 * inv_n
    var = m2 * inv_n - wp.cw_mul(mean, mean)
    r = gamma * wp.vec3(wp.sqrt(wp.max(var[0], 0.0)), wp.sqrt(wp.max(var[1], 0.0)), wp.sqrt(wp.max(var[2], 0.0)))
    lo = mean - r
    hi = mean + r
    hy = ycocg4(h)
    return from_ycocg4(wp.vec3(wp.clamp(hy[0], lo[0], hi[0]), wp.clamp(hy[1], lo[1], hi[1]),
                               wp.clamp(hy[2], lo[2], hi[2])))


@wp.func
def write_outside(a: TaaArgs, row: int, c: int, out: wp.array2d(dtype=wp.uint32)):
    """A pixel outside the rendered field (the hidden area, beyond the lens): black as the inverse
    pass leaves it, with a history depth that matches nothing, so no neighbour takes it either."""
    i = row * a.pitch + c
    a.next.color[i] = wp.vec3h(wp.vec3(0.0))
    a.next.depth[i] = wp.float16(wp.nan)
    out[row, c] = OPAQUE


@wp.func
def reprojected_history(a: TaaArgs, history: int, eye: int, xo: int, x: int, row: int, ecc: float, hit: wp.vec4):
    """(Last frame's colour where the pixel's surface point hit[0:3] was, unclipped; this frame's
    weight w): w = 1 where there is none to take (no history, off the display, another surface, or
    the moving edge, where this frame alone is shown whatever the history holds)."""
    if history != 0:
        world = wp.vec3(hit[0], hit[1], hit[2])
        pe = a.prev[eye]
        pu = wp_project(world, pe.origin, pe.forward, pe.right, pe.up, pe.cx, pe.cy, 1.0 / pe.inv_fx, 1.0 / pe.inv_fy)
        # the history is stored per panel pixel: under a lens, the panel point that showed it
        pp = panel_point(wp.vec2(pu[0], pu[1]), pe, a.map)
        if pu[2] > 0.0 and pp[0] >= 0.0 and pp[0] < a.width and pp[1] >= 0.0 and pp[1] < a.height:
            moved = wp.length(wp.vec2(pp[0] - float(x) - 0.5, pp[1] - float(row) - 0.5))
            w_edge = a.w_periphery + (1.0 - a.w_periphery) * wp.min(moved * a.inv_motion_px, 1.0)
            w = a.w_fovea + (w_edge - a.w_fovea) * ecc
            if w < 1.0:  # else no history fetch
                tap = history_tap(a, xo, pp[0], pp[1], hit[3], wp.length(world - pe.origin))
                if tap[3] > 0.5:  # most of the footprint shows this surface
                    h = wp.vec3(tap[0], tap[1], tap[2]) / tap[3]
                    return wp.vec4(h[0], h[1], h[2], w)
    return wp.vec4(0.0, 0.0, 0.0, 1.0)


@wp.func
def write_pixel(a: TaaArgs, row: int, c: int, result: wp.vec3, hit: wp.vec4, out: wp.array2d(dtype=wp.uint32)):
    result = wp.vec3(wp.max(result[0], 0.0), wp.max(result[1], 0.0), wp.max(result[2], 0.0))
    i = row * a.pitch + c
    a.next.color[i] = wp.vec3h(result)
    a.next.depth[i] = wp.float16(wp.where(hit[3] > 0.0, hit[3], wp.inf))
    out[row, c] = encode_display(result, a.display)


@wp.kernel
def temporal_aa(a: TaaArgs, out: wp.array2d(dtype=wp.uint32)):
    row, c = wp.tid()
    # never negative, but the compiler cannot know that of a thread index or a launch argument:
    # said here, it drops the wrap of negative indices from the array accesses below
    row = wp.max(row, 0)
    c = wp.max(c, 0)
    ex = eye_of(c, a.width)
    eye = ex[0]
    xo = ex[1]
    e = a.eyes[eye]
    x = c - xo
    depth = a.depth[row * a.pitch + c]
    if depth != depth:  # NaN: outside the rendered field (the inverse pass's shown_at)
        write_outside(a, row, c, out)
        return
    q = display_source(float(x) + 0.5, float(row) + 0.5, e, a.map)
    cur = wp.vec3(a.current[row * a.pitch + c])
    ecc = edge_eccentricity(e, a.map, q)
    hit = surface_at(e, q, depth)
    tp = a.temporal[0]
    hw = wp.vec4(0.0, 0.0, 0.0, 1.0)
    if a.accumulated == 0 or in_inset(e, q):  # else the buffer's history serves
        hw = reprojected_history(a, tp.history, eye, xo, x, row, ecc, hit)
    result = cur
    if hw[3] < 1.0:
        h = clip_to_neighbourhood(a, xo, x, row, cur, wp.vec3(hw[0], hw[1], hw[2]))
        result = h + hw[3] * (cur - h)
    write_pixel(a, row, c, result, hit, out)


def taa_outputs() -> tuple[Resource, ...]:
    return (Resource("display", DISPLAY, wp.uint32, "RGBA8 sRGB, both eyes side by side"),
            Resource("taa_history_0", DISPLAY, wp.vec3h, "accumulated linear colour"),
            Resource("taa_history_1", DISPLAY, wp.vec3h),
            Resource("taa_depth_0", DISPLAY, wp.float16, "distance to the surface each history pixel shows"),
            Resource("taa_depth_1", DISPLAY, wp.float16))


def taa_history(buffers: dict, parity: int) -> TaaHistory:
    h = TaaHistory()
    h.color, h.depth = buffers[f"taa_history_{parity}"].flatten(), buffers[f"taa_depth_{parity}"].flatten()
    return h


def taa_args(ctx: Context, current: wp.array | None) -> list[TaaArgs]:
    """The launch structs of the two parities (read one history, write the other, in turn); the
    history depths start as inf (no surface matches them)."""
    p, b, s = ctx.plan, ctx.buffers, ctx.temporal.settings
    out = []
    for parity in (0, 1):
        a = TaaArgs()
        a.eyes, a.prev = ctx.eyes, ctx.temporal.prev
        a.map, a.temporal = map_params(p), ctx.temporal_params
        a.width, a.height = p.width, p.height
        a.pitch = 2 * p.width
        a.depth = b["display_depth"].flatten()
        if current is not None:
            a.current = current.flatten()
        a.history, a.next = taa_history(b, parity), taa_history(b, 1 - parity)
        a.w_fovea, a.w_periphery, a.gamma, a.depth_tol = (s.current_fovea, s.current_periphery, s.gamma,
                                                          s.depth_tolerance)
        a.inv_motion_px = 1.0 / s.motion_px if s.motion_px > 0.0 else 0.0
        a.display = ctx.display
        a.accumulated = int(p.accumulate)
        out.append(a)
    for k in (0, 1):
        b[f"taa_depth_{k}"].fill_(np.inf)
    return out


class TemporalAA(Pass):
    name = "taa"

    def enabled(self, plan) -> bool:
        return plan.taa

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "eyes_prev", "display_linear", "display_depth"), outputs=taa_outputs())

    def bind(self, ctx: Context) -> None:
        self.args = taa_args(ctx, ctx.buffers["display_linear"])

    def execute(self, ctx: Context) -> None:
        wp.launch(temporal_aa, dim=(ctx.plan.height, 2 * ctx.plan.width), device=ctx.device,
                  inputs=[self.args[ctx.frame.parity], ctx.buffers["display"]])

    def output(self, ctx: Context, name: str) -> wp.array | None:
        """After the frame, "display_linear" is the accumulated colour the display shows (the
        history this frame wrote), and "taa_depth" the distances written beside it."""
        written = 1 - ctx.frame.parity
        if name == "display_linear":
            return ctx.buffers[f"taa_history_{written}"]
        if name == "taa_depth":
            return ctx.buffers[f"taa_depth_{written}"]
        return None


@dataclass(frozen=True)
class TemporalFrame:
    """What the temporal state decided for one frame: its jitter (texels), whether it blends
    history, how much motion faded history and jitter (0..1), and which history it reads."""

    jitter: tuple[float, float] = (0.0, 0.0)
    history: bool = False
    fade: float = 0.0
    parity: int = 0
    reproject: bool = False  # the buffer's accumulation reprojects last frame (a saccade too)
    buffer_jitter: float = 1.0  # the log-polar grid's jitter amplitude and bound (TaaSettings.buffer_jitter*)
    buffer_jitter_px: float = 0.0

    def to_json(self) -> dict:
        return {"jitter": [float(self.jitter[0]), float(self.jitter[1])], "history": bool(self.history),
                "motion_fade": float(self.fade)}


class TemporalState:
    """TAA's state between frames: the jitter sequence's phase, whether the history is usable
    (not after a reset or a saccade), how far the image moved (the motion fade), last frame's
    gaze and eyes, and last frame's eyes on the device for the reprojection."""

    def __init__(self, settings: TaaSettings, device: str):
        self.settings = settings
        self.jitters = jitter_sequence(16)
        self.prev = wp.zeros(2, dtype=EyeCamera, device=device)  # last frame's, for TAA's reprojection
        self.last_gaze = None  # the previous frame's gaze (px, per eye): a jump is a saccade
        self.last_eyes = None  # and its eyes: how far the image moved
        self.reset()

    def reset(self) -> None:
        """The history starts afresh with the next frame, and with it the jitter sequence and the
        supersampling seeds, so a clip's frames do not depend on what was drawn before it."""
        self.history, self.sequence = False, 0

    def next_sequence(self) -> int:
        """This frame's phase in the jitter sequence (and seed of its samples), advancing it."""
        seq, self.sequence = self.sequence, self.sequence + 1
        return seq

    def begin(self, eyes, gaze_px, sequence: int, frame_index: int, width: int, height: int, taa: bool,
              eye_params: wp.array, accumulate: bool = False, denoise: bool = False) -> TemporalFrame:
        """This frame's jitter, history and fade, for a frame of one sample. With TAA it copies
        last frame's eyes on the device aside (queued before this frame's upload replaces them).
        accumulate (plan.accumulate) or denoise (plan.denoise): the log-polar buffer accumulates,
        so the jitter does not fade and the buffer's history survives a saccade (reproject)."""
        if not (taa or denoise):
            return TemporalFrame()
        s, jitter, fade = self.settings, (0.0, 0.0), 0.0
        if s.jitter and taa:
            jitter = tuple(self.jitters[sequence % len(self.jitters)])
        history = self.history and not is_saccade(eyes, gaze_px, self.last_gaze, s)
        if history and self.last_eyes is not None and s.motion_px > 0.0:
            fade = min(edge_motion_px(eyes, self.last_eyes, gaze_px, width, height) / s.motion_px, 1.0)
        wp.copy(self.prev, eye_params)
        if accumulate or denoise:  # no fade: the buffer's history averages the jitter
            return TemporalFrame(jitter, history, 0.0, frame_index % 2, self.history, s.buffer_jitter,
                                 s.buffer_jitter_px)
        return TemporalFrame(jitter, history, fade, frame_index % 2)

    def end(self, eyes, gaze_px, taa: bool | None) -> None:
        """After the frame: its gaze (and, for a frame of one sample, taa not None, its eyes and
        whether the next frame has a history)."""
        if taa is not None:
            self.last_eyes = eyes
            self.history = taa
        self.last_gaze = [tuple(g) for g in gaze_px]


def halton(index: int, base: int) -> float:
    f, r = 1.0, 0.0
    while index > 0:
        f /= base
        r += f * (index % base)
        index //= base
    return r


def jitter_sequence(n: int = 16) -> np.ndarray:
    """(n, 2) sub-texel offsets in [-0.5, 0.5): Halton (2, 3), a low-discrepancy sequence."""
    return np.array([(halton(i + 1, 2) - 0.5, halton(i + 1, 3) - 0.5) for i in range(n)])


def stratified_jitter(spp: int, seed: int = 0) -> np.ndarray:
    """(spp, 2) offsets in [-0.5, 0.5): one jittered sample per cell of a k x k grid (k^2 >= spp;
    the first spp cells in a shuffled order, so any spp stays spread over the pixel)."""
    k = int(np.ceil(np.sqrt(spp)))
    rng = np.random.default_rng(seed)
    cells = rng.permutation(k * k)[:spp]
    u = rng.random((spp, 2))
    return np.stack([(cells % k + u[:, 0]) / k, (cells // k + u[:, 1]) / k], axis=1) - 0.5


@wp.kernel
def accumulate(src: wp.array2d(dtype=wp.vec3), acc: wp.array2d(dtype=wp.vec3), first: int):
    i, j = wp.tid()
    if first != 0:
        acc[i, j] = src[i, j]
    else:
        acc[i, j] = acc[i, j] + src[i, j]


@wp.kernel
def resolve_mean(acc: wp.array2d(dtype=wp.vec3), scale: float, xf: DisplayTransform, linear: wp.array2d(dtype=wp.vec3),
                 out: wp.array2d(dtype=wp.uint32)):
    """The supersampled frame: the box-filtered mean of its jittered samples."""
    i, j = wp.tid()
    c = acc[i, j] * scale
    linear[i, j] = c
    out[i, j] = encode_display(c, xf)


class SupersampleResolve(Pass):
    """With spp > 1 the renderer runs the frame once per jittered sample; this pass sums them and,
    after the last, writes their mean (a box filter over each pixel) to the display."""

    name = "supersample"

    def enabled(self, plan) -> bool:
        return plan.spp > 1 and not plan.taa

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("display_linear",),
                          outputs=(Resource("display", DISPLAY, wp.uint32, "RGBA8 sRGB, both eyes side by side"),
                                   Resource("spp_sum", DISPLAY, wp.vec3, "running sum of the samples")))

    def execute(self, ctx: Context) -> None:
        b, dim, k = ctx.buffers, (ctx.plan.height, 2 * ctx.plan.width), ctx.frame.sample
        wp.launch(accumulate, dim=dim, device=ctx.device, inputs=[b["display_linear"], b["spp_sum"], int(k == 0)])
        if k == ctx.plan.spp - 1:
            wp.launch(resolve_mean, dim=dim, device=ctx.device,
                      inputs=[b["spp_sum"], 1.0 / ctx.plan.spp, ctx.display, b["display_linear"], b["display"]])
