"""WavefrontPathPass: the path tracer as a wavefront (`Renderer(shading="path", path_wavefront=True)`).

The megakernel (PathTracePass) runs a texel's whole path in one thread, so a warp whose paths
escaped or were absorbed early waits, lanes idle, on the one still traversing (issue 32). Here
(Laine, Karras and Aila 2013, "Megakernels Considered Harmful") each path's state lives in an
array (PathStore) between launches, and the live paths are compacted into a queue after every
step: a start launch takes each texel's G-buffer hit, then per bounce a shade launch (NEE and the
BSDF sample: path.path_shade) and an extend launch (the bounce ray, cut-outs, emitter and sky
hits, Russian roulette: path.path_extend) each run over the queue the last one filled. The steps
are the megakernel's own wp.funcs on the same PathVertex, so the samples, and the frame, are
the same. The launches per frame are fixed by `bounces` (each is sized to the store's capacity
and its threads past the queue's count, read on the device, return at once): no host read of
a counter, and the frame stays one captured CUDA graph. Conventions: docs/path_wavefront.md.
"""

from __future__ import annotations

import functools

import warp as wp

from .graph import Context
from .path import (PathKey, PathTracePass, PathVertex, path_begin, path_end, path_extend, path_eye, path_key,
                   path_shade, path_threads)
from .path_scene import PathScene
from .structs import EyeCamera, Geometry, Lighting, Target, TemporalParams, TexelWalk, target_of
from .texels import launch_texel


@wp.struct
class PathStore:
    """The paths between launches, one slot per thread of the start launch (walk.n_items), and
    the two queues of slots the steps read and fill in turn. counts[j]: the paths queued for
    step j (2 x depth: shade, 2 x depth + 1: extend), zeroed each frame."""

    vertex: wp.array(dtype=PathVertex)
    key: wp.array(dtype=PathKey)
    shade_queue: wp.array(dtype=wp.int32)  # the extend step fills it, the shade step reads it
    extend_queue: wp.array(dtype=wp.int32)  # and the other way round
    counts: wp.array(dtype=wp.int32)


@wp.func
def path_queue(store: PathStore, queue: wp.array(dtype=wp.int32), step: int, slot: int):
    """Slot `slot` appended to the queue of step `step`."""
    queue[wp.atomic_add(store.counts, step, 1)] = slot


@wp.func
def path_enter(g: Geometry, ps: PathScene, e: EyeCamera, tg: Target, row: int, c: int, salt: int, store: PathStore,
               slot: int):
    v = path_begin(g, ps, e, tg, row, c)
    if v.alive == 0:
        return
    store.vertex[slot] = v
    store.key[slot] = path_key(tg, row, c, salt)
    path_queue(store, store.shade_queue, 0, slot)


@functools.cache
def wavefront_start_kernel(max_registers: int | None = None):
    """Each texel's path at its G-buffer hit, into the first shade queue (a miss is written now)."""

    def wavefront_start(g: Geometry, ps: PathScene, eyes: wp.array(dtype=EyeCamera), walk: TexelWalk, buf: Target,
                        inset: Target, store: PathStore):
        slot = wp.tid()
        t = launch_texel(slot, walk, buf.gb, inset.gb)
        eye = path_eye(eyes, walk, inset, t)
        if eye < 0:
            return
        if t[2] != 0:
            path_enter(g, ps, eyes[eye], inset, t[0], t[1], 1, store, slot)
        else:
            path_enter(g, ps, eyes[eye], buf, t[0], t[1], 0, store, slot)

    from .device import capped_kernel

    return capped_kernel(wavefront_start, "wavefront_start", max_registers)


@wp.func
def wavefront_item(g: Geometry, ps: PathScene, lit: Lighting, buf: Target, inset: Target, store: PathStore,
                   depth: int, extend: int, i: int, index: wp.uint32):
    """Entry i of a step's queue: path_shade (extend 0) or path_extend. A path that ends writes
    its radiance and rays where the megakernel would; the others go to the next step's queue.
    `extend` is a constant of each kernel (wavefront_kernel): the branches fold away."""
    slot = int(0)
    if extend != 0:
        slot = store.extend_queue[i]
    else:
        slot = store.shade_queue[i]
    key = store.key[slot]
    v = store.vertex[slot]
    if extend != 0:
        v = path_extend(g, ps, lit, v, depth, key, index)
    else:
        v = path_shade(g, ps, lit, v, depth, key, index)
    if v.alive == 0:
        if key.salt != 0:
            path_end(inset, key, v)
        else:
            path_end(buf, key, v)
        return
    store.vertex[slot] = v
    if extend != 0:
        path_queue(store, store.shade_queue, 2 * depth + 2, slot)
    else:
        path_queue(store, store.extend_queue, 2 * depth + 1, slot)


@functools.cache
def wavefront_kernel(extend: bool, max_registers: int | None = None, persistent: bool = False):
    """One step over its queue (wavefront_item). A thread an entry, over the store's capacity
    (threads past the queue's count return), or with persistent threads as many as stay
    resident, each taking entries i, i + stride, ... (a loop the plain kernel does without: it
    costs registers)."""

    def wavefront_step(g: Geometry, ps: PathScene, lit: Lighting, temporal: wp.array(dtype=TemporalParams),
                       buf: Target, inset: Target, store: PathStore, depth: int, stride: int):
        i = wp.tid()
        n = store.counts[2 * depth + int(wp.static(extend))]
        index = wp.uint32(temporal[0].sample_index)
        if wp.static(persistent):
            while i < n:
                wavefront_item(g, ps, lit, buf, inset, store, depth, int(wp.static(extend)), i, index)
                i += stride
        else:
            if i < n:
                wavefront_item(g, ps, lit, buf, inset, store, depth, int(wp.static(extend)), i, index)

    from .device import capped_kernel

    return capped_kernel(wavefront_step, "wavefront_" + ("extend" if extend else "shade"), max_registers,
                         "_persistent" if persistent else "")


def path_store(capacity: int, bounces: int, device) -> PathStore:
    store = PathStore()
    store.vertex = wp.empty(capacity, dtype=PathVertex, device=device)
    store.key = wp.empty(capacity, dtype=PathKey, device=device)
    store.shade_queue = wp.empty(capacity, dtype=wp.int32, device=device)
    store.extend_queue = wp.empty(capacity, dtype=wp.int32, device=device)
    # one count a step, and one past the last extend (which ends every path: it stays 0)
    store.counts = wp.zeros(2 * (bounces + 1) + 1, dtype=wp.int32, device=device)
    return store


class WavefrontPathPass(PathTracePass):
    """PathTracePass's frame in 1 + 2 x (bounces + 1) launches: the same radiance and rays."""

    name = "path-wavefront"
    wavefront = True

    def bind(self, ctx: Context) -> None:
        self.bind_path(ctx)
        cap, bounces = self.walk.n_items, ctx.plan.bounces
        store = getattr(self, "store", None)  # allocated once a configuration, kept while it fits
        if store is None or store.vertex.shape[0] != cap or store.counts.shape[0] != 2 * (bounces + 1) + 1:
            self.store = path_store(cap, bounces, ctx.device)
        g, lit = ctx.scene.geometry, ctx.scene.lighting
        buf, inset = target_of(ctx.buffers), target_of(ctx.buffers, "inset_")
        regs = ctx.launch.path_max_registers
        # persistent: each step as the threads the GPU keeps resident, striding over its queue
        self.step_dim = path_threads(ctx, cap) if ctx.launch.persistent else cap
        self.start = (wavefront_start_kernel(regs), [g, self.ps, ctx.eyes, self.walk, buf, inset, self.store], cap)
        self.steps = [(wavefront_kernel(extend, regs, ctx.launch.persistent),
                       [g, self.ps, lit, ctx.temporal_params, buf, inset, self.store, depth, self.step_dim],
                       self.step_dim)
                      for depth in range(bounces + 1) for extend in (False, True)]

    def execute(self, ctx: Context) -> None:
        self.store.counts.zero_()  # a memset: part of the captured frame, no host round trip
        for kernel, inputs, dim in (self.start, *self.steps):
            wp.launch(kernel, dim=dim, device=ctx.device, block_dim=ctx.launch.block_dim, inputs=inputs)

    def queue_counts(self) -> list[int]:
        """The last frame's paths entering each step, [shade 0, extend 0, shade 1, ...]: a host
        read, for tests and the benchmark's checks, never the frame's."""
        return [int(n) for n in self.store.counts.numpy()[:-1]]
