"""The pinhole module: symmetric and asymmetric (XrFovf) intrinsics, its numpy maps and their Warp twins."""

from __future__ import annotations

import math

import numpy as np
import pytest
import warp as wp

from fovray.display import pinhole
from fovray.errors import FovrayError
from fovray.display.pinhole import Intrinsics


def test_symmetric_intrinsics_put_the_axis_at_the_centre_with_square_pixels():
    k = Intrinsics.symmetric(90.0, 200, 100)
    assert (k.cx, k.cy) == (100.0, 50.0) and k.fx == k.fy == pytest.approx(50.0)
    assert k.vfov_deg == pytest.approx(90.0) and k.hfov_deg == pytest.approx(2 * math.degrees(math.atan(2.0)))


def test_an_asymmetric_fov_maps_its_edges_and_axis_to_the_known_pixels():
    # Quest 2-like left eye: -52/+45 deg horizontally, -50/+48 vertically
    L, R, U, D = (math.radians(a) for a in (-52.0, 45.0, 48.0, -50.0))
    k = Intrinsics.from_fov(L, R, U, D, 2352, 2368)
    x, y = pinhole.tangent_to_pixel(np.tan([L, R, 0.0]), np.tan([U, D, 0.0]), k)
    assert np.allclose(x, [0.0, 2352.0, k.cx]) and np.allclose(y, [0.0, 2368.0, k.cy])
    assert k.cx == pytest.approx(2352 * math.tan(-L) / (math.tan(R) - math.tan(L)))
    assert np.allclose(k.tangents, np.tan([L, R, U, D]))
    # a point 10 deg right of the axis and 5 deg up, 3 m ahead of an eye looking down -z
    p = np.array([3 * math.tan(math.radians(10)), 3 * math.tan(math.radians(5)), -3.0])
    px, py, z = pinhole.project(p, k, np.zeros(3), np.array([0, 0, -1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    assert z == pytest.approx(3.0)
    assert px == pytest.approx(k.cx + k.fx * math.tan(math.radians(10)))
    assert py == pytest.approx(k.cy - k.fy * math.tan(math.radians(5)))


@pytest.mark.parametrize("bad", [(0.5, -0.5, 0.5, -0.5), (-0.5, 0.5, -0.5, 0.5), (-1.6, 0.5, 0.5, -0.5),
                                 (float("nan"), 0.5, 0.5, -0.5)])
def test_unusable_fovs_are_refused_with_one_line(bad):
    with pytest.raises(FovrayError, match="is not usable: allowed"):
        Intrinsics.from_fov(*bad, 64, 64)


@wp.kernel
def _twins(xy: wp.array(dtype=wp.vec2), k: wp.vec4, frame: wp.array(dtype=wp.vec3), fk: wp.vec4,
           dirs: wp.array(dtype=wp.vec3), proj: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    d = pinhole.wp_world_direction(xy[i][0], xy[i][1], k[0], k[1], k[2], k[3], frame[0], frame[1], frame[2])
    dirs[i] = d
    proj[i] = pinhole.wp_project(frame[3] + 2.5 * d, frame[3], frame[0], frame[1], frame[2], fk[0], fk[1], fk[2], fk[3])


def test_the_warp_twins_agree_with_numpy():
    wp.init()
    k = Intrinsics.from_fov(-0.9, 0.7, 0.8, -0.85, 64, 48)
    forward, right, up, origin = np.array([0, 0, -1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0.3, 1.2, 2.0])
    rng = np.random.default_rng(1)
    xy = rng.uniform([0, 0], [64, 48], size=(200, 2))
    dirs = wp.zeros(200, dtype=wp.vec3, device="cpu")
    proj = wp.zeros(200, dtype=wp.vec3, device="cpu")
    wp.launch(_twins, dim=200, device="cpu",
              inputs=[wp.array(xy, dtype=wp.vec2, device="cpu"), wp.vec4(k.cx, k.cy, 1 / k.fx, 1 / k.fy),
                      wp.array(np.stack([forward, right, up, origin]), dtype=wp.vec3, device="cpu"),
                      wp.vec4(k.cx, k.cy, k.fx, k.fy), dirs, proj])
    ref = pinhole.world_directions(xy[:, 0], xy[:, 1], k, forward, right, up)
    assert np.allclose(dirs.numpy(), ref, atol=1e-6)
    assert np.allclose(proj.numpy()[:, :2], xy, atol=2e-3)
