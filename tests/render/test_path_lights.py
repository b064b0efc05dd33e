"""The path tracer's lights against closed forms: a spot light's glTF cone, a directional light,
an emitter seen directly, and an equirectangular environment map (importance-sampled by its
luminance) lighting a Lambertian sphere as the map's irradiance integral says."""

from __future__ import annotations

import math

import numpy as np

from fovray.render.path_scene import STRATEGIES, env_direction, env_frame
from fovray.scene import Environment, Light, Material
from path_scenes import HEAD, make_scene, path_renderer, quad, sphere_scene


def _plane(lights, z=-2.0, rho=0.5, emissive=(0.0, 0.0, 0.0)):
    v, i, uv = quad((0.0, 0.0, z), (4.0, 0.0, 0.0), (0.0, 4.0, 0.0))  # faces +Z: the camera
    mats = [Material("lambert", (rho, rho, rho, 1.0), specular=0.0, emissive=emissive)]
    return make_scene([(v, i, uv, 0)], mats, lights, camera=HEAD)


def _frame(scene, size=12, **kw):
    return path_renderer(scene, size, ipd=0.0, bounces=0, **kw).render()


def test_spot_light_cone_is_direct_modes_glTF_falloff():
    """KHR_lights_punctual's sample falloff, saturate(cos * scale + offset)^2, as the direct pass."""
    inner, outer = math.radians(10.0), math.radians(25.0)
    pos, axis = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0])
    s = _plane([Light("spot", (3.0, 3.0, 3.0), position=tuple(pos), direction=tuple(axis), inner_cone=inner,
                      outer_cone=outer)])
    r = path_renderer(s, 12, ipd=0.0, bounces=0)
    f = r.render()
    p = f.aov("position").reshape(-1, 3)
    # the shadow ray's origin: off the plane by the renderer's offset (the cone's edge is steep)
    p = p + (r.eps * (np.abs(p).max(1) + f.aov("depth").reshape(-1)) + r.eps_floor)[:, None] * [0.0, 0.0, 1.0]
    to = pos - p
    d = np.linalg.norm(to, axis=1)
    cd = np.sum(-to / d[:, None] * axis, 1)
    t = np.clip((cd - math.cos(outer)) / (math.cos(inner) - math.cos(outer)), 0.0, 1.0)
    expected = 0.5 / np.pi * 3.0 * (t * t) * (to[:, 2] / d) / d**2
    got = f.aov("color").reshape(-1, 3)[:, 0]
    np.testing.assert_allclose(got, expected, rtol=2e-4, atol=1e-7)
    assert (expected == 0).any() and (t == 1).any()  # the view spans the cone's edge and its core


def test_directional_light_is_irradiance():
    d = np.array([0.3, -0.2, -1.0])
    d /= np.linalg.norm(d)
    s = _plane([Light("directional", (2.0, 2.0, 2.0), direction=tuple(d))])
    got = _frame(s).aov("color")
    np.testing.assert_allclose(got, 0.5 / np.pi * 2.0 * -d[2], rtol=2e-4)


def test_an_emitter_seen_directly_shows_its_radiance():
    s = _plane([], rho=0.0, emissive=(3.0, 2.0, 1.0))
    np.testing.assert_allclose(_frame(s).aov("color").reshape(-1, 3), np.tile([3.0, 2.0, 1.0], (288, 1)), rtol=1e-6)


def _sky(h=16, w=32):
    """A smooth, strongly non-uniform map: a bright lobe towards +X and up, a dim floor."""
    frame = env_frame((0.0, 1.0, 0.0))
    v, u = np.meshgrid((np.arange(h) + 0.5) / h, (np.arange(w) + 0.5) / w, indexing="ij")
    d = env_direction(np.stack([u, v], -1), frame)
    lobe = np.exp(4.0 * (d @ (np.array([1.0, 1.0, 0.3]) / np.linalg.norm([1.0, 1.0, 0.3])) - 1.0))
    return (0.1 + 4.0 * lobe)[..., None] * np.array([1.0, 0.8, 0.6]), frame


def _irradiance(sky, frame, normals, sub=4):
    """E(n) = int L max(n.w, 0) dw over the piecewise-constant map, each pixel subdivided."""
    h, w = sky.shape[:2]
    v, u = np.meshgrid((np.arange(h * sub) + 0.5) / (h * sub), (np.arange(w * sub) + 0.5) / (w * sub), indexing="ij")
    d = env_direction(np.stack([u, v], -1), frame).reshape(-1, 3)
    L = sky.repeat(sub, 0).repeat(sub, 1).reshape(-1, 3)
    dw = (2 * np.pi / (w * sub)) * (np.pi / (h * sub)) * np.sin(np.pi * v).ravel()
    return np.maximum(normals @ d.T, 0.0) @ (L * dw[:, None])


def test_environment_map_lights_a_lambertian_sphere_as_its_irradiance_says():
    sky, frame = _sky()
    s = sphere_scene(Material("m", (0.6, 0.6, 0.6, 1.0), specular=0.0), Environment((1.0, 1.0, 1.0), sky.astype(np.float32)))
    r = path_renderer(s, 16, ipd=0.0, bounces=0)
    means = {}
    for name, k in STRATEGIES.items():
        r.dscene.path_scene().strategy = k
        c = 0.0
        for _ in range(24):
            f = r.render()
            c = c + f.aov("color")
        on = f.aov("material")[..., 0] >= 0
        means[name] = (c / 24)[on]
    expected = 0.6 / np.pi * _irradiance(sky, frame, f.aov("normal")[on])
    for name, got in means.items():
        ratio = got.mean(0) / expected.mean(0)
        np.testing.assert_allclose(ratio, 1.0, atol=0.03, err_msg=name)
    err_nee = np.abs(means["nee"] - expected).mean()
    err_bsdf = np.abs(means["bsdf"] - expected).mean()
    assert err_nee < err_bsdf  # the luminance CDFs find the bright lobe that cosine sampling misses


def _lit_plane_expected(f, light, inten, rho, normal):
    p = f.aov("position").reshape(-1, 3)
    to = np.asarray(light) - p
    d = np.linalg.norm(to, axis=1)
    return rho / np.pi * inten * np.maximum(to @ normal / d, 0.0) / d**2


def test_vertex_colours_and_a_normal_map_shade_the_hit():
    """COLOR_0 multiplies the base colour; a constant tangent-space normal map tilts the normal
    (tangent +X from the UVs, bitangent +Y: up the texture), exactly as the Lambert term says."""
    light, inten = (0.5, 0.4, 0.0), 4.0
    s = _plane([Light("point", (inten,) * 3, position=light)], rho=0.8)
    s.colors = np.tile(np.array([0.5, 1.0, 0.25, 1.0], np.float32), (len(s.vertices), 1))
    tilt = np.array([0.4, -0.3, 1.0])
    tilt /= np.linalg.norm(tilt)
    s.textures = [np.tile(np.append(0.5 + 0.5 * tilt, 1.0).astype(np.float32), (2, 2, 1))]
    s.materials[0].normal_texture = 0
    f = _frame(s)
    got = f.aov("color").reshape(-1, 3)
    expected = _lit_plane_expected(f, light, inten, 0.8, tilt)
    np.testing.assert_allclose(got / [0.5, 1.0, 0.25], np.stack([expected] * 3, 1), rtol=1e-3, atol=1e-7)


def test_metallic_roughness_texture_scales_the_factors():
    """A metallic factor of 1 under a texture whose B is 0 is a dielectric: with specular 0, Lambert."""
    light, inten = (0.5, 0.4, 0.0), 4.0
    s = _plane([Light("point", (inten,) * 3, position=light)], rho=0.8)
    s.textures = [np.tile(np.array([1.0, 1.0, 0.0, 1.0], np.float32), (2, 2, 1))]
    s.materials[0].metallic, s.materials[0].metallic_roughness_texture = 1.0, 0
    f = _frame(s)
    expected = _lit_plane_expected(f, light, inten, 0.8, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(f.aov("color").reshape(-1, 3)[:, 0], expected, rtol=1e-3)
