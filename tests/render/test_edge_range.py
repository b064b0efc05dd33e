"""Renderer(edge_samples=(KMIN, KMAX)): an edge texel's count of samples grows with its size in
display pixels (render/edge_samples.py, the rule's twin edge_read_np.edge_count_np). The Warp
count agrees with the twin column by column; at either end of the range the frame is the fixed
K's to the bit; an edge texel's colour is the coverage of its own count's points; bad ranges are
refused, on the command line in one line."""

from __future__ import annotations

import numpy as np
import pytest

from fovray.display.pinhole import world_directions
from fovray.errors import FovrayError
from fovray.foveation import buffer_to_display, texel_spacing
from fovray.render import edge_read_np, edge_samples
from fovray.render.edge_read_np import EDGE_RING, edge_count_np, edge_pattern
from fovray.render.settings import edge_samples_of
from fovray.render.structs import MAT_SKIPPED
from test_edge_samples import ALBEDO, digest, frame_of, half_plane

RANGE = (3, 9)
PITCH = 1.0  # display px a sample: the 96 x 72 frame's texels (1.0-5.4 px) then span the whole range


@pytest.fixture
def pitch(monkeypatch):
    monkeypatch.setattr(edge_read_np, "EDGE_SAMPLE_PITCH", PITCH)


def columns_spacing(r, f, eye):
    p, lay = r.plan, f.layouts[eye]
    return texel_spacing(np.arange(p.cols) + 0.5, p.cols, p.rows, lay.L, p.alpha, lay.log_r0)


def test_the_rule_puts_a_sample_every_pitch_pixels_of_the_ring():
    w = np.array([0.5, 1.0, 2.0, 4.0, 8.0])
    n = edge_count_np((w, w), 2, 16, pitch=1.0)
    np.testing.assert_array_equal(n, np.minimum(1 + np.floor(2 * np.pi * EDGE_RING * w + 0.5), 16))
    assert list(n) == [2, 4, 6, 11, 16]
    assert list(edge_count_np((w, w), 4, 9, pitch=1.0)) == [4, 4, 6, 9, 9]  # clamped to the range
    assert list(edge_count_np((w, 3 * w), 2, 16, pitch=2.0)) == list(edge_count_np((2 * w, 2 * w), 2, 16, pitch=2.0))


def test_the_warp_count_agrees_with_its_twin(pitch, monkeypatch):
    monkeypatch.setattr(edge_samples, "EDGE_CONTRAST", -1.0)  # every periphery texel an edge
    r, f = frame_of(half_plane(), RANGE)
    extra = r.read_buffer("edge_rays").numpy().astype(int)
    material = r.read_buffer("material").numpy()
    p, seen = r.plan, set()
    for eye in (0, 1):
        sl = slice(eye * p.cols, (eye + 1) * p.cols)
        sp = columns_spacing(r, f, eye)
        want = edge_count_np(sp, *RANGE, pitch=PITCH) - 1
        x = 2 * np.pi * EDGE_RING / PITCH * 0.5 * (sp[0] + sp[1])
        clear = np.abs(x - np.floor(x) - 0.5) > 1e-3  # float32 against float64 at a rounding's tie
        cols = np.arange(p.cols)
        traced = (material[:, sl] != MAT_SKIPPED) & (cols >= f.layouts[eye].inset_c0)[None, :]
        ys, xs = np.nonzero(traced & clear[None, :])
        assert len(ys) > 100
        np.testing.assert_array_equal(extra[:, sl][ys, xs], want[xs])
        assert (extra[:, sl][~traced] == 0).all()
        seen |= set(want[xs] + 1)
    assert {RANGE[0], RANGE[1]} <= seen and len(seen) >= 4  # the range is used, its ends and between


@pytest.mark.parametrize("end,fixed", [(1e6, RANGE[0]), (1e-6, RANGE[1])])
@pytest.mark.parametrize("taa", [False, True])
def test_at_either_end_of_the_range_the_frame_is_the_fixed_ks(monkeypatch, end, fixed, taa):
    monkeypatch.setattr(edge_read_np, "EDGE_SAMPLE_PITCH", end)  # every edge texel at KMIN, or at KMAX
    (r, f), (g, fg) = frame_of(half_plane(), RANGE, taa=taa), frame_of(half_plane(), fixed, taa=taa)
    assert r.plan.edge_k_max == RANGE[1] and set(np.unique(r.read_buffer("edge_rays").numpy())) == {0, fixed - 1}
    if taa:  # a second frame: the history, the jitter
        f, fg = r.render(gaze=(0.46, 0.55)), g.render(gaze=(0.46, 0.55))
    assert digest(f) == digest(fg) and f.rays == fg.rays


def test_an_edge_texel_is_the_coverage_of_its_own_counts_points(pitch):
    r, f = frame_of(half_plane(), RANGE, edge_read="mean")
    p = r.plan
    extra = r.read_buffer("edge_rays").numpy()
    colour = r.read_buffer("color").numpy()
    rows, cols = np.nonzero(extra[:, :p.cols] > 0)  # the left eye
    lay, e, gaze = f.layouts[0], f.eyes[0], f.gaze_px[0]
    checked, partial = 0, set()
    for n in np.unique(extra[rows, cols]):
        k = int(n) + 1
        at = extra[rows, cols] == n
        o = edge_pattern(k)
        u = cols[at, None] + 0.5 + o[None, :, 0]
        v = rows[at, None] + 0.5 + o[None, :, 1]
        x, y = buffer_to_display(u, v, p.cols, p.rows, lay.L, p.alpha, gaze, lay.log_r0)
        d = world_directions(x, y, e.k, e.forward, e.right, e.up)
        t = (-2.0 - e.position[2]) / d[..., 2]
        hx = e.position[0] + t * d[..., 0] - 0.35  # signed distance past the half-plane's edge
        clear = (np.abs(hx) > 1e-4).all(axis=1) & (t > 0).all(axis=1)
        covered = (hx > 0).sum(axis=1)
        np.testing.assert_allclose(colour[rows[at], cols[at], 0][clear], (ALBEDO * covered / k)[clear], atol=1e-5)
        checked += int(clear.sum())
        if ((covered > 0) & (covered < k) & clear).any():
            partial.add(k)
    assert checked > 10 and len(partial) >= 2  # texels of two counts or more partly covered: real averages


def test_the_extra_rays_of_a_range_are_counted(pitch):
    r, f = frame_of(half_plane(), RANGE)
    f0 = frame_of(half_plane(), 0)[1]
    extra = r.read_buffer("edge_rays").numpy().astype(np.int64)
    assert len(np.unique(extra[extra > 0])) >= 2 and f.rays["primary"] == f0.rays["primary"] + int(extra.sum())


@pytest.mark.parametrize("bad", [(9, 4), (1, 5), (4, 17), (4.0, 9), (4, 9, 12), (True, 9), "4-9"])
def test_a_bad_range_is_refused(bad):
    with pytest.raises(FovrayError, match=r"edge_samples .* is not usable: allowed .*range \(KMIN, KMAX\)"):
        frame_of(half_plane(), bad)


def test_a_range_of_one_is_that_k():
    assert edge_samples_of((5, 5)) == 5 and edge_samples_of([4, 9]) == (4, 9) and edge_samples_of(1) == 0
    r, _ = frame_of(half_plane(), (5, 5))
    assert (r.plan.edge_samples, r.plan.edge_samples_max) == (5, 0)


def test_the_command_line_and_the_benchmark_take_a_range(tmp_path, capsys):
    from benchmark_scripts import load
    from fovray.cli import build_parser, main
    from fovray.options import renderer_from_options

    args = build_parser().parse_args(["render", "--width", "32", "--device", "cpu", "--edge-samples", "4-9"])
    r = renderer_from_options(args, notice=None)
    assert (r.plan.edge_samples, r.plan.edge_samples_max, r.plan.edge_k_max) == (4, 9, 9)
    assert "edge-samples" in r.pass_names
    for bad in ("9-4", "4-", "4-99", "x", "-3"):
        code = main(["render", "--width", "16", "--device", "cpu", "--out", str(tmp_path / "o.png"),
                     f"--edge-samples={bad}"])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and f"--edge-samples {bad!r} is not usable: allowed" in err[0], err
    code = main(["sweep", "--width", "16", "--device", "cpu", "--out", str(tmp_path / "sweep"),
                 "--edge-samples", "4-9"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--edge-samples 4-9 is not usable with a still sweep" in err[0], err
    (_, _, _, (_, _, (edge, thresholds, _))), = load("periphery_flicker").clips(
        0.25, ["edge.samples=4-9,edge.pitch=2"], base=False)
    assert (edge, thresholds) == ((4, 9), {"pitch": 2.0})


def test_the_trace_and_the_read_share_one_pattern_table():
    r, _ = frame_of(half_plane(), RANGE)
    by_name = {p.name: p for p in r.graph.passes}
    a, er = by_name["edge-samples"].args, by_name["inverse"].args.edge
    assert a.pattern is er.pattern and a.pattern.shape == (RANGE[1] + 1, RANGE[1])
    np.testing.assert_array_equal(a.pattern.numpy()[5, :5], edge_pattern(5).astype(np.float32))
    assert a.extra_samples.color is a.samples  # the extra samples are shaded into edge_color in place
