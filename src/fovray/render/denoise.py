"""Denoise: an SVGF-like edge-aware a-trous filter (Schied et al. 2017) after the buffer's
temporal accumulation (accumulate.py), for noisy colour (the path tracer's 1-spp radiance; any
`color` will do).

The periphery is filtered in log-polar texel space, where its samples live: column u is the
radius, so a stride is in texels there, and rows wrap in theta. The inset is filtered in display
space (its pixels). Each of `iterations` passes is a 5 x 5 B3-spline kernel with taps 2^i texels
apart, whose weights stop at edges: depth (the distance of a tap from the centre's tangent
plane, against the centre's texel footprint times the tap's reach), normals (cos^sigma_n) and
luminance (against sigma_l standard deviations of the larger of the two texels' variances, from the accumulated
moments; spatial over 3 x 3 where the history is young, and in the inset, whose history is the
display TAA's). Albedo is demodulated: the filter sees illumination (colour / albedo, which the
accumulation already holds with the denoiser on), and the albedo multiplies it back after, so
texture is never blurred.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from ..errors import FovrayError
from .graph import BUFFER, INSET, Context, Pass, Reflection, Resource
from .reproject import wp_texel_size
from .settings import number
from .structs import MODE_LOGPOLAR, EyeCamera, MapParams, map_params
from .texels import clamp_index, eye_of

B3 = (1.0 / 16.0, 1.0 / 4.0, 3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0)
YOUNG = 4.0  # frames of history below which the variance is also estimated spatially
MEAN_FRAMES = 8.0  # samples an accumulated texel averages at most, about (2 - w) / w at the weights of accumulate.py


@dataclass(frozen=True)
class DenoiseSettings:
    iterations: int = 5
    sigma_l: float = 4.0  # luminance: standard deviations of the centre's noise a tap may differ by
    sigma_n: float = 128.0  # normals: the weight is cos^sigma_n
    sigma_z: float = 1.0  # depth: texel footprints a tap may lie off the centre's plane, per texel of reach

    def __post_init__(self):
        n = self.iterations
        if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 8):
            raise FovrayError(f"DenoiseSettings.iterations {self.iterations!r} is not usable: allowed an integer 1..8")
        for name, lo, hi in (("sigma_l", 1e-3, 1e6), ("sigma_n", 0.0, 1e4), ("sigma_z", 1e-3, 1e6)):
            number(getattr(self, name), f"DenoiseSettings.{name}", lo, hi)


@wp.struct
class AtrousArgs:
    eyes: wp.array(dtype=EyeCamera)
    map: MapParams
    mode: int  # MODE_LOGPOLAR: rows wrap, texel sizes from the map; else a Cartesian grid of pixels
    cols: int  # per eye
    rows: int
    stride: int
    src: wp.array2d(dtype=wp.vec4)  # illumination, variance of its luminance
    dst: wp.array2d(dtype=wp.vec4)
    position: wp.array2d(dtype=wp.vec3)
    normal: wp.array2d(dtype=wp.vec3)
    material: wp.array2d(dtype=wp.int32)
    sigma_l: float
    sigma_n: float
    sigma_z: float


@wp.func
def lum(c: wp.vec4):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


@wp.func
def b3(k: int):
    if k == 0:
        return 0.375
    if k == 1 or k == -1:
        return 0.25
    return 0.0625


@wp.func
def footprint(a: AtrousArgs, e: EyeCamera, col: int):
    """A texel's angular size (radians, small-angle): its larger spacing in pixels over the focal length."""
    size = float(1.0)
    if a.mode == MODE_LOGPOLAR:
        size = wp_texel_size(col, e, a.map)
    return size * e.inv_fx


@wp.kernel
def atrous_step(a: AtrousArgs):
    row, c = wp.tid()
    ex = eye_of(c, a.cols)
    eye = ex[0]
    col = c - ex[1]
    centre = a.src[row, c]
    if a.material[row, c] < 0:  # a miss or no ray: nothing to denoise
        a.dst[row, c] = centre
        return
    e = a.eyes[eye]
    p = a.position[row, c]
    n = a.normal[row, c]
    depth = wp.length(p - e.origin)
    reach = a.sigma_z * depth * footprint(a, e, col)
    lp = lum(centre)
    vp = wp.max(centre[3], 0.0)
    acc = wp.vec3(0.0)
    var = float(0.0)
    wsum = float(0.0)
    for k in range(25):
        dy = k / 5 - 2
        dx = k % 5 - 2
        x = col + dx * a.stride
        y = row + dy * a.stride
        if x < 0 or x >= a.cols:
            continue
        if a.mode == MODE_LOGPOLAR:
            y = ((y % a.rows) + a.rows) % a.rows  # theta wraps (a stride may pass the whole buffer)
        elif y < 0 or y >= a.rows:
            continue
        q = ex[1] + x
        if a.material[y, q] < 0:
            continue
        s = a.src[y, q]
        w = b3(dx) * b3(dy)
        if dx != 0 or dy != 0:
            dist = wp.abs(wp.dot(a.position[y, q] - p, n))
            taps = float(wp.max(wp.abs(dx), wp.abs(dy)) * a.stride)
            w = w * wp.exp(-dist / (reach * taps + 1.0e-6))
            w = w * wp.pow(wp.max(wp.dot(a.normal[y, q], n), 0.0), a.sigma_n)
            # the larger of the two variances: symmetric weights, so a bright outlier (a path's
            # firefly) spreads as much as it takes in and the filter keeps the image's energy
            sl = a.sigma_l * wp.sqrt(wp.max(vp, s[3])) + 1.0e-6
            w = w * wp.exp(-wp.abs(lum(s) - lp) / sl)
        acc += w * wp.vec3(s[0], s[1], s[2])
        var += w * w * s[3]
        wsum += w
    a.dst[row, c] = wp.vec4(acc[0] / wsum, acc[1] / wsum, acc[2] / wsum, var / (wsum * wsum))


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


@wp.kernel
def denoise_input(src: wp.array2d(dtype=wp.vec3), moments: wp.array2d(dtype=wp.vec3), has_moments: int,
                  albedo: wp.array2d(dtype=wp.vec3), material: wp.array2d(dtype=wp.int32), divide: int,
                  cols: int, wrap: int, out: wp.array2d(dtype=wp.vec4)):
    """(illumination, variance) for the first a-trous pass: the accumulated moments' variance, or
    where the history is young (or absent: the inset) the 3 x 3 texels' at least."""
    row, c = wp.tid()
    rows = src.shape[0]
    o = wp.where(c < cols, 0, cols)
    m = material[row, c]
    v = illumination(src[row, c], albedo[row, c], divide * wp.where(m >= 0, 1, 0))
    var = float(0.0)
    frames = float(0.0)
    if has_moments != 0:
        mo = moments[row, c]
        frames = mo[2]
        # the moments' variance is a sample's; the accumulated colour averages about `frames` of
        # them (fewer once the weight's floor binds: MEAN_FRAMES), so its own noise is that much less
        var = wp.max(mo[1] - mo[0] * mo[0], 0.0) / wp.clamp(frames, 1.0, MEAN_FRAMES)
    if m >= 0 and frames < YOUNG:
        var = wp.max(var, spatial_variance(src, material, albedo, divide, row, c, o, cols, rows, wrap))
    out[row, c] = wp.vec4(v[0], v[1], v[2], var)


@wp.kernel
def denoise_output(src: wp.array2d(dtype=wp.vec4), albedo: wp.array2d(dtype=wp.vec3),
                   material: wp.array2d(dtype=wp.int32), dst: wp.array2d(dtype=wp.vec3)):
    row, c = wp.tid()
    s = src[row, c]
    v = wp.vec3(s[0], s[1], s[2])
    if material[row, c] >= 0:
        v = wp.cw_mul(v, albedo[row, c])
    dst[row, c] = v


def atrous_args(ctx: Context, settings: DenoiseSettings, prefix: str, src: wp.array, dst: wp.array, stride: int,
                inset: bool) -> AtrousArgs:
    p, b = ctx.plan, ctx.buffers
    a = AtrousArgs()
    a.eyes, a.map = ctx.eyes, map_params(p)
    a.mode = 0 if inset else p.mode
    a.cols = max(1, p.inset_side) if inset else p.cols
    a.rows = max(1, p.inset_side) if inset else p.rows
    a.stride, a.src, a.dst = stride, src, dst
    a.position, a.normal, a.material = b[prefix + "position"], b[prefix + "normal"], b[prefix + "material"]
    a.sigma_l, a.sigma_n, a.sigma_z = settings.sigma_l, settings.sigma_n, settings.sigma_z
    return a


class Denoise(Pass):
    """The buffer (periphery, or the full frame) from the accumulation's history, then the inset."""

    name = "denoise"

    def enabled(self, plan) -> bool:
        return plan.denoise

    def reflect(self, plan) -> Reflection:
        outs = [Resource("color", BUFFER, wp.vec3), Resource("denoise_a", BUFFER, wp.vec4, "a-trous ping-pong"),
                Resource("denoise_b", BUFFER, wp.vec4)]
        inputs = ["eyes", "accum_color_0", "accum_moments_0", "position", "normal", "albedo", "material"]
        if plan.inset_side:
            outs += [Resource("inset_color", INSET, wp.vec3), Resource("inset_denoise_a", INSET, wp.vec4),
                     Resource("inset_denoise_b", INSET, wp.vec4)]
            inputs += ["inset_color", "inset_position", "inset_normal", "inset_albedo", "inset_material"]
        return Reflection(inputs=tuple(inputs), outputs=tuple(outs))

    def bind(self, ctx: Context) -> None:
        s = DenoiseSettings()
        b, p = ctx.buffers, ctx.plan
        self.steps = {}
        for layer, prefix, inset in (("buffer", "", False), ("inset", "inset_", True)):
            if inset and not p.inset_side:
                continue
            pp = (b[prefix + "denoise_a"], b[prefix + "denoise_b"])
            self.steps[layer] = [atrous_args(ctx, s, prefix, pp[i % 2], pp[(i + 1) % 2], 2 ** i, inset)
                                 for i in range(s.iterations)]
            self.steps[layer + "_out"] = pp[s.iterations % 2]

    def execute(self, ctx: Context) -> None:
        p, b, parity = ctx.plan, ctx.buffers, ctx.frame.parity
        dev = ctx.device
        dim = (p.rows, 2 * p.cols)
        # the accumulation's history holds illumination already (demodulated)
        wp.launch(denoise_input, dim=dim, device=dev,
                  inputs=[b[f"accum_color_{1 - parity}"], b[f"accum_moments_{1 - parity}"], 1, b["albedo"],
                          b["material"], 0, p.cols, int(p.mode == 1), b["denoise_a"]])
        self._filter("buffer", dim, b["albedo"], b["material"], b["color"], dev)
        if p.inset_side:
            side = p.inset_side
            idim = (side, 2 * side)
            wp.launch(denoise_input, dim=idim, device=dev,
                      inputs=[b["inset_color"], b["inset_color"], 0, b["inset_albedo"], b["inset_material"], 1,
                              side, 0, b["inset_denoise_a"]])
            self._filter("inset", idim, b["inset_albedo"], b["inset_material"], b["inset_color"], dev)

    def _filter(self, layer: str, dim, albedo, material, dst, dev) -> None:
        for a in self.steps[layer]:
            wp.launch(atrous_step, dim=dim, device=dev, inputs=[a])
        wp.launch(denoise_output, dim=dim, device=dev, inputs=[self.steps[layer + "_out"], albedo, material, dst])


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
