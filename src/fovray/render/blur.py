"""PeripheryBlur: a separable Gaussian in log-polar space whose sigma grows with u (eccentricity),
against the periphery's aliasing. Log-polar only."""

from __future__ import annotations

import warp as wp

from .graph import BUFFER, Context, Pass, Reflection, Resource
from .structs import MAT_SKIPPED, EyeParams
from .texels import eye_of


@wp.struct
class BlurArgs:
    eyes: wp.array(dtype=EyeParams)
    cols: int
    strength: float  # sigma in texels at the buffer's outer edge
    along_v: int  # 0: along u (clamped), 1: along v (wrapping in angle)
    material: wp.array2d(dtype=wp.int32)
    src: wp.array2d(dtype=wp.vec3)
    dst: wp.array2d(dtype=wp.vec3)


@wp.func
def blur_sigma(col: int, e: EyeParams, strength: float):
    s = (float(col) + 0.5) / e.bw
    return strength * wp.clamp((s - e.s_fovea) / wp.max(1.0 - e.s_fovea, 1.0e-6), 0.0, 1.0)


@wp.func
def blur_tap(a: BlurArgs, rr: int, ci: int, w: float, acc: wp.vec4):
    """acc (rgb, weight sum) plus texel (rr, ci) at weight w, unless it was not traced."""
    if a.material[rr, ci] == MAT_SKIPPED:
        return acc
    c = a.src[rr, ci]
    return acc + wp.vec4(w * c[0], w * c[1], w * c[2], w)


@wp.kernel
def blur_logpolar(a: BlurArgs):
    """One separable direction. Untraced texels carry no weight, so the display's edge does not
    bleed background. Taps come in pairs (k, -k) of one weight; the weights exp(-k^2 / 2 sigma^2)
    are q^(k^2) with q = exp(-1 / 2 sigma^2), built by multiplication (one exp a texel), and rows
    wrap by a subtraction (a modulo costs more than the tap)."""
    row, c = wp.tid()
    ex = eye_of(c, a.cols)
    eye = ex[0]
    col = c - ex[1]
    e = a.eyes[eye]
    sigma = blur_sigma(col, e, a.strength)
    if sigma < 0.25 or a.material[row, c] == MAT_SKIPPED:
        a.dst[row, c] = a.src[row, c]
        return
    radius = wp.min(int(wp.ceil(3.0 * sigma)), 12)
    rows = int(e.bh)
    q = wp.exp(-0.5 / (sigma * sigma))
    w = float(1.0)
    step = q  # w_k / w_(k-1) = q^(2k - 1)
    acc = blur_tap(a, row, c, 1.0, wp.vec4(0.0))
    base = ex[1]
    for k in range(1, radius + 1):
        w = w * step
        step = step * q * q
        if a.along_v != 0:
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


class PeripheryBlur(Pass):
    name = "blur"

    def enabled(self, plan) -> bool:
        return plan.logpolar and plan.blur > 0

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "color", "material"),
                          outputs=(Resource("color", BUFFER, wp.vec3),
                                   Resource("color_tmp", BUFFER, wp.vec3, "the blur's first direction")))

    def bind(self, ctx: Context) -> None:
        b, self.args = ctx.buffers, []
        for along_v, src, dst in ((0, "color", "color_tmp"), (1, "color_tmp", "color")):
            a = BlurArgs()
            a.eyes, a.cols, a.strength, a.along_v = ctx.eyes, ctx.plan.cols, float(ctx.plan.blur), along_v
            a.material, a.src, a.dst = b["material"], b[src], b[dst]
            self.args.append(a)

    def execute(self, ctx: Context) -> None:
        for a in self.args:
            wp.launch(blur_logpolar, dim=(ctx.plan.rows, 2 * ctx.plan.cols), device=ctx.device, inputs=[a])
