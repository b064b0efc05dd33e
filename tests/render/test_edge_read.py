"""Renderer(edge_samples=K, edge_read="samples"): the inverse pass reads an edge texel's K samples
where they were taken (render/edge_read.py, twin edge_read_np.py). The Warp read agrees with the
twin; a half-plane's step is reconstructed closer to the truth than from the mean, in the twin and
in a rendered frame; off, and on a periphery without edges, nothing changes."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from analytic_scenes import renderer
from fovray.display.pinhole import world_directions
from fovray.errors import FovrayError
from fovray.render.edge_read import EdgeRead, sample_edges
from fovray.render.edge_read_np import (edge_bilinear_np, edge_pattern, edge_texel_np, pattern_table_np,
                                        sample_weights_np)
from fovray.render.structs import EyeCamera, MapParams, TemporalParams
from test_edge_samples import ALBEDO, FOV, H, W, digest, frame_of, half_plane, wall


@wp.kernel
def read_points(src: wp.array2d(dtype=wp.vec3), er: EdgeRead, e: EyeCamera, m: MapParams,
                tp: wp.array(dtype=TemporalParams), eye: int, cols: int, rows: int, taps: wp.array(dtype=wp.vec2),
                j: wp.vec2, out: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    out[i] = sample_edges(src, er, e, m, tp[0], eye, cols, rows, taps[i][0], taps[i][1], j)


@pytest.mark.parametrize("over,mixed", [(0, False), (1, False), (0, True), (1, True)])
def test_the_warp_read_agrees_with_its_twin(over, mixed):
    """mixed: each edge texel has its own count of samples, 2..k (a range: edge_samples=(KMIN, KMAX))."""
    rng = np.random.default_rng(5)
    rows, cols, k = 5, 6, 7 if mixed else 4
    color = rng.uniform(0.0, 1.0, (rows, 2 * cols, 3)).astype(np.float32)
    samples = rng.uniform(0.0, 1.0, (rows, 2 * cols, k, 3)).astype(np.float32)
    edge = rng.uniform(size=(rows, 2 * cols)) < 0.5
    counts = rng.integers(2, k + 1, (rows, 2 * cols)) if mixed else np.full((rows, 2 * cols), k)
    assert not mixed or len(np.unique(counts[edge])) == k - 1
    own = np.array([0.13, -0.21], np.float32)  # the texels' own sample's jitter (buffer_jitter 1, no bound)
    tp = TemporalParams()
    tp.jitter, tp.buffer_jitter = wp.vec2(*own), 1.0
    er = EdgeRead()
    er.on, er.k, er.inv_two_sigma2, er.over_buffer = 1, k, 1.0 / (2.0 * 0.2**2), over
    er.pattern = wp.array(pattern_table_np(k).astype(np.float32), dtype=wp.vec2, device="cpu")
    er.samples = wp.array(samples.reshape(rows, 2 * cols * k, 3), dtype=wp.vec3, device="cpu")
    er.edge_rays = wp.array((edge * (counts - 1)).astype(np.uint8), dtype=wp.uint8, device="cpu")
    taps = np.stack([rng.uniform(-0.5, cols - 0.5, 200), rng.uniform(-0.5, rows - 0.5, 200)], 1).astype(np.float32)
    j = np.array([0.05, 0.1], np.float32)  # the display jitter the tap coordinates took off
    out = wp.zeros(200, dtype=wp.vec3, device="cpu")
    for eye in (0, 1):
        wp.launch(read_points, dim=200, device="cpu",
                  inputs=[wp.array(color, dtype=wp.vec3, device="cpu"), er, EyeCamera(), MapParams(),
                          wp.array([tp], dtype=TemporalParams, device="cpu"), eye, cols, rows,
                          wp.array(taps, dtype=wp.vec2, device="cpu"), wp.vec2(*j), out])
        sl = slice(eye * cols, (eye + 1) * cols)
        points = np.zeros((rows, cols, k, 2))
        for (y, x), n in np.ndenumerate(counts[:, sl]):
            points[y, x, :n] = edge_pattern(n)  # the points of a texel's own count, as the pass traced them
        points[:, :, 0] = own
        want = [edge_bilinear_np(color[:, sl], samples[:, sl], edge[:, sl], points, x, y, j[0], j[1],
                                 over_buffer=bool(over), counts=counts[:, sl]) for x, y in taps]
        np.testing.assert_allclose(out.numpy(), np.array(want), atol=2e-5)


def test_the_twins_weights_are_a_partition_of_unity_and_interpolate():
    pts = edge_pattern(4)
    w = sample_weights_np(pts, np.array([0.4, 0.0]))
    assert np.isclose(w.sum(), 1.0) and w.argmax() == 1  # nearest the ring's first point
    w = sample_weights_np(pts, np.array([40.0, 0.0]))  # far off: no underflow to 0 / 0
    assert np.isfinite(w).all() and np.isclose(w.sum(), 1.0)
    s = np.eye(4)[:, :3] * 0 + np.arange(4)[:, None]  # sample s has value s
    w0 = sample_weights_np(pts, np.zeros(2)) @ s
    assert np.allclose(edge_texel_np(np.full(3, 10.0), s, pts, np.zeros(2)), w0)  # this frame's samples alone
    # over the buffer: its colour carries the texel's level, the samples only their detail about their mean
    assert np.allclose(edge_texel_np(np.full(3, 10.0), s, pts, np.zeros(2), over_buffer=True) - 10.0,
                       w0 - s.mean(axis=0))


def step_errors(angle: float, offset: float, k: int = 4):
    """Mean |reconstruction - true step| along the pixels of a 6 x 6 texel window for a half-plane
    n.x > c: the edge texels' samples read where they were taken, their mean at the centre."""
    n = np.array([np.cos(angle), np.sin(angle)])
    m = 10
    yy, xx = np.mgrid[0:m, 0:m].astype(float)
    pts = edge_pattern(k)
    inside = lambda x, y: (n[0] * x + n[1] * y > offset).astype(float)  # noqa: E731
    samples = np.stack([inside(xx + o[0], yy + o[1]) for o in pts], -1)
    centre = samples[..., 0]
    pad = np.pad(centre, 1, mode="edge")
    edge = np.zeros((m, m), bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            edge |= pad[1 + dy:m + 1 + dy, 1 + dx:m + 1 + dx] != centre
    mean = np.where(edge, samples.mean(-1), centre)
    mean3, smp3 = np.repeat(mean[..., None], 3, -1), np.repeat(samples[..., None], 3, -1)
    points = np.broadcast_to(pts, (m, m, k, 2))
    g = (np.arange(24) + 0.5) / 4 + 1.5
    err_read, err_mean = [], []
    for y in g:
        for x in g:
            truth = inside(x, y)
            err_read.append(abs(edge_bilinear_np(mean3, smp3, edge, points, x, y)[0] - truth))
            err_mean.append(abs(edge_bilinear_np(mean3, smp3, np.zeros_like(edge), points, x, y)[0] - truth))
    return float(np.mean(err_read)), float(np.mean(err_mean))


@pytest.mark.parametrize("angle, offset", [(0.0, 5.2), (0.7, 6.9), (2.1, -1.1), (4.0, -8.3)])
def test_a_half_planes_step_is_closer_to_the_truth_read_at_the_samples(angle, offset):
    read, mean = step_errors(angle, offset)
    assert read < 0.75 * mean  # the mean's bilinear ramp spans two texels; the samples place the step


def test_with_every_texel_smooth_it_is_the_bilinear_read():
    color = np.random.default_rng(2).uniform(size=(4, 5, 3))
    samples = np.repeat(color[:, :, None], 4, axis=2)  # an edge texel whose samples all agree
    points = np.broadcast_to(edge_pattern(4), (4, 5, 4, 2))
    a = edge_bilinear_np(color, samples, np.ones((4, 5), bool), points, 1.3, 3.7)
    b = edge_bilinear_np(color, samples, np.zeros((4, 5), bool), points, 1.3, 3.7)
    np.testing.assert_allclose(a, b, atol=1e-12)


def rendered_step_error(read: str, k: int = 4):
    """Mean |display - closed-form half-plane| over the left eye's periphery pixels within a few
    pixels of the edge's image (linear colour; sRGB encoded display, decoded)."""
    r, f = frame_of(half_plane(), k, edge_read=read)
    e = f.eyes[0]
    ys, xs = np.mgrid[0:H, 0:W] + 0.5
    d = world_directions(xs, ys, e.k, e.forward, e.right, e.up)
    t = (-2.0 - e.position[2]) / d[..., 2]
    hx = e.position[0] + t * d[..., 0] - 0.35
    truth = np.where((hx > 0) & (t > 0), ALBEDO, 0.0)
    img = f.image[:, :W, 0].astype(float) / 255.0
    lin = np.where(img <= 0.04045, img / 12.92, ((img + 0.055) / 1.055) ** 2.4)
    gx, gy = f.gaze_px[0]
    far = np.hypot(xs - gx, ys - gy) > 0.5 * r.plan.inset_side + 4
    near_edge = np.abs(hx) < 0.08  # a band about the edge's image
    sel = far & near_edge
    assert sel.sum() > 50
    return float(np.abs(lin - truth)[sel].mean())


def test_a_rendered_half_plane_is_sharper_read_at_the_samples():
    samples, mean, none = rendered_step_error("samples"), rendered_step_error("mean"), rendered_step_error("mean", 0)
    assert samples < 0.8 * mean and samples < 0.8 * none


def test_off_and_without_edges_the_frame_is_unchanged():
    assert digest(frame_of(half_plane(), 0, edge_read="samples")[1]) == digest(frame_of(half_plane(), 0)[1])
    r, f = frame_of(wall(), 4, edge_read="samples")
    assert "edge_color" in r.graph.buffers
    assert digest(f) == digest(frame_of(wall(), 0)[1])
    r, f = frame_of(half_plane(), 4, edge_read="mean")
    assert "edge_color" not in r.graph.buffers  # the mean's read keeps no samples


def test_with_the_accumulation_it_reads_this_frames_samples_on_the_accumulated_texels():
    frames = {}
    for read in ("mean", "samples"):
        r = renderer(half_plane(), W, H, FOV, ambient=1.0, background=(0.0, 0.0, 0.0), edge_samples=4,
                     edge_read=read, taa=True)
        assert r.plan.accumulate and ("edge_color" in r.graph.buffers) == (read == "samples")
        frames[read] = [r.render(gaze=(0.45, 0.55)).image for _ in range(3)]
    a, b = frames["mean"][-1].astype(int), frames["samples"][-1].astype(int)
    changed = np.abs(a - b).max(axis=-1) > 0
    assert changed.any() and changed.mean() < 0.2  # only where the edge is
    assert np.isfinite(b).all()


def test_a_bad_read_is_refused():
    with pytest.raises(FovrayError, match="edge_read 'median' is not usable: allowed mean, samples"):
        frame_of(half_plane(), 4, edge_read="median")


def test_the_command_line_and_the_benchmark_set_it():
    from benchmark_scripts import load
    from fovray.cli import build_parser
    from fovray.options import renderer_from_options

    args = build_parser().parse_args(["render", "--width", "32", "--device", "cpu", "--edge-samples", "4",
                                      "--edge-read", "samples"])
    r = renderer_from_options(args, notice=None)
    assert r.plan.edge_read == "samples" and "edge_color" in r.graph.buffers
    (_, _, _, (_, _, edge)), = load("periphery_flicker").clips(0.25, ["edge.samples=4,edge.read=samples"], base=False)
    assert edge == (4, {}, "samples")
