"""PeripheryBlur: a separable Gaussian in log-polar space whose sigma grows with u (eccentricity),
against the periphery's aliasing. Log-polar only."""

from __future__ import annotations

import warp as wp

from .graph import BUFFER, Context, Pass, Reflection, Resource
from .structs import MAT_SKIPPED, EyeCamera, MapParams, map_params
from .texels import eye_of


@wp.struct
class BlurArgs:
    eyes: wp.array(dtype=EyeCamera)
    map: MapParams
    cols: int
    strength: float  # sigma in texels at the buffer's outer edge
    material: wp.array2d(dtype=wp.int32)
    src: wp.array2d(dtype=wp.vec3)
    dst: wp.array2d(dtype=wp.vec3)


@wp.func
def blur_sigma(col: int, e: EyeCamera, m: MapParams, strength: float):
    s = (float(col) + 0.5) / m.bw
    return strength * wp.clamp((s - e.s_fovea) / wp.max(1.0 - e.s_fovea, 1.0e-6), 0.0, 1.0)


@wp.func
def blur_tap(a: BlurArgs, rr: int, ci: int, w: float, acc: wp.vec4):
    """acc (rgb, weight sum) plus texel (rr, ci) at weight w, unless it was not traced."""
    if a.material[rr, ci] == MAT_SKIPPED:
        return acc
    c = a.src[rr, ci]
    return acc + wp.vec4(w * c[0], w * c[1], w * c[2], w)


@wp.func
def blur_texel(a: BlurArgs, row: int, c: int, along_v: int):
    """One separable direction at texel (row, c). Untraced texels carry no weight, so the display's
    edge does not bleed background. Taps come in pairs (k, -k) of one weight; the weights
    exp(-k^2 / 2 sigma^2) are q^(k^2) with q = exp(-1 / 2 sigma^2), built by multiplication (one
    exp a texel), and rows wrap by a subtraction (a modulo costs more than the tap)."""
    ex = eye_of(c, a.cols)
    eye = ex[0]
    col = c - ex[1]
    e = a.eyes[eye]
    sigma = blur_sigma(col, e, a.map, a.strength)
    if sigma < 0.25 or a.material[row, c] == MAT_SKIPPED:
        a.dst[row, c] = a.src[row, c]
        return
    radius = wp.min(int(wp.ceil(3.0 * sigma)), 12)
    rows = int(a.map.bh)
    q = wp.exp(-0.5 / (sigma * sigma))
    w = float(1.0)
    step = q  # w_k / w_(k-1) = q^(2k - 1)
    acc = blur_tap(a, row, c, 1.0, wp.vec4(0.0))
    base = ex[1]
    for k in range(1, radius + 1):
        w = w * step
        step = step * q * q
        if along_v != 0:
            up = row + k
            down = row - k
            if k >= rows:  # a buffer of fewer rows than the radius: wrap more than once
                up = up % rows
                down = (down % rows + rows) % rows
            else:
                if up >= rows:
                    up = up - rows
                if down < 0:
                    down = down + rows
            acc = blur_tap(a, down, c, w, blur_tap(a, up, c, w, acc))
        else:
            acc = blur_tap(a, row, base + wp.max(col - k, 0), w, blur_tap(a, row, base + wp.min(col + k, a.cols - 1), w, acc))
    a.dst[row, c] = wp.vec3(acc[0], acc[1], acc[2]) / acc[3]


# one kernel a direction, the direction a constant in each: with the direction a runtime flag, the
# loop held both directions' index arithmetic live at once (56 registers against 38, ptx_count.py)
@wp.kernel
def blur_along_u(a: BlurArgs):
    row, c = wp.tid()
    blur_texel(a, row, c, 0)


@wp.kernel
def blur_along_v(a: BlurArgs):
    row, c = wp.tid()
    blur_texel(a, row, c, 1)


class PeripheryBlur(Pass):
    name = "blur"

    def enabled(self, plan) -> bool:
        # an accumulated buffer (accumulate.py) holds each texel's mean over its jittered samples,
        # a box filter already: blurring it again costs detail (pan, CPU 128 px, static error beyond
        # 10 deg 8.78 against 9.80 on the grey room) and flickers no less (living room 0.33 / 0.20
        # at 20-40 / 40+ deg against 0.34 / 0.23). The denoiser's buffer is accumulated and then
        # low-passed by the a-trous filter: a blur after it only loses detail (path, CPU 96 px,
        # ratio 0.25, JOD against 256 spp: grey room 8.31 -> 8.45, docs/path_measurement.md)
        return plan.logpolar and plan.blur > 0 and not (plan.accumulate or plan.denoise)

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "color", "material"),
                          outputs=(Resource("color", BUFFER, wp.vec3),
                                   Resource("color_tmp", BUFFER, wp.vec3, "the blur's first direction")))

    def bind(self, ctx: Context) -> None:
        b, self.args = ctx.buffers, []
        # along u (clamped), then along v (wrapping in angle)
        for kernel, src, dst in ((blur_along_u, "color", "color_tmp"), (blur_along_v, "color_tmp", "color")):
            a = BlurArgs()
            a.eyes, a.map, a.cols, a.strength = ctx.eyes, map_params(ctx.plan), ctx.plan.cols, float(ctx.plan.blur)
            a.material, a.src, a.dst = b["material"], b[src], b[dst]
            self.args.append((kernel, a))

    def execute(self, ctx: Context) -> None:
        for kernel, a in self.args:
            wp.launch(kernel, dim=(ctx.plan.rows, 2 * ctx.plan.cols), device=ctx.device, inputs=[a])
