"""The ray budget with a headset's hidden area: `ratio` is a fraction of the full-resolution frame's
primary rays (the visible pixels), planned for each eye's lens centre (the default gaze), and the
planner counts what the kernels trace, hidden pixels skipped. Without a hidden area the buffers are
those solved before the hidden area counted."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from fovray.errors import FovrayError
from fovray.foveation import (INSET_MARGIN, buffer_to_display, log_max_radius, solve_buffer, texel_spacing,
                              traced_rays)
from fovray.foveation.budget import HiddenArea, clear_radius, visible_at, visible_near
from fovray.display.headset import hidden_area_mask
from fovray.render import Foveation, Renderer
from fovray.render.plan import FoveationPlan
from fovray.render.structs import TexelWalk
from fovray.render import texels
from fovray.scene import default_scene
from fovray.sweep.settings import METHODS

WIDTH = 128  # per eye (128 x 138): the smallest Quest 3 size whose hidden area the buffer's margins do not all reach


@pytest.fixture(scope="module")
def quest3():
    return Renderer(default_scene(), preset="quest3", width=WIDTH, device="cpu", notice=None)


def eye_masks(r) -> list[np.ndarray]:
    return [hidden_area_mask(v.with_size(r.width, r.height)) for v in r.headset.eyes]


@pytest.fixture(scope="module")
def full_rays(quest3):
    with quest3.settings(foveation=Foveation(enabled=False)):
        return quest3.render(gaze=(0.5, 0.5)).rays["primary"]


CASES = [Foveation(ratio=0.25, **METHODS["shaped"]), Foveation(ratio=0.1, **METHODS["shaped"]),
         Foveation(ratio=0.25, **METHODS["classic"]), Foveation(ratio=0.1, **METHODS["classic"]),
         Foveation(ratio=0.25, alpha=2.0, **METHODS["kfr"]), Foveation(ratio=0.25, **METHODS["shaped+catmull-rom"])]


def _label(f: Foveation) -> str:
    return f"r{f.ratio}-{f.map}-{f.shape}-inset{f.inset}-{f.filter}"


@pytest.mark.parametrize("fov", CASES, ids=_label)
def test_the_plan_counts_what_the_kernels_trace_with_a_hidden_area(quest3, fov):
    r = quest3
    W, H = r.width, r.height
    masks = eye_masks(r)
    with r.settings(foveation=fov):
        f = r.render()  # the default gaze: each eye's lens centre, which the plan is for
        assert [tuple(g) for g in f.gaze_px] == [tuple(e.centre_px) for e in f.eyes]
        p = r.plan
        traced = f.rays["primary"]
        # both eyes, inset + buffer: the planner's count (each eye by its own mask)
        assert abs(traced - 2 * p.planned_rays) <= p.rows, (traced, p.planned_rays)
        # each eye's buffer texels, by the numpy replica of the kernels' rules
        mat = f.lp_aov("material")[..., 0]
        reach = 2.0 if fov.filter == "bilinear" else 3.0
        for eye, (m, L) in enumerate(zip(masks, f.L)):
            l0, _, c0 = p.layout_for(L)
            half = mat[:, eye * p.cols + c0:(eye + 1) * p.cols]
            kernels = int(np.count_nonzero(half != -2))
            planned = traced_rays(W, H, p.cols, p.rows, L, p.alpha, f.gaze_px[eye], l0, 0.0, c0, reach, m)
            everything = traced_rays(W, H, p.cols, p.rows, L, p.alpha, f.gaze_px[eye], l0, 0.0, c0, reach)
            assert abs(kernels - planned) <= max(2, p.rows // 8), (eye, kernels, planned)
            # the hidden area is skipped, not only counted (at 0.1 every texel's margin reaches a
            # visible pixel at this size)
            assert planned < everything if fov.ratio >= 0.25 else planned <= everything


@pytest.mark.parametrize("fov", CASES[:4], ids=_label)
def test_ratio_traces_that_fraction_of_the_full_frames_rays(quest3, full_rays, fov):
    r = quest3
    assert full_rays == 2 * r.width * r.height - r.hidden_pixels
    with r.settings(foveation=fov):
        f = r.render()
        side = f.sidecar()["foveation"]
        centre = r.render(gaze=(0.5, 0.5)).rays["primary"]
    traced = f.rays["primary"]
    print(f"{_label(fov)}: {traced} rays, {traced / full_rays:.4f} of the full frame's {full_rays}")
    assert traced / full_rays == pytest.approx(fov.ratio, rel=0.04)
    assert side["budget"] == fov.ratio and side["budget_of"] == "full_frame_rays"
    assert side["full_frame_rays"] == full_rays
    assert side["budget_rays"] == pytest.approx(fov.ratio * full_rays)
    assert side["rays_over_full_frame"] == pytest.approx(traced / full_rays)
    assert side["rays_per_display_pixel"] == pytest.approx(traced / (2 * r.width * r.height))
    assert abs(side["planned_rays"] - traced) <= r.plan.rows
    assert centre > traced  # nearer the display's centre more of the buffer lands on the display


def test_methods_trace_the_same_rays_at_equal_ratio(quest3):
    counts = {}
    for m in ("classic", "annular", "shaped"):
        with quest3.settings(foveation=Foveation(ratio=0.25, **METHODS[m])):
            counts[m] = quest3.render().rays["primary"]
    assert max(counts.values()) / min(counts.values()) < 1.03, counts


# The buffers solved before the hidden area counted (main at 595303f), which must not move without one.
SOLVED = [((96, 72, 0.25, "isotropic", 1.0, True, True, 2.0), (18, 64, 1732)),
          ((96, 72, 0.1, "display", 2.0, False, True, 2.0), (31, 22, 682)),
          ((64, 70, 0.25, "isotropic", 1.0, True, True, 3.0), (14, 49, 1118)),
          ((64, 70, 0.5, "display", 2.0, False, False, 2.0), (45, 50, 2238)),
          ((516, 560, 0.25, "isotropic", 1.0, True, True, 2.0), (126, 474, 72230)),
          ((516, 560, 0.1, "display", 2.0, False, True, 2.0), (194, 212, 28920))]
# ("shaped", 0.25) was (18, 48, 1.25, 1106) before r0 covered the fovea at alpha > 1 (issue 31 item 5:
# foveation/inset.annulus_r0), which costs the inset rays the buffer then gives up
QUEST3_PLANS = {("classic", 0.25): (37, 41, 1.0, 1114), ("classic", 0.1): (20, 22, 1.5, 440),
                ("shaped", 0.25): (17, 48, 1.25, 1112), ("shaped", 0.1): (10, 23, 1.0, 442),
                ("kfr", 0.25): (32, 34, 1.25, 1088)}


@pytest.mark.parametrize("args, expected", SOLVED)
def test_without_a_hidden_area_the_buffer_is_unchanged(args, expected):
    b = solve_buffer(*args)
    assert (b.w, b.h, b.rays) == expected


def test_a_headset_without_its_hidden_area_plans_as_before():
    r = Renderer(default_scene(), preset="quest3", width=64, device="cpu", notice=None, hidden_area=False)
    for (m, ratio), expected in QUEST3_PLANS.items():
        r.set_foveation(Foveation(ratio=ratio, **METHODS[m]))
        p = r.plan
        assert (p.cols, p.rows, p.alpha, p.planned_rays) == expected, (m, ratio)
        assert p.full_rays == 2 * r.width * r.height


def test_the_hidden_area_is_hashed_by_content_and_checked():
    m = np.zeros((2, 20, 16), bool)
    m[:, :3] = True
    a, b = HiddenArea(m), HiddenArea(m.copy())
    assert a == b and hash(a) == hash(b) and a.visible_pixels == 2 * 17 * 16
    m2 = m.copy()
    m2[1, 10, 10] = True
    assert HiddenArea(m2) != a
    m[0, 0, 0] = False  # the wrapper keeps its own copy
    assert a == b
    assert HiddenArea.from_display(np.concatenate(list(m2), axis=1), 16) == HiddenArea(m2)
    solve_buffer.cache_clear()
    solve_buffer(16, 20, 0.25, "isotropic", 1.0, True, True, 2.0, a)
    solve_buffer(16, 20, 0.25, "isotropic", 1.0, True, True, 2.0, b)
    assert solve_buffer.cache_info().hits == 1
    with pytest.raises(FovrayError, match="not usable"):
        FoveationPlan.make(Foveation(), 24, 20, 60.0, hidden=a)  # masks for another display
    with pytest.raises(FovrayError, match="not usable"):
        HiddenArea(np.zeros(5, bool))


def test_a_hidden_half_is_skipped_where_no_margin_reaches_past_it():
    W, H, w, h = 40, 30, 40, 60
    g = (W / 2, H / 2)
    m = np.zeros((H, W), bool)
    m[:, : W // 2] = True  # x < W / 2 hidden: a texel is traced iff its point + margin reaches x >= W / 2
    L = log_max_radius(W, H, g)
    u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    x, y = buffer_to_display(u, v, w, h, L, 1.0, g)
    margin = 2.0 * np.maximum(*texel_spacing(u, w, h, L, 1.0)) + 1.0
    on = (x > -margin) & (x < W + margin) & (y > -margin) & (y < H + margin)
    assert traced_rays(W, H, w, h, L, 1.0, g) == np.count_nonzero(on)
    assert traced_rays(W, H, w, h, L, 1.0, g, hidden=m) == np.count_nonzero(on & (x + margin >= W / 2))
    # the inset alone (no buffer columns): its visible pixels within the radius + INSET_MARGIN
    px, py = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    inside = (px - g[0]) ** 2 + (py - g[1]) ** 2 < (8.0 + INSET_MARGIN) ** 2
    assert traced_rays(W, H, 2, 2, L, 1.0, g, 0.0, 8.0, 2, hidden=m) == np.count_nonzero(inside & (px >= W / 2))


def test_the_clear_radius_shortcut_counts_the_same(quest3):
    W, H = quest3.width, quest3.height
    for m, e in zip(eye_masks(quest3), quest3.eyes_for()):
        g = e.centre_px
        cr = clear_radius(m, g)
        ys, xs = np.nonzero(m)
        assert 0 < cr <= np.min(np.hypot(xs + 0.5 - g[0], ys + 0.5 - g[1]))
        L = log_max_radius(W, H, g)
        layouts = ((40, 120, 1.0, np.log(12.0), 0), (60, 64, 2.0, 0.0, 9), (25, 300, 1.0, np.log(30.0), 0))
        for w, h, a, l0, c0 in layouts:
            args = (W, H, w, h, L, a, g, l0, 6.0, c0, 2.0, m)
            assert traced_rays(*args) == traced_rays(*args, clear_r=0.0) == traced_rays(*args, clear_r=cr)


@wp.kernel
def _visible(walk: TexelWalk, pts: wp.array(dtype=wp.vec3), eye: int, out: wp.array(dtype=wp.int32)):
    i = wp.tid()
    q = pts[i]
    p = wp.vec2(q[0], q[1])
    out[i] = int(texels.visible_at(walk, eye, p)) + 2 * int(texels.visible_near(walk, eye, p, q[2]))


def test_the_visibility_rules_agree_with_the_kernels():
    rng = np.random.default_rng(3)
    W, H = 24, 16
    masks = rng.random((2, H, W)) < 0.6
    walk = TexelWalk()
    walk.width, walk.height, walk.has_hidden = W, H, 1
    walk.hidden = wp.array(np.concatenate(list(masks), axis=1).astype(np.uint8), dtype=wp.uint8, device="cpu")
    # points on and off the display (clamped), with margins of a fraction of a pixel to several
    pts = np.stack([rng.uniform(-4, W + 4, 4000), rng.uniform(-4, H + 4, 4000), rng.uniform(0.2, 5.0, 4000)], 1)
    pts = pts.astype(np.float32)  # the kernels' precision, so both sides see the same points
    for eye in (0, 1):
        out = wp.zeros(len(pts), dtype=wp.int32, device="cpu")
        wp.launch(_visible, dim=len(pts), inputs=[walk, wp.array(pts, dtype=wp.vec3, device="cpu"), eye, out],
                  device="cpu")
        got = out.numpy()
        x, y, rr = (pts[:, k].astype(np.float64) for k in range(3))
        at, near = visible_at(masks[eye], x, y), visible_near(masks[eye], x, y, rr)
        assert np.mean((got & 1).astype(bool) == at) == 1.0
        assert np.mean((got >> 1).astype(bool) == near) > 0.998  # float32 rounding on pixel edges
        assert near.any() and not near.all() and (near & ~at).any()


def _with_hidden(triangles):
    from fovray.display.headset_file import headset_from_json, load_headset

    d = load_headset("quest3").to_json()
    for e in ("left", "right"):
        d["eyes"][e]["hidden_area"]["triangles"] = triangles
    return headset_from_json(d)


def test_a_hidden_area_that_hides_everything_is_refused_not_divided_by():
    everything = [[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]]
    with pytest.raises(FovrayError, match="whole 32x35 target is not usable"):
        Renderer(default_scene(), preset=_with_hidden(everything), width=32, device="cpu", notice=None)


@pytest.mark.parametrize("n,size,match", [(8193, 0.001, "8193 triangles"), (200, 0.4, "cover the target 64.0 times")])
def test_a_hidden_area_that_would_take_long_to_rasterise_is_refused(n, size, match):
    """Real meshes: hundreds of thin border triangles. A hostile file of many or overlapping large
    ones would keep the rasteriser busy for minutes at a headset's size."""
    tri = [[0.1, 0.1], [0.1 + size, 0.1], [0.1, 0.1 + 2 * size]]
    with pytest.raises(FovrayError, match=match):
        _with_hidden([tri] * n)
