"""The edge samples' compacted list (render/edge_list.py): built on the device from the texels'
counts it is its numpy twin, item for item and in buffer order, each (texel, sample) once; the
trace that strides over it writes every listed slot and no other, whatever its thread count; and
the frames are the ones pinned before the list existed."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import warp as wp

from fovray.display.transform import DisplaySettings
from fovray.errors import FovrayError
from fovray.render import Renderer, edge_list, edge_samples
from fovray.render.edge_list import EDGE_SAMPLE_BITS, EDGE_SAMPLE_MASK, build_edge_list, edge_items_np
from fovray.render.settings import LaunchSettings
from fovray.render.structs import MAT_SKIPPED
from fovray.scene import default_scene
from test_edge_samples import digest, frame_of, half_plane, wall

UNTOUCHED = -99  # a material no trace writes: the extra samples' slots are set to it before a frame


def built(counts: np.ndarray, extra: int = 15):
    """The Warp list of `counts` -> (total, its items), through the scan and the list launch."""
    el = edge_list.edge_list(counts.shape, extra, LaunchSettings(), "cpu")
    wp.copy(el.counts, wp.array(counts.astype(np.int32), dtype=wp.int32, device="cpu"))
    build_edge_list(el, "cpu")
    total = int(el.ends.numpy().ravel()[-1])
    return total, el.items.numpy()[:total], el


def decoded(items: np.ndarray, width: int):
    t, s = items >> EDGE_SAMPLE_BITS, items & EDGE_SAMPLE_MASK
    return t // width, t % width, s


def assert_each_item_once(items: np.ndarray, counts: np.ndarray):
    """Every (texel, s < count) exactly once, nothing else: a missed or a duplicated item fails."""
    rows, cols, s = decoded(items, counts.shape[1])
    assert (s < counts[rows, cols]).all()
    assert len(np.unique(items)) == len(items) == int(counts.sum())


@pytest.mark.parametrize("case", ["random", "empty", "full", "one"])
def test_the_list_is_its_twin(case):
    rng = np.random.default_rng(3)
    counts = {"random": rng.integers(0, 16, (9, 14)) * (rng.random((9, 14)) < 0.3),
              "empty": np.zeros((9, 14), int), "full": np.full((9, 14), 15),
              "one": np.pad([[7]], ((4, 4), (13, 0)))}[case]
    total, items, _ = built(counts)
    want = edge_items_np(counts)
    assert total == int(counts.sum()) == len(want)
    np.testing.assert_array_equal(items, want)  # the scan's order: texels row-major, then s
    assert_each_item_once(items, counts)
    if case == "random":
        assert 0 < total < counts.size * 15


def test_the_check_catches_a_missed_or_a_duplicated_item():
    counts = np.array([[0, 3, 1], [2, 0, 4]])
    items = edge_items_np(counts)
    assert_each_item_once(items, counts)
    for bad in (np.delete(items, 2), np.insert(items, 2, items[1]), np.where(items == items[4], items[3], items)):
        with pytest.raises(AssertionError):
            assert_each_item_once(bad, counts)


def test_a_rebuilt_list_is_this_frames_alone():
    full = np.full((6, 8), 3)
    el = built(full, extra=3)[2]
    sparse = np.zeros((6, 8), int)
    sparse[2, 5] = 2
    wp.copy(el.counts, wp.array(sparse.astype(np.int32), dtype=wp.int32, device="cpu"))
    build_edge_list(el, "cpu")
    assert int(el.ends.numpy().ravel()[-1]) == 2  # the last frame's items past the total are not read
    np.testing.assert_array_equal(el.items.numpy()[:2], edge_items_np(sparse))


def test_a_buffer_too_large_for_int32_items_is_refused():
    with pytest.raises(FovrayError, match="edge_samples with a buffer of .* texels is not usable: allowed at most"):
        edge_list.edge_list((1 << 14, 1 << 14), 3, LaunchSettings(), "cpu")


def edge_pass(r):
    return {p.name: p for p in r.graph.passes}["edge-samples"]


def traced_slots(r, gaze=(0.45, 0.55)):
    """Render again with the extra samples' slots set to UNTOUCHED first -> (counts, which slots
    the trace wrote), (rows, 2 cols, KMAX - 1) with slot s of texel (row, c) at [row, c, s]."""
    a = edge_pass(r).args
    a.extra_samples.gb.material.fill_(UNTOUCHED)
    f = r.render(gaze=gaze)
    k = r.plan.edge_k_max
    m = a.extra_samples.gb.material.numpy().reshape(r.plan.rows, 2 * r.plan.cols, k)[:, :, 1:]
    return r.read_buffer("edge_rays").numpy().astype(int), m != UNTOUCHED, f


def assert_listed_slots_traced(counts, written):
    s = np.arange(written.shape[2])
    np.testing.assert_array_equal(written, s[None, None, :] < counts[:, :, None])


def test_a_frame_without_edges_lists_and_traces_nothing():
    r, f = frame_of(wall(), 4)
    counts, written, f = traced_slots(r)
    assert int(edge_pass(r).args.list.ends.numpy()[-1, -1]) == 0 and not written.any()
    assert digest(f) == digest(frame_of(wall(), 0)[1]) and f.rays == frame_of(wall(), 0)[1].rays


@pytest.mark.parametrize("k", [4, (3, 9)])
def test_every_periphery_texel_an_edge_both_eyes_any_thread_count(monkeypatch, k):
    monkeypatch.setattr(edge_samples, "EDGE_CONTRAST", -1.0)  # every periphery texel an edge
    r, _ = frame_of(half_plane(), k)
    counts, written, f = traced_slots(r)
    p, a = r.plan, edge_pass(r).args
    material = r.read_buffer("material").numpy()
    col = np.arange(2 * p.cols) % p.cols
    inset_c0 = np.where(np.arange(2 * p.cols) < p.cols, f.layouts[0].inset_c0, f.layouts[1].inset_c0)
    periphery = (material != MAT_SKIPPED) & (col >= inset_c0)[None, :]
    assert ((counts > 0) == periphery).all() and periphery[:, :p.cols].any() and periphery[:, p.cols:].any()
    total = int(a.list.ends.numpy()[-1, -1])
    items = a.list.items.numpy()[:total]
    np.testing.assert_array_equal(items, edge_items_np(counts))
    assert_each_item_once(items, counts)
    assert_listed_slots_traced(counts, written)
    assert a.list.n_threads == 1 and total > 100  # the CPU's one thread walks the whole list
    # seven threads for the whole list: every item still traced once, the same frame
    monkeypatch.setattr(edge_list, "edge_threads", lambda launch, n, device: 7)
    r7, f7 = frame_of(half_plane(), k)
    assert edge_pass(r7).args.list.n_threads == 7
    c7, w7, f7 = traced_slots(r7)
    np.testing.assert_array_equal(c7, counts)
    assert_listed_slots_traced(c7, w7)
    assert digest(f7) == digest(f) and f7.rays == f.rays


# The default scene at 96 x 72 per eye (Foveation()'s defaults, about a third of the periphery's
# texels edges), two frames, the plain sRGB encode: these hashes date from before the list
# (thread a texel a possible sample), so the list moved no pixel of a fixed K, a range, or TAA.
PINNED = {
    (4, False): ("037f050ad07efd30", "ab8836724264c149"),
    (4, True): ("b3d74779160d42c4", "d6fe1919bd295bf0"),
    (9, False): ("b45f305770c85573", "9177214e72e7653a"),
    ((4, 9), True): ("b4808732c7f669ec", "aeffc46a11d361af"),
}


@pytest.fixture(scope="module")
def scene():
    return default_scene()


@pytest.mark.parametrize("k,taa", PINNED)
def test_the_frames_are_the_ones_before_the_list(scene, k, taa):
    r = Renderer(scene, width=96, height=72, device="cpu", notice=None, display=DisplaySettings("clip"),
                 edge_samples=k, taa=taa)
    got = tuple(hashlib.sha256(r.render(gaze=g).image.tobytes()).hexdigest()[:16] for g in ((0.45, 0.55), (0.47, 0.54)))
    assert got == PINNED[k, taa]
