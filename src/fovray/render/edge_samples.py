"""EdgeSamplesPass: a few more primary rays for the periphery's texels that straddle an edge,
averaged into the texel (issue 31; docs/edge_samples.md).

A log-polar texel beyond the inset spans many display pixels, and one ray shows an edge inside
it as all or nothing: as the gaze-locked grid slides over the scene the edge jumps a texel at a
time, which the temporal accumulation does not average away in motion (docs/periphery.md, "At a
quarter of Quest 3"). Here an edge texel (its 3 x 3 neighbourhood spans another material, a
surface off its own plane, or a shaded-luminance contrast) traces K - 1 more rays at a fixed
pattern over its whole footprint, the same every frame, shades them as the texel's own, and
takes the mean of the K colours into the buffer, at the cost of the edge texels alone; with
edge_read="samples" (the default) it also keeps the K colours (edge_color), which the inverse
pass reads each where it was taken (edge_read.py). Direct shading only; off (K = 0) the pass is
not in the graph. At a quarter of Quest 3 the mean alone lowers the living room's 20-40 deg
flicker by a sixth; the samples read at their places take it to 0.65x without TAA and 0.68x
with the accumulation (docs/edge_samples.md). With a range (edge_samples=(KMIN, KMAX)) a texel's
K grows with its size in display pixels (extra_count; twin edge_read_np.edge_count_np): an
extra ray takes about W times more flicker off a W-pixel texel's edge than off a one-pixel one
(benchmarks/edge_count_step.py), so the rays go where the texels are large.

The extra samples are traced from a compacted list (render/edge_list.py): classify_edges writes
each texel's count, the list holds one item per (edge texel, extra sample) in buffer order, and a
launch of fixed size takes it (edge_list.edge_threads: on the GPU a thread for every item the list
can hold), so the working warps are full and the rest return whole, where a thread per possible
sample left 90-97 % of each warp idle on the card (docs/edge_samples.md, "A compacted list").
Every sample still lands in the slot it had, so the frame is the same to the bit.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import warp as wp

from ..display.transform import wp_luminance
from ..foveation import wp_annulus_spacing, wp_annulus_to_display
from ..octahedral import wp_oct_decode
from .edge_read import edge_samples_on, pattern_table, reads_samples
from . import edge_read_np
from .edge_list import EdgeList, build_edge_list, edge_list, list_item, list_total
from .edge_read_np import EDGE_RING
from .graph import BUFFER, EDGE, Context, Pass, Reflection, Resource
from .shade import shade_texel
from .structs import MAT_SKIPPED, MODE_LOGPOLAR, EyeCamera, Geometry, Lighting, MapParams, Target, map_params, target_of
from .texels import eye_of, logpolar_spread, wrap_row
from .trace import GBUFFER_OUTPUTS, trace_texel

# What makes a texel an edge, against each of its 8 neighbours (both traced and beyond the inset):
# another material (a miss included); a neighbour's hit point off this texel's surface plane by
# more than EDGE_PLANE_TOL of the texel's depth (a depth jump that a slanted plane, whose depth
# changes fast across a wide texel, does not make); or a luminance contrast |Y1 - Y0| / (Y1 + Y0)
# above EDGE_CONTRAST (a hard shadow's edge, a texture's: the colour is shaded when this runs).
EDGE_PLANE_TOL = 0.05
EDGE_CONTRAST = 0.2
EDGE_LUMA_FLOOR = 1.0e-3  # below it two luminances are both black: no contrast


@wp.struct
class EdgeArgs:
    eyes: wp.array(dtype=EyeCamera)
    map: MapParams
    mode: int
    cols: int  # per eye
    extra: int  # the most extra samples per edge texel (KMAX - 1; a fixed K's K - 1): the stride less one
    extra_min: int  # with a range, the fewest (KMIN - 1); a fixed K: extra
    per_px: float  # with a range, extra samples per display pixel of the texel's mean spacing
    pattern: wp.array2d(dtype=wp.vec2)  # edge_read.pattern_table: [k, s] edge_pattern(k)'s point s
    plane_tol: float
    contrast: float
    buf: Target
    # (rows, 2 cols (extra + 1)): texel (row, c)'s extra sample s at [row, c (extra + 1) + s], s >= 1:
    # its G-buffer and colour (with `keep` the colour is `samples`, which the read takes as it is)
    extra_samples: Target
    edge_rays: wp.array2d(dtype=wp.uint8)  # extra primary rays per texel (0: not an edge)
    keep: int  # 1: the K colours are kept in `samples` for the inverse pass (edge_read="samples")
    samples: wp.array2d(dtype=wp.vec3)  # (rows, 2 cols (extra + 1)): texel (row, c)'s sample s at [row, c K + s]
    list: EdgeList  # this frame's (edge texel, extra sample) items, which the trace takes in order


@wp.func
def periphery_texel(a: EdgeArgs, row: int, c: int):
    """Is buffer texel (row, c) traced this frame and beyond the inset?"""
    ex = eye_of(c, a.cols)
    return c - ex[1] >= a.eyes[ex[0]].inset_c0 and a.buf.gb.material[row, c] != MAT_SKIPPED


@wp.func
def differs(a: EdgeArgs, row: int, c: int, y: int, x: int):
    """Does neighbour (y, x) lie across an edge from texel (row, c)? (EDGE_PLANE_TOL, EDGE_CONTRAST)"""
    gb = a.buf.gb
    m = gb.material[row, c]
    mn = gb.material[y, x]
    if mn != m:
        return True
    if m >= 0:
        n = wp_oct_decode(gb.geo_normal[row, c])
        if wp.abs(wp.dot(n, gb.position[y, x] - gb.position[row, c])) > a.plane_tol * gb.depth[row, c]:
            return True
    y0 = wp_luminance(a.buf.color[row, c])
    y1 = wp_luminance(a.buf.color[y, x])
    return wp.abs(y1 - y0) > a.contrast * wp.max(y1 + y0, EDGE_LUMA_FLOOR)


@wp.func
def is_edge(a: EdgeArgs, row: int, c: int):
    """Texel (row, c)'s 3 x 3 neighbourhood spans an edge; neighbours under the inset or not
    traced do not count (theta wraps in rows, the radius stops at the eye's buffer)."""
    rows = a.buf.gb.material.shape[0]
    ex = eye_of(c, a.cols)
    for k in range(9):
        if k != 4:
            y = wrap_row(row + k / 3 - 1, rows, a.mode)
            x = wp.clamp(c + k % 3 - 1, ex[1], ex[1] + a.cols - 1)
            if periphery_texel(a, y, x) and differs(a, row, c, y, x):
                return True
    return False


@wp.func
def extra_count(a: EdgeArgs, c: int):
    """Texel column c's extra samples: a fixed K's K - 1, or with a range (extra_min < extra) one
    per 1 / per_px display pixels of the texel's mean spacing, rounded and clamped to the range
    (edge_read_np.edge_count_np)."""
    if a.extra_min == a.extra:
        return a.extra
    ex = eye_of(c, a.cols)
    m = a.map
    e = a.eyes[ex[0]]
    sp = wp_annulus_spacing(float(c - ex[1]) + 0.5, m.bw, m.bh, e.L, e.log_r0, m.inv_alpha)
    n = int(wp.floor(a.per_px * 0.5 * (sp[0] + sp[1]) + 0.5))
    return wp.clamp(n, a.extra_min, a.extra)


@wp.kernel
def classify_edges(a: EdgeArgs):
    """Texel (row, c)'s edge_rays: its extra samples if it is an edge (is_edge), else 0; once a
    texel, before the list is built from them (its counts: int32, which the scan takes)."""
    row, c = wp.tid()
    n = int(0)
    if periphery_texel(a, row, c):
        if is_edge(a, row, c):
            n = extra_count(a, c)
    a.edge_rays[row, c] = wp.uint8(n)
    a.list.counts[row, c] = n


@wp.func
def trace_edge_sample(a: EdgeArgs, g: Geometry, max_t: float, lit: Lighting, row: int, c: int, s: int):
    """Extra sample s of texel (row, c), traced and shaded into the extra samples' target."""
    n = int(a.edge_rays[row, c])
    ex = eye_of(c, a.cols)
    e = a.eyes[ex[0]]
    col = c - ex[1]
    o = a.pattern[n + 1, s + 1]
    m = a.map
    p = wp_annulus_to_display(float(col) + 0.5 + o[0], float(row) + 0.5 + o[1], m.bw, m.bh, e.L, e.log_r0,
                              m.inv_alpha, e.gaze)
    i = c * (a.extra + 1) + 1 + s
    trace_texel(g, e, p, logpolar_spread(col, e, m), max_t, a.extra_samples.gb, row, i)
    shade_texel(lit, a.extra_samples, row, i)


def trace_edge_samples(a: EdgeArgs, g: Geometry, max_t: float, lit: Lighting):
    """The frame's listed samples, thread tid taking items tid, tid + n_threads, ...: consecutive
    items, a texel's samples then its neighbours', go to a warp's neighbouring threads. The launch
    is the same every frame and reads the frame's total on the device (list_total)."""
    item = wp.tid()
    total = list_total(a.list)
    while item < total:
        t = list_item(a.list, item)
        trace_edge_sample(a, g, max_t, lit, t[0], t[1], t[2])
        item += a.list.n_threads


@functools.cache
def edge_kernel(max_registers: int | None = None):
    """The extra samples' trace and shade under the trace launch's register cap (its own module)."""
    from .device import capped_kernel

    return capped_kernel(trace_edge_samples, "trace_edge_samples", max_registers)


@wp.kernel
def resolve_edge_samples(a: EdgeArgs):
    """An edge texel's colour: the mean of its own sample and its extra ones (equal weights); its
    shadow rays: all of theirs (at most 255, the counter's width); with `keep`, its own colour
    copied beside its extra ones (which the trace shaded in place) for the inverse pass."""
    row, c = wp.tid()
    n = int(a.edge_rays[row, c])
    if n == 0:
        return
    acc = a.buf.color[row, c]
    rays = int(a.buf.shadow_rays[row, c])
    i = c * (a.extra + 1)
    if a.keep != 0:
        a.samples[row, i] = acc
    for s in range(1, n + 1):
        acc += a.extra_samples.color[row, i + s]
        rays += int(a.extra_samples.shadow_rays[row, i + s])
    a.buf.color[row, c] = acc / float(n + 1)
    a.buf.shadow_rays[row, c] = wp.uint8(wp.min(rays, 255))


def extra_samples_target(shape: tuple[int, int], device: str, color: wp.array | None = None) -> Target:
    """A G-buffer and shading target of `shape`: the trace pass's fields (GBUFFER_OUTPUTS), colour
    (`color` if given) and shadow rays, which trace_texel and shade_texel write."""
    fields = [(r.name, {float: wp.float32}.get(r.dtype, r.dtype)) for r in GBUFFER_OUTPUTS]
    fields += [("color", wp.vec3), ("shadow_rays", wp.uint8)]
    arrays = {n: wp.zeros(shape, dtype=t, device=device) for n, t in fields if not (n == "color" and color is not None)}
    return target_of({**arrays, **({"color": color} if color is not None else {})})


class EdgeSamplesPass(Pass):
    """After the direct shading (fused or not), before the fill and the accumulation: the
    periphery's edge texels supersampled (Renderer(edge_samples=K))."""

    name = "edge-samples"

    def enabled(self, plan) -> bool:
        return edge_samples_on(plan)

    def reflect(self, plan) -> Reflection:
        kept = ()
        if reads_samples(plan):
            kept = (Resource("edge_color", EDGE, wp.vec3, "an edge texel's K samples' colours, its own first "
                             "(edge_read='samples'; the inverse pass reads them where they were taken)"),)
        return Reflection(inputs=("eyes", "scene", "color", "shadow_rays", "position", "depth", "material",
                                  "geo_normal"),
                          outputs=(Resource("color", BUFFER, wp.vec3, "linear radiance"),
                                   Resource("shadow_rays", BUFFER, wp.uint8, "shadow rays per texel"),
                                   Resource("edge_rays", BUFFER, wp.uint8,
                                            "extra primary rays of an edge texel (edge-samples), 0 elsewhere"),
                                   *kept))

    def bind(self, ctx: Context) -> None:
        p = ctx.plan
        a = EdgeArgs()
        k_max = p.edge_k_max
        a.eyes, a.map, a.mode, a.cols = ctx.eyes, map_params(p), MODE_LOGPOLAR, p.cols
        a.extra = k_max - 1
        a.extra_min = p.edge_samples - 1
        # the module's pitch as it is when the pass binds (a benchmark's edge.pitch=X probes it)
        a.per_px = 2.0 * math.pi * EDGE_RING / edge_read_np.EDGE_SAMPLE_PITCH
        a.pattern = pattern_table(k_max, str(ctx.device))
        a.plane_tol, a.contrast = EDGE_PLANE_TOL, EDGE_CONTRAST
        a.buf = target_of(ctx.buffers)
        a.keep = int(reads_samples(p))
        if a.keep:
            a.samples = ctx.buffers["edge_color"]
        a.extra_samples = extra_samples_target((p.rows, 2 * p.cols * k_max), ctx.device,
                                               a.samples if a.keep else None)
        a.edge_rays = ctx.buffers["edge_rays"]
        a.list = edge_list((p.rows, 2 * p.cols), a.extra, ctx.launch, ctx.device)
        self.args = a
        self.trace_inputs = [a, ctx.scene.geometry, ctx.scene.max_t, ctx.scene.lighting]

    def execute(self, ctx: Context) -> None:
        p = ctx.plan
        wp.launch(classify_edges, dim=(p.rows, 2 * p.cols), device=ctx.device, inputs=[self.args])
        build_edge_list(self.args.list, ctx.device)
        wp.launch(edge_kernel(ctx.launch.max_registers), dim=self.args.list.n_threads, device=ctx.device,
                  block_dim=ctx.launch.block_dim, inputs=self.trace_inputs)
        wp.launch(resolve_edge_samples, dim=(p.rows, 2 * p.cols), device=ctx.device, inputs=[self.args])


def edge_share(edge_rays: np.ndarray, material: np.ndarray, inset_c0: list[int], cols: int) -> float:
    """The share of the periphery's traced texels (both eyes, beyond each eye's inset) that were
    edges this frame: edge_rays > 0 over material != MAT_SKIPPED, from the frame's buffers."""
    col = np.arange(edge_rays.shape[1]) % cols
    beyond = col >= np.where(np.arange(edge_rays.shape[1]) < cols, inset_c0[0], inset_c0[1])
    traced = (np.asarray(material) != MAT_SKIPPED) & beyond[None, :]
    n = int(traced.sum())
    return float(((np.asarray(edge_rays) > 0) & traced).sum()) / n if n else math.nan
