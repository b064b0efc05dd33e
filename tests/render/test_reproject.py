"""Reprojection into last frame's log-polar buffer (render/reproject.py): the Warp function
against its numpy twin, and closed forms: a still eye and gaze give every texel its own centre, a
pure gaze shift of a still head lands where the previous map puts the texel's display point."""

from __future__ import annotations

import math

import numpy as np
import pytest
import warp as wp

from analytic_scenes import renderer
from fovray.foveation import display_to_buffer
from fovray.render import Foveation
from fovray.render.reproject import map_record, reproject, texel_points, texel_rays, wp_reproject
from fovray.render.structs import EyeCamera, MapParams, map_params
from fovray.scene import default_scene


@wp.kernel
def _reproject_points(points: wp.array(dtype=wp.vec3), pe: wp.array(dtype=EyeCamera), m: MapParams, mode: int,
                      out: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    out[i] = wp_reproject(points[i], pe[0], m, mode)


def _eye_records(foveation, gaze, head=None, width=64, height=48):
    r = renderer(default_scene(), width, height, foveation=foveation)
    f = r.render(gaze=gaze, head=head)
    return r, f.eye_params.numpy().copy()  # on the CPU a view of the live array


def _warp(points, rec, plan, logpolar=True):
    pe = wp.array(np.array([rec]), dtype=EyeCamera, device="cpu")
    pts = wp.array(np.asarray(points, np.float32), dtype=wp.vec3, device="cpu")
    out = wp.zeros(len(points), dtype=wp.vec3, device="cpu")
    wp.launch(_reproject_points, dim=len(points), inputs=[pts, pe, map_params(plan), int(logpolar), out], device="cpu")
    return out.numpy().astype(np.float64)


@pytest.mark.parametrize("fov", [Foveation(), Foveation(ratio=0.5, alpha=2.0), Foveation(map="classic", inset=False),
                                 Foveation(lens="dk1")])
def test_the_kernels_reprojection_agrees_with_its_numpy_twin(fov):
    r, recs = _eye_records(fov, (0.4, 0.6))
    m = map_record(r.plan)
    rng = np.random.default_rng(1)
    pts = rng.uniform([-3, -2, -6], [3, 2, 1], size=(400, 3))
    for rec in recs:
        u, v, ok = reproject(pts, rec, m)
        got = _warp(pts, rec, r.plan)
        assert ok.sum() > 100 and (~ok).sum() > 0  # points behind, and inside r0, are refused
        np.testing.assert_array_equal(got[:, 2] > 0.5, ok)
        np.testing.assert_allclose(got[ok, 0], u[ok], atol=2e-3, rtol=1e-4)
        dv = (got[ok, 1] - v[ok] + 0.5 * m["bh"]) % m["bh"] - 0.5 * m["bh"]  # theta wraps
        np.testing.assert_allclose(dv, 0.0, atol=2e-3)
    u, v, ok = reproject(pts, recs[0], m, logpolar=False)
    got = _warp(pts, recs[0], r.plan, logpolar=False)
    np.testing.assert_array_equal(got[:, 2] > 0.5, ok)
    np.testing.assert_allclose(got[ok, :2], np.stack([u[ok], v[ok]], 1), atol=2e-3)


@pytest.mark.parametrize("alpha", [1.0, 2.5])
def test_a_still_eye_and_gaze_give_each_texel_its_own_centre(alpha):
    r, recs = _eye_records(Foveation(alpha=alpha, ratio=0.5), (0.45, 0.55))
    rec = recs[1]
    cols, rows = r.plan.cols, r.plan.rows
    m = map_record(r.plan)
    x, y = texel_points(rec, m, cols, rows)
    depth = np.random.default_rng(2).uniform(0.5, 20.0, size=x.shape)
    pts = rec["origin"] + depth[..., None] * texel_rays(rec, x, y)
    u, v, ok = reproject(pts.reshape(-1, 3), rec, m)
    front = ok.reshape(rows, cols)
    assert front.mean() > 0.9
    uu, vv = np.meshgrid(np.arange(cols) + 0.5, np.arange(rows) + 0.5)
    np.testing.assert_allclose(u.reshape(rows, cols)[front], uu[front], atol=1e-4)
    np.testing.assert_allclose(v.reshape(rows, cols)[front], vv[front], atol=1e-4)
    got = _warp(pts.reshape(-1, 3), rec, r.plan)
    np.testing.assert_allclose(got[ok.ravel(), 0], uu.ravel()[ok.ravel()], atol=2e-3)


def test_a_pure_gaze_shift_of_a_still_head_lands_where_the_previous_map_says():
    fov = Foveation(ratio=0.5, alpha=1.5)
    r, before = _eye_records(fov, (0.3, 0.5))
    after = r.render(gaze=(0.7, 0.35)).eye_params.numpy().copy()  # a saccade: the grid moved with the gaze
    m = map_record(r.plan)
    for now, prev in zip(after, before):
        x, y = texel_points(now, m, r.plan.cols, r.plan.rows, jitter=(0.2, -0.3))
        pts = now["origin"] + 3.0 * texel_rays(now, x, y)
        u, v, ok = reproject(pts.reshape(-1, 3), prev, m)
        want_u, want_v = display_to_buffer(x.ravel(), y.ravel(), m["bw"], m["bh"], prev["L"], m["alpha"],
                                           prev["gaze"], prev["log_r0"])
        inside = np.hypot(x.ravel() - prev["gaze"][0], y.ravel() - prev["gaze"][1]) > math.exp(prev["log_r0"]) + 1e-6
        np.testing.assert_array_equal(ok, inside)  # nearer the old gaze it was the inset's
        np.testing.assert_allclose(u[ok], want_u[ok], atol=1e-4)
        np.testing.assert_allclose(v[ok], want_v[ok], atol=1e-4)
        # and the previous texel is not this one: the map moved
        assert np.abs(u[ok] - (np.arange(r.plan.cols) + 0.7)[None].repeat(r.plan.rows, 0).ravel()[ok]).max() > 1.0
