"""The frame's edge samples as a compacted list of work items, built on the device (issue 31;
docs/edge_samples.md, "A compacted list").

EdgeSamplesPass traced with a thread for every texel's every possible extra sample, and on the
periphery only 2.5-10 % of them had one to trace: a few threads a warp, the rest idle. Here the
classify launch writes each texel's count of extra samples (`counts`), Warp's scan (CUB on the
GPU) turns them into where each texel's items end, and a launch a texel writes its items there,
(texel, sample) packed in one int32; the trace then takes the list with a launch of fixed size
(edge_threads: a thread an item it can hold, those past the frame's total returning at once), so
its working warps are full and nothing is read back to the host to size it. The
scan keeps the texels in buffer order (row-major, both eyes side by side), not an atomic
append's order: a warp holds neighbouring texels' samples, whose rays are coherent, and the list
is the same every run. Which thread takes an item changes no output: each item writes its own
slot of the extra samples' target.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from ..errors import FovrayError
from .settings import MAX_EDGE_SAMPLES, resident_threads

# An item: texel index (row * 2 cols + c) << EDGE_SAMPLE_BITS | s, s the extra sample (0 .. K - 2).
# Four bits hold every s up to MAX_EDGE_SAMPLES - 2; the texel index keeps the other 27 (checked in
# edge_list: the scan's total is an int32 as well, so the list could not be longer anyway).
EDGE_SAMPLE_BITS = 4
EDGE_SAMPLE_MASK = (1 << EDGE_SAMPLE_BITS) - 1
MAX_LIST_TEXELS = 1 << (31 - EDGE_SAMPLE_BITS)
assert MAX_EDGE_SAMPLES - 2 <= EDGE_SAMPLE_MASK
# The GPU trace launch's size in resident fills (edge_threads); 0: a thread for every item the list
# can hold, those past the frame's total returning at once. On an H200 at Quest 3 / 0.25 with TAA
# (run 21, gpu_batch.py edge-threads) the grey room's pass took 1.48 ms at 0, 1.52 at 4 fills and
# 1.64 at 1 (K = 4; 1.73 / 1.91 / 1.94 at 4-9), the living room's 0.42 at each: a thread striding
# over several items waits for each ray in turn, and idle warps past the total cost less
EDGE_LIST_WAVES = 0


@wp.struct
class EdgeList:
    counts: wp.array2d(dtype=wp.int32)  # (rows, 2 cols): a texel's extra samples this frame (0: no edge)
    ends: wp.array2d(dtype=wp.int32)  # counts' inclusive scan: one past the texel's last item
    items: wp.array(dtype=wp.int32)  # (rows 2 cols (KMAX - 1),): the frame's items in texel order, first `total`
    n_threads: int  # the trace launch's threads, which stride over the items this far apart


@wp.func
def list_total(el: EdgeList):
    """The frame's items: the last texel's end (the scan's total, on the device)."""
    return el.ends[el.ends.shape[0] - 1, el.ends.shape[1] - 1]


@wp.func
def list_item(el: EdgeList, item: int):
    """Item -> (row, buffer column, extra sample s)."""
    v = el.items[item]
    t = v >> EDGE_SAMPLE_BITS
    w = el.counts.shape[1]
    row = t / w
    return wp.vec3i(row, t - row * w, v & EDGE_SAMPLE_MASK)


@wp.kernel
def list_edge_samples(el: EdgeList):
    """Texel (row, c)'s items at the end of the texels before it (after the scan)."""
    row, c = wp.tid()
    n = el.counts[row, c]
    start = el.ends[row, c] - n
    t = (row * el.counts.shape[1] + c) << EDGE_SAMPLE_BITS
    for s in range(n):
        el.items[start + s] = t | s


def edge_threads(launch, n_items: int, device: str) -> int:
    """The trace launch's threads: on the GPU one for every item the list can hold (EDGE_LIST_WAVES
    0), or that many fills of what it keeps resident at the trace's register cap
    (settings.resident_threads); never more than the list can hold. On the CPU one:
    it runs a launch's threads one after another, each to its end, so strided threads would take
    the items out of order, hopping over the image (12-15 % slower on the grey room's many edges
    at 192 px); one thread walks them in buffer order, as the launch of a thread a sample did."""
    if not wp.get_device(device).is_cuda:
        return 1
    if EDGE_LIST_WAVES <= 0:
        return max(1, n_items)
    return max(1, min(n_items, EDGE_LIST_WAVES * resident_threads(launch, wp.get_device(device).sm_count)))


def edge_list(shape: tuple[int, int], extra: int, launch, device: str) -> EdgeList:
    """An EdgeList for a (rows, 2 cols) buffer with up to `extra` extra samples a texel, its arrays
    allocated once (the pass's bind)."""
    texels = shape[0] * shape[1]
    if texels > MAX_LIST_TEXELS:
        raise FovrayError(f"edge_samples with a buffer of {texels} texels is not usable: allowed at most "
                          f"{MAX_LIST_TEXELS} (the edge list's int32 items)")
    el = EdgeList()
    el.counts = wp.zeros(shape, dtype=wp.int32, device=device)
    el.ends = wp.zeros(shape, dtype=wp.int32, device=device)
    el.items = wp.zeros(max(1, texels * extra), dtype=wp.int32, device=device)
    el.n_threads = edge_threads(launch, texels * extra, device)
    return el


def build_edge_list(el: EdgeList, device: str) -> None:
    """The list from this frame's counts, on the device: the scan, then a launch a texel. No host
    read: the trace takes the total from `ends` (list_total)."""
    wp.utils.array_scan(el.counts, el.ends, inclusive=True)
    wp.launch(list_edge_samples, dim=el.counts.shape, device=device, inputs=[el])


def edge_items_np(counts: np.ndarray) -> np.ndarray:
    """The numpy twin of the list: (total,) items, (texel << EDGE_SAMPLE_BITS) | s for each texel in
    buffer order (row-major) and each s < its count."""
    n = np.asarray(counts, np.int64).ravel()
    t = np.repeat(np.arange(n.size), n)
    s = np.arange(t.size) - np.repeat(np.cumsum(n) - n, n)
    return ((t << EDGE_SAMPLE_BITS) | s).astype(np.int32)
