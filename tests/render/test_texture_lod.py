"""Texture level of detail: the mip chain is the box average, the ray cone picks the analytic
level, and a minified checker in the periphery stops aliasing (closer to a supersampled truth)."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from analytic_scenes import checker_texture, make_scene, quad, renderer
from fovray.render import Foveation
from fovray.render.textures import mip_chain, texture_lod, uv_density, wp_texture_lod
from fovray.scene import CameraSpec, Light, Material


def test_each_mip_level_is_the_box_average_of_the_one_above():
    rng = np.random.default_rng(0)
    t = rng.random((12, 10, 4)).astype(np.float32)
    chain = mip_chain(t)
    assert [lv.shape[:2] for lv in chain] == [(12, 10), (6, 5), (3, 3), (2, 2), (1, 1)]
    np.testing.assert_allclose(chain[1][2, 3], t[4:6, 6:8].mean(axis=(0, 1)), rtol=1e-6)
    # an odd level repeats its last column: level 2's last column averages level 1's column 4 twice
    np.testing.assert_allclose(chain[2][0, 2], chain[1][0:2, 4].mean(axis=0), rtol=1e-6)
    one_texel_checker = checker_texture(16, lo=0.1, hi=0.9)  # cells of one texel
    level1 = mip_chain(one_texel_checker)[1]
    np.testing.assert_allclose(level1, np.broadcast_to(one_texel_checker.mean(axis=(0, 1)), level1.shape), atol=1e-5)


@wp.kernel
def _lod(args: wp.array(dtype=wp.vec4), size: wp.vec2i, out: wp.array(dtype=float)):
    i = wp.tid()
    a = args[i]
    out[i] = wp_texture_lod(a[0], a[1], a[2], a[3], size[0], size[1])


def test_the_ray_cone_level_matches_the_analytic_footprint_and_its_twin():
    # a 2 m wide quad carrying a 256 x 256 texture once: 128 texels per metre; a cone of 1 mrad at
    # 8 m, head-on, covers 8 mm = 1.024 texels: level log2(1.024); at 60 deg incidence twice as long
    v, i, uv = quad((0, 0, -8.0), (1.0, 0, 0), (0, 1.0, 0))
    d = uv_density(v, i, uv)
    np.testing.assert_allclose(d, 0.5, rtol=1e-6)
    assert math.isclose(texture_lod(8.0, 1e-3, 1.0, 0.5, 256, 256), math.log2(1.024), rel_tol=1e-9)
    assert math.isclose(texture_lod(8.0, 1e-3, 0.5, 0.5, 256, 256), math.log2(2.048), rel_tol=1e-9)
    args = np.array([[8.0, 1e-3, 1.0, 0.5], [8.0, 1e-3, -0.5, 0.5], [30.0, 4e-3, 0.2, 0.5], [1.0, 1e-4, 1.0, 0.5]])
    out = wp.zeros(4, dtype=float, device="cpu")
    wp.launch(_lod, dim=4, device="cpu", inputs=[wp.array(args, dtype=wp.vec4, device="cpu"), wp.vec2i(256, 256), out])
    np.testing.assert_allclose(out.numpy(), [texture_lod(*a, 256, 256) for a in args], rtol=1e-5)


def _floor():
    v, i, uv = quad((0.0, -1.0, -30.0), (30.0, 0, 0), (0, 0, -30.0))
    cam = CameraSpec(position=(0.0, 0.0, 0.0), target=(0.0, -0.15, -1.0), up=(0.0, 1.0, 0.0), vfov_deg=60.0)
    return make_scene([(v, i, uv * 40.0, 0)], [Material("checker", (1, 1, 1, 1), texture=0)],
                      [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, -1.0, 0.0))], camera=cam,
                      textures=[checker_texture(8)])


def test_a_minified_checker_in_the_periphery_aliases_less_with_lod():
    s = _floor()
    truth = renderer(s, 96, 72, spp=64).render().image.astype(float)
    fov = Foveation(ratio=0.25, alpha=1.0, blur=0.0)
    with_lod = renderer(s, 96, 72, foveation=fov).render().image.astype(float)
    without = renderer(s, 96, 72, foveation=fov, texture_lod=False).render().image.astype(float)
    far = np.zeros((72, 192), bool)
    far[20:36] = True  # the receding floor towards the horizon, both eyes
    e_lod, e_plain = np.abs(with_lod - truth)[far].mean(), np.abs(without - truth)[far].mean()
    assert e_lod < 0.8 * e_plain, (e_lod, e_plain)


def test_magnified_textures_are_unchanged_by_lod():
    v, i, uv = quad((0.0, 0.0, -2.0), (1.0, 0, 0), (0, 1.0, 0))
    s = make_scene([(v, i, uv, 0)], [Material("checker", (1, 1, 1, 1), texture=0)],
                   [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))], textures=[checker_texture(4)])
    a = renderer(s, 48, 32).render().image
    b = renderer(s, 48, 32, texture_lod=False).render().image
    assert np.array_equal(a, b)
