"""On-demand reads of the last frame, outside its hot path: display-layout AOVs (ResampleAovPass)
and the rays the frame actually traced, counted from what it wrote."""

from __future__ import annotations

import numpy as np
import warp as wp

from ..foveation import wp_display_to_annulus
from .graph import Context
from .inverse import ResolveArgs, display_source, resolve_args, resolve_kernel
from .structs import (GBUFFER_FIELDS, MAT_MISS, MAT_SKIPPED, MODE_LOGPOLAR, EyeCamera, GBuffer, MapParams, Target,
                      TemporalParams, gbuffer_of, target_of)
from .texels import (buffer_jitter, clamp_index, copy_texel, eye_of, in_inset, inset_pixel_of, jitter_at,
                     jittered_texel_at)


@wp.func
def nearest_texel(mode: int, e: EyeCamera, m: MapParams, tp: TemporalParams, x: float, y: float, cols: int, rows: int):
    """(column, row) of the texel whose jittered sample lies nearest to display point (x, y)."""
    t = wp.vec2(x, y)
    if mode == MODE_LOGPOLAR:
        t = wp_display_to_annulus(x, y, m.bw, m.bh, e.L, e.log_r0, m.alpha, e.gaze)
    jit = wp.vec2(0.0)
    if mode == MODE_LOGPOLAR and tp.jitter_fade == 0.0:  # the accumulation's jitter, narrower by column
        jit = buffer_jitter(e, m, tp, clamp_index(int(wp.floor(t[0])), cols))
    else:
        jit = jitter_at(e, m, tp, wp.vec2(x, y))
    return jittered_texel_at(mode, t, jit, cols, rows)


@wp.func
def source_texel(mode: int, e: EyeCamera, m: MapParams, tp: TemporalParams, eye: int, q: wp.vec2, cols: int,
                 rows: int):
    """(row, column) of the buffer texel nearest to point q of the undistorted eye image (the
    lens already undone: display_source), or (-1, -1) outside the lens's field."""
    if q[0] < 0.0 or q[0] > m.width or q[1] < 0.0 or q[1] > m.height:
        return wp.vec2i(-1, -1)
    t = nearest_texel(mode, e, m, tp, q[0], q[1], cols, rows)
    return wp.vec2i(t[1], eye * cols + t[0])


@wp.func
def display_texel(mode: int, e: EyeCamera, m: MapParams, tp: TemporalParams, eye: int, x: float, y: float, cols: int,
                  rows: int):
    """(row, column) of the buffer texel nearest to what panel point (x, y) of `eye` shows (after
    the lens), or (-1, -1) outside the lens's field (black in the image)."""
    return source_texel(mode, e, m, tp, eye, display_source(x, y, e, m), cols, rows)


@wp.kernel
def resample_aovs(a: ResolveArgs, src: GBuffer, inset: GBuffer, dst: GBuffer):
    """G-buffer -> display layout, nearest texel (blending depths or normals across an edge would
    invent geometry); inside the inset radius, the inset's own pixel. `a`: the inverse pass's
    launch struct, whose eyes, map and buffer size place each pixel's texel."""
    row, c = wp.tid()
    ex = eye_of(c, a.width)
    eye = ex[0]
    x = float(c - ex[1]) + 0.5
    e = a.eyes[eye]
    q = display_source(x, float(row) + 0.5, e, a.map)
    if a.mode == MODE_LOGPOLAR and in_inset(e, q):
        i = inset_pixel_of(e, eye, q, inset.material.shape[0])
        copy_texel(inset, i[0], i[1], dst, row, c)
        return
    t = display_texel(a.mode, e, a.map, a.temporal[0], eye, x, float(row) + 0.5, a.cols, a.rows)
    if t[0] < 0:
        dst.material[row, c] = MAT_MISS  # outside the lens's field: black in the image, a miss here
        return
    copy_texel(src, t[0], t[1], dst, row, c)


@wp.kernel
def count_rays(eyes: wp.array(dtype=EyeCamera), cols: int, logpolar: int, t: Target, counts: wp.array(dtype=wp.int32)):
    """Per row: [0] primary rays (texels traced), [1] shadow rays. A texel under the inset was
    filled, not traced."""
    row, c = wp.tid()
    if t.gb.material[row, c] == MAT_SKIPPED:
        return
    if logpolar != 0:
        ex = eye_of(c, cols)
        if c - ex[1] < eyes[ex[0]].inset_c0:
            return
    wp.atomic_add(counts, 0, 1)
    wp.atomic_add(counts, 1, int(t.shadow_rays[row, c]))


@wp.kernel
def count_extra_rays(extra: wp.array2d(dtype=wp.uint8), counts: wp.array(dtype=wp.int32)):
    """[0] += the extra primary rays a pass traced per texel (edge-samples' edge_rays)."""
    row, c = wp.tid()
    if extra[row, c] != wp.uint8(0):
        wp.atomic_add(counts, 0, int(extra[row, c]))


def channels(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    return a[..., None] if a.ndim == 2 else a


def resample(ctx: Context) -> dict[str, np.ndarray]:
    p, b = ctx.plan, ctx.buffers
    shape = (p.height, 2 * p.width)
    outs = {n: wp.zeros(shape, dtype=b[n].dtype, device=ctx.device) for n in GBUFFER_FIELDS}
    a = resolve_args(ctx)
    wp.launch(resample_aovs, dim=shape, device=ctx.device,
              inputs=[a, gbuffer_of(b), gbuffer_of(b, "inset_"), gbuffer_of(outs)])
    res = {n: channels(x.numpy()) for n, x in outs.items()}
    miss = res["material"][..., 0] < 0
    res["position"][miss] = np.nan
    res["depth"][miss] = np.inf
    color = wp.zeros(shape, dtype=wp.vec3, device=ctx.device)
    wp.launch(resolve_kernel("linear", a), dim=shape, device=ctx.device, inputs=[a, color])
    res["color"] = color.numpy()
    return res


def count_rays_into(ctx: Context, counts: wp.array) -> None:
    """Add the last pass's primary and shadow rays (what its G-buffer and shading wrote) to `counts`
    (2 int32, on the device): a frame of several samples counts each as it is traced."""
    p = ctx.plan
    wp.launch(count_rays, dim=(p.rows, 2 * p.cols), device=ctx.device,
              inputs=[ctx.eyes, p.cols, int(p.logpolar), target_of(ctx.buffers), counts])
    if "edge_rays" in ctx.buffers:  # the edge pass runs (their shadow rays are in shadow_rays)
        wp.launch(count_extra_rays, dim=(p.rows, 2 * p.cols), device=ctx.device,
                  inputs=[ctx.buffers["edge_rays"], counts])
    if p.inset_side:
        wp.launch(count_rays, dim=(p.inset_side, 2 * p.inset_side), device=ctx.device,
                  inputs=[ctx.eyes, p.cols, 0, target_of(ctx.buffers, "inset_"), counts])


def rays_traced(ctx: Context, per_sample: wp.array | None = None) -> dict[str, int]:
    """The frame's rays: the sum of `per_sample` ((samples, 2) counts, one row per sample), else the
    last pass's."""
    if per_sample is None:
        per_sample = wp.zeros((1, 2), dtype=wp.int32, device=ctx.device)
        count_rays_into(ctx, per_sample[0])
    primary, shadow = (int(v) for v in per_sample.numpy().astype(np.int64).sum(axis=0))
    return {"primary": primary, "shadow": shadow}
