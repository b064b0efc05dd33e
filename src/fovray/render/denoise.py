"""Denoise: an SVGF-like edge-aware a-trous filter (Schied et al. 2017) after the buffer's
temporal accumulation (accumulate.py), for noisy colour (the path tracer's 1-spp radiance; any
`color` will do).

The periphery is filtered in log-polar texel space, where its samples live: column u is the
radius, so a stride is in texels there, and rows wrap in theta. The inset is filtered in display
space (its pixels). Each of `iterations` passes (the foveated buffer's: `buffer_iterations`,
where set) is a 5 x 5 B3-spline kernel with taps 2^i texels apart, whose weights stop at edges:
depth (the distance of a tap from the centre's tangent plane, against the centre's texel
footprint times the tap's reach), normals (cos^sigma_n) and luminance (against sigma_l standard
deviations of the larger of the two texels' variances, from the accumulated moments; spatial
over 3 x 3 where the history is young, and in the inset, whose history is the display TAA's).
Albedo is demodulated: the filter sees illumination (colour / albedo, which the accumulation
already holds with the denoiser on), and the albedo multiplies it back after, so texture is
never blurred.

Cost (docs/path_tracing.md, "Denoiser cost"): a tap reads float planes, each one coalesced line
a warp (illumination and variance; a guide of position and normal that denoise_input writes once
a frame), weighs itself with one exponential and no branch, and the last pass remodulates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from ..display.transform import wp_luminance
from ..errors import FovrayError
from .graph import BUFFER, INSET, Context, Pass, Reflection, Resource
from .reproject import wp_texel_size
from .settings import number
from .structs import MODE_LOGPOLAR, EyeCamera, MapParams, map_params
from .texels import clamp_index, eye_of

B3 = (1.0 / 16.0, 1.0 / 4.0, 3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0)
YOUNG = 4.0  # frames of history below which the variance is also estimated spatially
MEAN_FRAMES = 8.0  # samples an accumulated texel averages at most, about (2 - w) / w at the weights of accumulate.py


def check_passes(v, label: str) -> None:
    """An a-trous pass count, 1..8, or the one line naming `label`'s value."""
    if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 8):
        raise FovrayError(f"{label} {v!r} is not usable: allowed an integer 1..8")


@dataclass(frozen=True)
class DenoiseSettings:
    iterations: int = 5  # the full-resolution frame's and the inset's a-trous passes
    # the foveated log-polar buffer's passes (None: `iterations`). Its texels outgrow display pixels
    # away from the inset, so a stride of 2^i texels reaches further on the display than the full
    # frame's: fewer passes may reach as far (docs/path_tracing.md, "Fewer a-trous passes in the buffer")
    buffer_iterations: int | None = None
    sigma_l: float = 4.0  # luminance: standard deviations of the centre's noise a tap may differ by
    sigma_n: float = 128.0  # normals: the weight is cos^sigma_n
    sigma_z: float = 1.0  # depth: texel footprints a tap may lie off the centre's plane, per texel of reach

    def __post_init__(self):
        check_passes(self.iterations, "DenoiseSettings.iterations")
        if self.buffer_iterations is not None:
            check_passes(self.buffer_iterations, "DenoiseSettings.buffer_iterations")
        for name, lo, hi in (("sigma_l", 1e-3, 1e6), ("sigma_n", 0.0, 1e4), ("sigma_z", 1e-3, 1e6)):
            number(getattr(self, name), f"DenoiseSettings.{name}", lo, hi)

    def passes(self, logpolar: bool) -> int:
        """A layer's a-trous passes: the log-polar buffer's (logpolar), else the full frame's or the inset's."""
        if logpolar and self.buffer_iterations is not None:
            return self.buffer_iterations
        return self.iterations


# The filter's guide, written once a frame: a texel's hit position and unit normal in 6 float
# planes, with MISS in the normal's x where no surface was hit (the G-buffer's material, folded in).
GUIDE_PLANES = 6
MISS = 4.0  # no unit normal's component reaches it
vec6 = wp.types.vector(length=GUIDE_PLANES, dtype=wp.float32)


@wp.struct
class AtrousArgs:
    eyes: wp.array(dtype=EyeCamera)
    map: MapParams
    mode: int  # MODE_LOGPOLAR: rows wrap, texel sizes from the map; else a Cartesian grid of pixels
    cols: int  # per eye
    rows: int
    stride: int
    row_shift: wp.vec4i  # log-polar: the rows -2, -1, 1, 2 strides on, modulo rows (row_shifts)
    # planes, not vec4s: each of a tap's loads is one coalesced line a warp, where a vec4's four
    # float loads at a 16-byte stride take four (the L1 wavefronts that bounded the filter)
    src: wp.array3d(dtype=float)  # (4, rows, 2 cols): illumination r, g, b, variance of its luminance
    dst: wp.array3d(dtype=float)
    guide: wp.array3d(dtype=float)  # (6, rows, 2 cols): position x, y, z, normal x (or MISS), y, z
    final: int  # 1: the last pass, which writes illumination * albedo to `color` instead of dst
    albedo: wp.array2d(dtype=wp.vec3)
    color: wp.array2d(dtype=wp.vec3)
    sigma_l: float
    sigma_n: float
    sigma_z: float


@wp.func
def lum(c: wp.vec4):
    return wp_luminance(wp.vec3(c[0], c[1], c[2]))


@wp.func
def b3(k: int):
    if k == 0:
        return 0.375
    if k == 1 or k == -1:
        return 0.25
    return 0.0625


@wp.func
def write_guide(position: wp.array2d(dtype=wp.vec3), normal: wp.array2d(dtype=wp.vec3), hit: int, row: int,
                c: int, guide: wp.array3d(dtype=float)):
    p = position[row, c]
    n = normal[row, c]
    guide[0, row, c] = p[0]
    guide[1, row, c] = p[1]
    guide[2, row, c] = p[2]
    guide[3, row, c] = wp.where(hit != 0, n[0], MISS)
    guide[4, row, c] = n[1]
    guide[5, row, c] = n[2]


@wp.func
def plane4(a: wp.array3d(dtype=float), row: int, c: int):
    return wp.vec4(a[0, row, c], a[1, row, c], a[2, row, c], a[3, row, c])


@wp.func
def plane3(a: wp.array3d(dtype=float), k: int, row: int, c: int):
    return wp.vec3(a[k, row, c], a[k + 1, row, c], a[k + 2, row, c])


@wp.func
def footprint(a: AtrousArgs, e: EyeCamera, col: int):
    """A texel's angular size (radians, small-angle): its larger spacing in pixels over the focal length."""
    size = float(1.0)
    if a.mode == MODE_LOGPOLAR:
        size = wp_texel_size(col, e, a.map)
    return size * e.inv_fx


@wp.func
def finish(a: AtrousArgs, row: int, c: int, hit: int, v: wp.vec4):
    if a.final != 0:
        rgb = wp.vec3(v[0], v[1], v[2])
        if hit != 0:
            rgb = wp.cw_mul(rgb, a.albedo[row, c])
        a.color[row, c] = rgb
    else:
        a.dst[0, row, c] = v[0]
        a.dst[1, row, c] = v[1]
        a.dst[2, row, c] = v[2]
        a.dst[3, row, c] = v[3]


@wp.func
def tap_row(a: AtrousArgs, row: int, dy: int):
    """(the row of taps dy strides from `row`, 1 if it is in the buffer): theta wraps in log-polar,
    by the host's shifts (an integer modulo a row costs more than a tap); a Cartesian grid's rows
    stop, clamped for a load that weighs nothing."""
    if dy == 0:
        return wp.vec2i(row, 1)
    if a.mode == MODE_LOGPOLAR:
        y = row + a.row_shift[wp.where(dy < 0, dy + 2, dy + 1)]
        return wp.vec2i(wp.max(wp.where(y >= a.rows, y - a.rows, y), 0), 1)
    y = row + dy * a.stride
    return wp.vec2i(clamp_index(y, a.rows), wp.where(y >= 0 and y < a.rows, 1, 0))


def row_shifts(stride: int, rows: int) -> wp.vec4i:
    """AtrousArgs.row_shift: -2, -1, 1 and 2 strides, each modulo rows (a stride may pass the whole
    buffer), so that a row plus one is below 2 rows."""
    return wp.vec4i(*((d * stride) % rows for d in (-2, -1, 1, 2)))


@wp.kernel
def atrous_step(a: AtrousArgs):
    row, c = wp.tid()
    ex = eye_of(c, a.cols)
    col = c - ex[1]
    centre = plane4(a.src, row, c)
    if a.guide[3, row, c] > 2.0:  # MISS: nothing to denoise
        finish(a, row, c, 0, centre)
        return
    e = a.eyes[ex[0]]
    p = plane3(a.guide, 0, row, c)
    n = plane3(a.guide, 3, row, c)
    reach = a.sigma_z * wp.length(p - e.origin) * footprint(a, e, col) * float(a.stride)
    # 1 / (reach x the tap's distance in texels): the ring of taps 1 stride out, and 2 strides out
    inv_reach = wp.vec2(1.0 / (reach + 1.0e-6), 1.0 / (2.0 * reach + 1.0e-6))
    lp = lum(centre)
    vp = wp.max(centre[3], 0.0)
    wc = b3(0) * b3(0)
    acc = wc * wp.vec3(centre[0], centre[1], centre[2])
    var = wc * wc * centre[3]
    wsum = wc
    zero_pow = wp.where(a.sigma_n > 0.0, -1.0e30, 0.0)  # the log of 0^sigma_n: a tap facing away
    sigma_n2 = a.sigma_n * 0.6931471805599453  # cos^sigma_n = exp(sigma_n ln 2 log2 cos): no ln 2 a tap
    plane = wp.dot(p, n)  # the centre's tangent plane: a tap's distance from it is one dot product
    # unrolled, and without branches: the B3 weights and each tap's ring are constants, every load
    # is in the buffer (clamped) and a tap outside it or on a miss weighs 0, so the compiler can
    # issue the 24 taps' loads ahead of their arithmetic
    for j in range(5):
        dy = j - 2
        ty = tap_row(a, row, dy)
        y = ty[0]
        for i in range(5):
            dx = i - 2
            if dx != 0 or dy != 0:
                x = col + dx * a.stride
                # the max: the compiler then knows q is not negative and drops the wrap of Warp's index
                q = wp.max(ex[1] + clamp_index(x, a.cols), 0)
                s = plane4(a.src, y, q)
                pq = plane3(a.guide, 0, y, q)
                nq = plane3(a.guide, 3, y, q)
                dist = wp.abs(wp.dot(pq, n) - plane) * inv_reach[wp.max(wp.abs(dx), wp.abs(dy)) - 1]
                # the larger of the two variances: symmetric weights, so a bright outlier (a path's
                # firefly) spreads as much as it takes in and the filter keeps the image's energy
                sl = a.sigma_l * wp.sqrt(wp.max(vp, s[3])) + 1.0e-6
                # depth x normal x luminance weights as one exponential: cos^sigma_n = exp(sigma_n log cos)
                dn = wp.dot(nq, n)
                ln = wp.where(dn > 0.0, sigma_n2 * wp.log2(wp.max(dn, 1.0e-30)), zero_pow)
                w = b3(dx) * b3(dy) * wp.exp(ln - dist - wp.abs(lum(s) - lp) / sl)
                ok = ty[1] != 0 and x >= 0 and x < a.cols and nq[0] < 2.0
                w = wp.where(ok, w, 0.0)
                acc += w * wp.vec3(s[0], s[1], s[2])
                var += w * w * s[3]
                wsum += w
    finish(a, row, c, 1, wp.vec4(acc[0] / wsum, acc[1] / wsum, acc[2] / wsum, var / (wsum * wsum)))


@wp.func
def spatial_variance(src: wp.array2d(dtype=wp.vec3), material: wp.array2d(dtype=wp.int32),
                     albedo: wp.array2d(dtype=wp.vec3), divide: int, row: int, c: int, o: int, cols: int,
                     rows: int, wrap: int):
    """Luminance variance over the 3 x 3 texels of one eye (hits only)."""
    m1 = float(0.0)
    m2 = float(0.0)
    n = float(0.0)
    col = c - o
    for k in range(9):
        x = o + clamp_index(col + k % 3 - 1, cols)
        y = row + k / 3 - 1
        if wrap != 0:
            y = (y + rows) % rows
        else:
            y = clamp_index(y, rows)
        if material[y, x] >= 0:
            v = illumination(src[y, x], albedo[y, x], divide)
            lv = 0.2126 * v[0] + 0.7152 * v[1] + 0.0722 * v[2]
            m1 += lv
            m2 += lv * lv
            n += 1.0
    if n < 1.0:
        return float(0.0)
    return wp.max(m2 / n - (m1 / n) * (m1 / n), 0.0)


@wp.func
def illumination(c: wp.vec3, al: wp.vec3, divide: int):
    if divide == 0:
        return c
    return wp.vec3(c[0] / wp.max(al[0], 1.0e-3), c[1] / wp.max(al[1], 1.0e-3), c[2] / wp.max(al[2], 1.0e-3))


@wp.struct
class DenoiseInput:
    src: wp.array2d(dtype=wp.vec3)  # accumulated illumination (the buffer), or colour (the inset)
    moments: wp.array2d(dtype=wp.vec3)
    has_moments: int
    albedo: wp.array2d(dtype=wp.vec3)
    material: wp.array2d(dtype=wp.int32)
    position: wp.array2d(dtype=wp.vec3)
    normal: wp.array2d(dtype=wp.vec3)
    divide: int  # 1: src is colour, divided by the albedo here
    cols: int
    wrap: int
    out: wp.array3d(dtype=float)  # the first a-trous pass's src planes
    guide: wp.array3d(dtype=float)  # written once a frame, read by every pass


@wp.kernel
def denoise_input(d: DenoiseInput):
    """(illumination, variance) for the first a-trous pass: the accumulated moments' variance, or
    where the history is young (or absent: the inset) the 3 x 3 texels' at least; and the guide."""
    row, c = wp.tid()
    rows = d.src.shape[0]
    o = wp.where(c < d.cols, 0, d.cols)
    m = d.material[row, c]
    v = illumination(d.src[row, c], d.albedo[row, c], d.divide * wp.where(m >= 0, 1, 0))
    var = float(0.0)
    frames = float(0.0)
    if d.has_moments != 0:
        mo = d.moments[row, c]
        frames = mo[2]
        # the moments' variance is a sample's; the accumulated colour averages about `frames` of
        # them (fewer once the weight's floor binds: MEAN_FRAMES), so its own noise is that much less
        var = wp.max(mo[1] - mo[0] * mo[0], 0.0) / wp.clamp(frames, 1.0, MEAN_FRAMES)
    if m >= 0 and frames < YOUNG:
        var = wp.max(var, spatial_variance(d.src, d.material, d.albedo, d.divide, row, c, o, d.cols, rows, d.wrap))
    d.out[0, row, c] = v[0]
    d.out[1, row, c] = v[1]
    d.out[2, row, c] = v[2]
    d.out[3, row, c] = var
    write_guide(d.position, d.normal, wp.where(m >= 0, 1, 0), row, c, d.guide)


def planes(a: wp.array) -> wp.array:
    """The (n, rows, cols) float planes in the bytes of a (rows, cols) buffer of the graph's of
    n-float vectors (vec4: illumination, vec6: the guide)."""
    n = a.dtype._length_
    return wp.array(ptr=a.ptr, dtype=wp.float32, shape=(n, *a.shape), device=a.device, copy=False)


def atrous_args(ctx: Context, settings: DenoiseSettings, prefix: str, src: wp.array, dst: wp.array, stride: int,
                inset: bool, final: bool) -> AtrousArgs:
    p, b = ctx.plan, ctx.buffers
    a = AtrousArgs()
    a.eyes, a.map = ctx.eyes, map_params(p)
    a.mode = 0 if inset else p.mode
    a.cols = max(1, p.inset_side) if inset else p.cols
    a.rows = max(1, p.inset_side) if inset else p.rows
    a.stride, a.src, a.dst, a.guide = stride, src, dst, planes(b[prefix + "denoise_guide"])
    a.row_shift = row_shifts(stride, a.rows)
    a.final, a.albedo, a.color = int(final), b[prefix + "albedo"], b[prefix + "color"]
    a.sigma_l, a.sigma_n, a.sigma_z = settings.sigma_l, settings.sigma_n, settings.sigma_z
    return a


def input_args(ctx: Context, prefix: str, inset: bool, parity: int) -> DenoiseInput:
    """denoise_input's arguments on the frames that read history `parity` (accumulate.py's)."""
    p, b = ctx.plan, ctx.buffers
    d = DenoiseInput()
    if inset:  # no history of its own (the display's TAA has it): the colour, demodulated here
        d.src, d.moments, d.has_moments, d.divide = b["inset_color"], b["inset_color"], 0, 1
        d.cols, d.wrap = max(1, p.inset_side), 0
    else:  # the accumulation's history holds illumination already (demodulated)
        d.src, d.moments = b[f"accum_color_{1 - parity}"], b[f"accum_moments_{1 - parity}"]
        d.has_moments, d.divide, d.cols, d.wrap = 1, 0, p.cols, int(p.mode == MODE_LOGPOLAR)
    d.albedo, d.material = b[prefix + "albedo"], b[prefix + "material"]
    d.position, d.normal = b[prefix + "position"], b[prefix + "normal"]
    d.out, d.guide = planes(b[prefix + "denoise_a"]), planes(b[prefix + "denoise_guide"])
    return d


class Denoise(Pass):
    """The buffer (periphery, or the full frame) from the accumulation's history, then the inset:
    for each, one launch that writes the illumination and the guide, then the a-trous passes, the
    last of which remodulates the albedo into the colour."""

    name = "denoise"

    def enabled(self, plan) -> bool:
        return plan.denoise

    def reflect(self, plan) -> Reflection:
        planar = "float planes in the bytes of a vector buffer (denoise.planes)"
        outs = [Resource("color", BUFFER, wp.vec3),
                Resource("denoise_a", BUFFER, wp.vec4, f"a-trous ping-pong: illumination, variance; {planar}"),
                Resource("denoise_b", BUFFER, wp.vec4),
                Resource("denoise_guide", BUFFER, vec6, f"a-trous guide: position, normal (MISS); {planar}")]
        inputs = ["eyes", "accum_color_0", "accum_moments_0", "position", "normal", "albedo", "material"]
        if plan.inset_side:
            outs += [Resource("inset_color", INSET, wp.vec3), Resource("inset_denoise_a", INSET, wp.vec4),
                     Resource("inset_denoise_b", INSET, wp.vec4), Resource("inset_denoise_guide", INSET, vec6)]
            inputs += ["inset_color", "inset_position", "inset_normal", "inset_albedo", "inset_material"]
        return Reflection(inputs=tuple(inputs), outputs=tuple(outs))

    def bind(self, ctx: Context) -> None:
        s = ctx.denoise or DenoiseSettings()
        b, p = ctx.buffers, ctx.plan
        self.steps, self.inputs = {}, {}
        for layer, prefix, inset in (("buffer", "", False), ("inset", "inset_", True)):
            if inset and not p.inset_side:
                continue
            pp = (planes(b[prefix + "denoise_a"]), planes(b[prefix + "denoise_b"]))
            n = s.passes(not inset and p.logpolar)  # each layer's last pass remodulates
            self.steps[layer] = [atrous_args(ctx, s, prefix, pp[i % 2], pp[(i + 1) % 2], 2 ** i, inset, i == n - 1)
                                 for i in range(n)]
            self.inputs[layer] = [input_args(ctx, prefix, inset, parity) for parity in (0, 1)]

    def execute(self, ctx: Context) -> None:
        p, dev = ctx.plan, ctx.device
        layers = [("buffer", (p.rows, 2 * p.cols))]
        if p.inset_side:
            layers.append(("inset", (p.inset_side, 2 * p.inset_side)))
        for layer, dim in layers:
            wp.launch(denoise_input, dim=dim, device=dev, inputs=[self.inputs[layer][ctx.frame.parity]])
            for a in self.steps[layer]:
                wp.launch(atrous_step, dim=dim, device=dev, inputs=[a])


# ---------------------------------------------------------------------------------------------
# numpy twin of one a-trous pass (tests)
# ---------------------------------------------------------------------------------------------


def atrous_np(src, position, normal, material, origin, footprint, stride: int, wrap: bool,
              settings: DenoiseSettings = DenoiseSettings()) -> np.ndarray:
    """One atrous_step of one eye: src (rows, cols, 4) illumination + variance, position/normal
    (rows, cols, 3), material (rows, cols), the eye's origin, footprint (cols,) radians per texel
    (the texel's size over the focal length). Returns (rows, cols, 4)."""
    src = np.asarray(src, np.float64)
    rows, cols = material.shape
    lumw = np.array([0.2126, 0.7152, 0.0722])
    lp = src[..., :3] @ lumw
    hit = material >= 0
    depth = np.linalg.norm(position - np.asarray(origin), axis=-1)
    reach = settings.sigma_z * depth * np.asarray(footprint)[None, :]
    vp = np.maximum(src[..., 3], 0.0)
    acc = np.zeros((rows, cols, 3))
    var = np.zeros((rows, cols))
    wsum = np.zeros((rows, cols))
    yy, xx = np.mgrid[0:rows, 0:cols]
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            x = xx + dx * stride
            y = yy + dy * stride
            ok = (x >= 0) & (x < cols)
            if wrap:
                y = y % rows
            else:
                ok &= (y >= 0) & (y < rows)
            xc, yc = np.clip(x, 0, cols - 1), np.clip(y, 0, rows - 1)
            ok &= material[yc, xc] >= 0
            w = B3[dx + 2] * B3[dy + 2] * np.ones((rows, cols))
            if dx or dy:
                with np.errstate(invalid="ignore", over="ignore"):
                    dist = np.abs(np.sum((position[yc, xc] - position) * normal, axis=-1))
                    w = w * np.exp(-dist / (reach * max(abs(dx), abs(dy)) * stride + 1e-6))
                    w = w * np.maximum(np.sum(normal[yc, xc] * normal, axis=-1), 0.0) ** settings.sigma_n
                    sl = settings.sigma_l * np.sqrt(np.maximum(vp, src[yc, xc, 3])) + 1e-6
                    w = w * np.exp(-np.abs(lp[yc, xc] - lp) / sl)
            w = np.where(ok, np.nan_to_num(w), 0.0)
            acc += w[..., None] * src[yc, xc, :3]
            var += w * w * src[yc, xc, 3]
            wsum += w
    out = np.concatenate([acc / np.maximum(wsum, 1e-30)[..., None], (var / np.maximum(wsum, 1e-30) ** 2)[..., None]],
                         axis=-1)
    return np.where(hit[..., None], out, src)
