"""Renderer(edge_samples=K): the periphery's edge texels averaged over K fixed samples
(render/edge_samples.py). Off leaves the frame alone; where the periphery has no edge nothing
changes; on a half-plane against the sky an edge texel's colour is its samples' coverage."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from analytic_scenes import grey, make_scene, quad, renderer
from fovray.display.pinhole import world_directions
from fovray.errors import FovrayError
from fovray.foveation import buffer_to_display
from fovray.render import Foveation
from fovray.render.edge_read_np import edge_pattern
from fovray.render.edge_samples import edge_share

W, H = 96, 72
ALBEDO = 0.5
FOV = Foveation(blur=0.0)  # the buffer's colour as the pass left it (no TAA: nothing else changes it)


def half_plane(x0=0.35, z=-2.0):
    """A quad covering x > x0 of the plane z (far past the view elsewhere), ambient-lit only."""
    v, i, uv = quad((x0 + 50.0, 0.0, z), (50.0, 0.0, 0.0), (0.0, 50.0, 0.0))
    return make_scene([(v, i, uv, 0)], [grey(c=ALBEDO)], [])


def wall(z=-1.0):
    v, i, uv = quad((0.0, 0.0, z), (100.0, 0.0, 0.0), (0.0, 100.0, 0.0))
    return make_scene([(v, i, uv, 0)], [grey(c=ALBEDO)], [])


def frame_of(scene, k, **kw):
    r = renderer(scene, W, H, FOV, ambient=1.0, background=(0.0, 0.0, 0.0), edge_samples=k, **kw)
    f = r.render(gaze=(0.45, 0.55))
    return r, f


def digest(f):
    return hashlib.sha256(f.image.tobytes()).hexdigest()


@pytest.fixture(scope="module")
def edge_frame():
    return frame_of(half_plane(), 4)


def test_off_is_the_frame_without_the_pass():
    a = frame_of(half_plane(), 0)
    b = frame_of(half_plane(), 1)  # 1: the texel's own sample alone, off too
    assert "edge-samples" not in a[0].pass_names and "edge-samples" not in b[0].pass_names
    assert digest(a[1]) == digest(b[1]) and a[1].rays == b[1].rays


def test_a_periphery_without_edges_is_unchanged():
    r0, f0 = frame_of(wall(), 0)
    r4, f4 = frame_of(wall(), 4)
    assert "edge-samples" in r4.pass_names
    assert int((r4.read_buffer("edge_rays").numpy() > 0).sum()) == 0
    assert digest(f0) == digest(f4) and f0.rays == f4.rays


def test_an_edge_texel_is_the_coverage_of_its_samples(edge_frame):
    r, f = edge_frame
    p, k = r.plan, 4
    extra = r.read_buffer("edge_rays").numpy()
    colour = r.read_buffer("color").numpy()
    rows, cols = np.nonzero(extra[:, :p.cols] > 0)  # the left eye
    assert len(rows) > 10 and (extra[rows, cols] == k - 1).all()
    lay, e, gaze = f.layouts[0], f.eyes[0], f.gaze_px[0]
    o = edge_pattern(k)  # point 0: the texel's own sample at its centre (no TAA: no jitter)
    u = cols[:, None] + 0.5 + o[None, :, 0]
    v = rows[:, None] + 0.5 + o[None, :, 1]
    x, y = buffer_to_display(u, v, p.cols, p.rows, lay.L, p.alpha, gaze, lay.log_r0)
    d = world_directions(x, y, e.k, e.forward, e.right, e.up)
    t = (-2.0 - e.position[2]) / d[..., 2]
    hx = e.position[0] + t * d[..., 0] - 0.35  # signed distance past the half-plane's edge
    clear = (np.abs(hx) > 1e-4).all(axis=1) & (t > 0).all(axis=1)  # no sample on the edge itself
    expected = ALBEDO * (hx > 0).sum(axis=1) / k
    assert clear.sum() > 10
    np.testing.assert_allclose(colour[rows, cols, 0][clear], expected[clear], atol=1e-5)
    covered = (hx > 0).sum(axis=1)[clear]
    assert ((covered > 0) & (covered < k)).any()  # some texels are partly covered: a real average


def test_the_extra_rays_are_counted(edge_frame):
    r, f = edge_frame
    _, f0 = frame_of(half_plane(), 0)
    extra = int(r.read_buffer("edge_rays").numpy().astype(np.int64).sum())
    assert extra > 0 and f.rays["primary"] == f0.rays["primary"] + extra
    share = edge_share(r.read_buffer("edge_rays").numpy(), r.read_buffer("material").numpy(),
                       [lay.inset_c0 for lay in f.layouts], r.plan.cols)
    assert 0.0 < share < 0.5


def test_the_pattern_starts_at_the_centre_and_spreads():
    o = edge_pattern(9)
    assert (o[0] == 0.0).all() and (np.abs(o) < 0.5).all()
    assert np.allclose(np.hypot(*o[1:].T), 0.4)
    assert np.allclose(o[1:].mean(axis=0), 0.0)  # balanced about the centre: no shift of the texel's mean


@pytest.mark.parametrize("bad", [-1, 17, 2.5, True, "4"])
def test_a_bad_count_is_refused(bad):
    with pytest.raises(FovrayError, match="edge_samples .* is not usable: allowed"):
        frame_of(half_plane(), bad)


def test_it_runs_after_either_direct_shading_and_only_on_the_log_polar_buffer(edge_frame):
    r, f = edge_frame
    assert r.pass_names == ("gbuffer+shade", "edge-samples", "inverse")
    ru, fu = frame_of(half_plane(), 4, fused=False)
    assert ru.pass_names == ("gbuffer", "shade", "edge-samples", "inverse")
    assert digest(fu) == digest(f)  # the unfused trace and shade: the same frame
    full = renderer(half_plane(), W, H, Foveation(enabled=False), edge_samples=4)
    assert "edge-samples" not in full.pass_names  # the display's own pixels: nothing to supersample
    path = renderer(half_plane(), W, H, FOV, edge_samples=4, shading="path", denoise=False)
    assert "edge-samples" not in path.pass_names  # direct shading only
    ru.set_edge_samples(0)
    assert "edge-samples" not in ru.pass_names


def test_the_flicker_benchmark_takes_edge_samples_in_a_variant():
    from benchmark_scripts import load

    (l0, _, taa0, (_, _, k0)), (l1, _, taa1, (_, _, k1)) = load("periphery_flicker").clips(
        0.25, ["edge.samples=4,taa=off", "edge.samples=9,edge.contrast=-1"], base=False)
    assert (taa0, k0, taa1, k1) == (False, (4, {}, "samples"), True, (9, {"contrast": -1.0}, "samples"))
    assert "no TAA" in l0 and "accumulation" in l1


def test_the_command_line_sets_it():
    from fovray.cli import build_parser
    from fovray.options import renderer_from_options

    args = build_parser().parse_args(["render", "--width", "32", "--device", "cpu", "--edge-samples", "4"])
    assert "edge-samples" in renderer_from_options(args, notice=None).pass_names
    assert build_parser().parse_args(["render"]).edge_samples == 0
