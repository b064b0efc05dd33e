"""Headsets in the frame: asymmetric per-eye frusta land points where the angles say, mirrored
between the eyes; the hidden area is never traced and black; the gaze defaults to the lens centre."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from analytic_scenes import grey, make_scene, quad, renderer
from fovray.display.camera import HeadPose
from fovray.display.headset_file import SCHEMA, headset_from_json, load_headset
from fovray.render import Foveation
from fovray.scene import CameraSpec, Light

L, R, U, D = (math.radians(a) for a in (-50.0, 40.0, 45.0, -35.0))


def _headset(hidden=(), lens=None, ipd=0.0):
    def eye(sign, angles):
        return {"angles": dict(zip(("angleLeft", "angleRight", "angleUp", "angleDown"), angles)),
                "width": 80, "height": 64, "pose": {"position": [sign * ipd / 2, 0.0, 0.0], "orientation": [0, 0, 0, 1]},
                "hidden_area": {"convention": "target_y_down", "triangles": [list(map(list, t)) for t in hidden]},
                "lens_centre": lens, "k1": 0.0, "k2": 0.0}
    return headset_from_json({"schema": SCHEMA, "name": "test", "refresh_hz": [90.0], "nominal_hz": 90.0, "ipd": ipd,
                              "eyes": {"left": eye(-1, (L, R, U, D)), "right": eye(1, (-R, -L, U, D))}})


def _marker_scene(ax_deg, ay_deg, dist=10.0):
    """A dim wall and a small bright square at angles (ax, ay) from straight ahead."""
    wall = quad((0.0, 0.0, -dist - 1.0), (40.0, 0, 0), (0, 40.0, 0))
    cx, cy = dist * math.tan(math.radians(ax_deg)), dist * math.tan(math.radians(ay_deg))
    mark = quad((cx, cy, -dist), (0.05 * dist, 0, 0), (0, 0.05 * dist, 0))
    cam = CameraSpec(position=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0), vfov_deg=60.0)
    return make_scene([(*wall, 0), (*mark, 1)], [grey("wall", 0.05), grey("mark", 1.0)],
                      [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))], camera=cam)


def test_asymmetric_frusta_put_a_point_on_the_analytic_pixel_mirrored_between_the_eyes():
    hs = _headset()
    r = renderer(_marker_scene(10.0, 5.0), None, None, preset=hs)
    f = r.render()
    mat = f.aov("material")[..., 0]
    W = 80
    for k, e in enumerate(f.eyes):
        ys, xs = np.nonzero(mat[:, k * W:(k + 1) * W] == 1)
        x_expect = e.k.cx + e.k.fx * math.tan(math.radians(10.0))
        y_expect = e.k.cy - e.k.fy * math.tan(math.radians(5.0))
        assert abs(xs.mean() + 0.5 - x_expect) < 0.6 and abs(ys.mean() + 0.5 - y_expect) < 0.6
    # the mirror image of the point lands on the mirrored pixel of the other eye
    fm = renderer(_marker_scene(-10.0, 5.0), None, None, preset=hs).render().aov("material")[..., 0]
    left_of_original = np.nonzero(mat[:, :W] == 1)[1].mean() + 0.5
    right_of_mirror = np.nonzero(fm[:, W:] == 1)[1].mean() + 0.5
    assert abs(left_of_original - (W - right_of_mirror)) < 0.6


def test_the_default_gaze_is_the_lens_centre():
    f = renderer(_marker_scene(0, 0), None, None, preset=_headset()).render(fixate=None)
    for e, g in zip(f.eyes, f.gaze_px):
        assert g == pytest.approx((e.k.cx, e.k.cy))
    assert f.gaze_px[0][0] == pytest.approx(80 * math.tan(-L) / (math.tan(R) - math.tan(L)))
    f = renderer(_marker_scene(0, 0), None, None, preset=_headset(lens=[0.4, 0.45])).render()
    assert f.gaze_px[0] == pytest.approx((32.0, 28.8))


# the top-left corner triangle: x + y < 0.5 in normalised target coordinates
CORNER = (((0.0, 0.0), (0.5, 0.0), (0.0, 0.5)),)


@pytest.mark.parametrize("fov", [Foveation(enabled=False), Foveation(ratio=0.5, alpha=1.0, inset=False)])
def test_hidden_pixels_are_never_traced_and_are_black(fov):
    scene = _marker_scene(0.0, 0.0)
    plain = renderer(scene, None, None, preset=_headset(), foveation=fov)
    if fov.enabled:  # the same buffer: a ray budget's would shrink with the hidden area (test_budget_hidden)
        fov = dataclasses.replace(fov, buffer=(plain.plan.cols, plain.plan.rows))
    hidden = renderer(scene, None, None, preset=_headset(CORNER), foveation=fov)
    fh, fp = hidden.render(), plain.render()
    ys, xs = np.mgrid[0:64, 0:80]
    corner = (xs + 0.5) / 80 + (ys + 0.5) / 64 < 0.5
    assert hidden.hidden_pixels == 2 * corner.sum()
    assert np.all(fh.image[np.concatenate([corner, corner], axis=1)] == 0)
    assert np.array_equal(fh.image[~np.concatenate([corner, corner], axis=1)],
                          fp.image[~np.concatenate([corner, corner], axis=1)])
    if not fov.enabled:
        assert fh.rays["primary"] == fp.rays["primary"] - hidden.hidden_pixels
    else:
        assert fh.rays["primary"] < fp.rays["primary"]
    assert fh.sidecar()["foveation"]["hidden_area"]["pixels"] == hidden.hidden_pixels


def test_a_preset_with_one_size_keeps_its_aspect_and_angles():
    hs = load_headset("quest3")
    r = renderer(_marker_scene(0, 0), 64, None, preset="quest3")
    assert (r.width, r.height) == (64, round(64 * hs.left.height / hs.left.width))
    e = r.eyes_for(HeadPose(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0])))[0]
    a = hs.left.angles
    assert np.allclose(e.k.tangents, np.tan([a.angle_left, a.angle_right, a.angle_up, a.angle_down]))


def test_a_canted_headset_turns_each_eye_outwards():
    r = renderer(_marker_scene(0, 0), 32, None, preset="index", hidden_area=False)
    head = HeadPose(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]))
    left, right = r.eyes_for(head)
    assert left.forward[0] < 0 < right.forward[0]
    assert math.degrees(math.acos(left.forward @ right.forward)) == pytest.approx(10.0, abs=0.2)


def test_the_mar_fit_sees_a_headsets_own_pixel_angles():
    from fovray.foveation.acuity import sampling_violation
    from fovray.display.pinhole import Intrinsics

    # a centred frustum given as intrinsics is the vfov model exactly
    k = Intrinsics.symmetric(90.0, 96, 80)
    a = sampling_violation(96, 80, 90.0, 0.25, 1.5, (48, 40))
    b = sampling_violation(96, 80, 90.0, 0.25, 1.5, (48, 40), intrinsics=k)
    assert a == pytest.approx(b, rel=1e-12)
    # an asymmetric one is not: its pixels subtend other angles
    hs = _headset()
    ka = hs.left.intrinsics()
    c = sampling_violation(80, 64, 80.0, 0.25, 1.5, (ka.cx, ka.cy), intrinsics=ka)
    d = sampling_violation(80, 64, 80.0, 0.25, 1.5, (ka.cx, ka.cy))
    assert c != pytest.approx(d, rel=1e-3)
    r = renderer(_marker_scene(0, 0), None, None, preset=hs, foveation=Foveation())
    assert r.plan.mar_fit is not None
