"""InsetFill: the log-polar texels under the foveal inset take the inset's colour and material,
so the buffer is whole for the blur and for anyone who reads it."""

from __future__ import annotations

import warp as wp

from .graph import BUFFER, Context, Pass, Reflection, Resource
from .structs import MAT_SKIPPED, EyeCamera, MapParams, Target, TemporalParams, map_params, target_of
from .texels import copy_texel, inset_pixel_of, logpolar_texel_needed, mark_untraced, raygen_logpolar


@wp.struct
class FillArgs:
    eyes: wp.array(dtype=EyeCamera)
    map: MapParams
    temporal: wp.array(dtype=TemporalParams)
    cols: int
    fill_cols: int
    gbuffer_too: int  # also position, normal, albedo, depth (only when someone reads the buffer)
    inset: Target
    buf: Target


@wp.kernel
def fill_from_inset(a: FillArgs):
    """Each buffer texel under the inset (column < inset_c0) takes the colour and material of the
    inset pixel its display point falls in. With gbuffer_too, the G-buffer instead (most of the
    buffer's bytes, and the colour there may since have been blurred: it is left alone).
    Launched over (rows, 2 * fill_cols)."""
    row, k = wp.tid()
    eye = k / a.fill_cols
    col = k - eye * a.fill_cols
    e = a.eyes[eye]
    if col >= e.inset_c0:
        return
    c = eye * a.cols + col
    p = raygen_logpolar(col, row, e, a.map, a.temporal[0])
    if not logpolar_texel_needed(col, p, e, a.map):
        if a.gbuffer_too != 0:
            mark_untraced(a.buf.gb, row, c, MAT_SKIPPED)
        else:
            a.buf.gb.material[row, c] = MAT_SKIPPED
        return
    t = inset_pixel_of(e, eye, p, a.inset.gb.material.shape[0])
    if a.gbuffer_too != 0:
        copy_texel(a.inset.gb, t[0], t[1], a.buf.gb, row, c)
    else:
        a.buf.color[row, c] = a.inset.color[t[0], t[1]]
        a.buf.gb.material[row, c] = a.inset.gb.material[t[0], t[1]]


def fill_args(ctx: Context, gbuffer_too: bool) -> FillArgs:
    args = FillArgs()
    args.eyes, args.cols, args.fill_cols, args.gbuffer_too = ctx.eyes, ctx.plan.cols, ctx.plan.fill_cols, int(gbuffer_too)
    args.inset, args.buf = target_of(ctx.buffers, "inset_"), target_of(ctx.buffers)
    args.map, args.temporal = map_params(ctx.plan), ctx.temporal_params
    return args


def fill(ctx: Context, args: FillArgs) -> None:
    wp.launch(fill_from_inset, dim=(ctx.plan.rows, 2 * ctx.plan.fill_cols), device=ctx.device, inputs=[args])


class InsetFill(Pass):
    name = "fill"

    def enabled(self, plan) -> bool:
        return plan.inset_side > 0 and plan.fill_cols > 0

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("eyes", "inset_color", "inset_material", "color", "material"),
                          outputs=(Resource("color", BUFFER, wp.vec3), Resource("material", BUFFER, wp.int32)))

    def bind(self, ctx: Context) -> None:
        self.args = fill_args(ctx, gbuffer_too=False)
        # complete(): the G-buffer too, for a reader of the log-polar G-buffer after the frame
        self.complete_args = fill_args(ctx, gbuffer_too=True)

    def execute(self, ctx: Context) -> None:
        fill(ctx, self.args)

    def complete(self, ctx: Context) -> None:
        """Give the texels under the inset their G-buffer too (the frame fills only colour and
        material): before anyone reads the last frame's log-polar G-buffer."""
        fill(ctx, self.complete_args)
