"""The path tracer against closed forms (CPU, tiny sizes): the furnace, a white GGX furnace
against the BSDF's quadrature, a point light's inverse-square law (and direct mode's factor pi),
and light sampling, BSDF sampling and MIS agreeing on an emissive quad."""

from __future__ import annotations

import numpy as np
import pytest

from fovray.render.bsdf_np import directional_albedo
from fovray.render.path_scene import STRATEGIES
from fovray.scene import Light, Material
from path_scenes import HEAD, make_scene, path_renderer, quad, sphere_scene, uniform_environment


def _inner(mask):
    """Pixels whose four neighbours are also on the object (no partly covered edge pixels)."""
    m = mask.copy()
    m[1:-1, 1:-1] = mask[1:-1, 1:-1] & mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
    m[0], m[-1], m[:, 0], m[:, -1] = False, False, False, False
    return m


def _render(scene, size=16, frames=1, **kw):
    """(colour, covered, last frame): the mean of `frames` frames of one sample, each through the
    pixel centres (no jitter: the expected values hold at the centre's hit) with its own path
    samples (the frame's sample index)."""
    kw.setdefault("ipd", 0.0)  # both eyes at the origin: the expected values need one eye point
    r = path_renderer(scene, size, **kw)
    c = 0.0
    for _ in range(frames):
        f = r.render()
        c = c + f.aov("color")
    return c / frames, f.aov("material")[..., 0] >= 0, f


@pytest.mark.parametrize("rho", [0.5, 1.0])
def test_furnace_lambertian_sphere_reads_its_albedo(rho):
    s = sphere_scene(Material("white", (rho, rho, rho, 1.0), specular=0.0), uniform_environment(1.0))
    c, on, _ = _render(s, frames=32, bounces=2)
    inner = _inner(on)
    assert inner.sum() > 50
    assert abs(c[inner].mean() / rho - 1.0) < 0.01
    assert np.abs(c[inner] / rho - 1.0).max() < 0.25  # each pixel: 32 samples
    np.testing.assert_allclose(c[~on].mean(0), 1.0, atol=0.02)  # the environment, seen past the sphere


@pytest.mark.parametrize("roughness", [0.1, 0.5, 1.0])
def test_white_ggx_furnace_matches_the_quadrature(roughness):
    """A white metal sphere in a uniform environment of 1 reads its directional albedo at each
    pixel's view angle: at most 1, and what single scattering allows."""
    s = sphere_scene(Material("metal", (1.0, 1.0, 1.0, 1.0), metallic=1.0, roughness=roughness),
                     uniform_environment(1.0))
    c, on, f = _render(s, frames=32, bounces=0)
    inner = _inner(on)
    n, p = f.aov("normal")[inner], f.aov("position")[inner]
    mu = np.clip(np.sum(n * -p / np.linalg.norm(p, axis=1, keepdims=True), 1), 0.0, 1.0)
    expected = np.array([directional_albedo(m, [1, 1, 1], 1.0, roughness, n=64)[0] for m in mu])
    assert expected.max() <= 1.0 + 1e-3
    assert abs(c[inner][:, 0].mean() / expected.mean() - 1.0) < 0.02
    assert c[inner].mean() <= 1.0 + 0.01


def _plane_scene(z: float, light_pos, intensity: float, rho: float):
    v, i, uv = quad((0.0, 0.0, z), (4.0, 0.0, 0.0), (0.0, 4.0, 0.0))  # faces +Z: the camera
    mats = [Material("lambert", (rho, rho, rho, 1.0), specular=0.0)]
    return make_scene([(v, i, uv, 0)], mats, [Light("point", (intensity,) * 3, position=light_pos)], camera=HEAD)


@pytest.mark.parametrize("z", [-2.0, -4.0])
def test_point_light_inverse_square_law(z):
    """L = rho / pi * I cos / d^2 on a plane, exactly (direct light only: no randomness)."""
    light, rho, inten = (0.3, 0.2, 0.0), 0.6, 5.0
    s = _plane_scene(z, light, inten, rho)
    c, on, f = _render(s, size=12, bounces=0)
    assert on.all()
    p = f.aov("position").reshape(-1, 3)
    to = np.asarray(light) - p
    d2 = np.sum(to * to, 1)
    expected = rho / np.pi * inten * (to[:, 2] / np.sqrt(d2)) / d2
    np.testing.assert_allclose(c.reshape(-1, 3)[:, 0], expected, rtol=2e-4)
    # direct mode's Lambert term has no 1/pi: the same light looks pi times brighter there
    from analytic_scenes import renderer

    direct = renderer(s, 12, 12, ipd=0.0, ambient=0.0).render().aov("color")
    np.testing.assert_allclose(direct, np.pi * c, rtol=2e-4)


def _emitter_scene():
    """A grey floor lit by a small emissive quad above it, seen obliquely."""
    floor = quad((0.0, -1.0, -3.0), (3.0, 0.0, 0.0), (0.0, 0.0, -3.0))  # faces +Y
    lamp = quad((0.0, 0.5, -3.0), (0.4, 0.0, 0.0), (0.0, 0.0, 0.4))  # faces -Y, towards the floor
    mats = [Material("floor", (0.7, 0.7, 0.7, 1.0), roughness=0.5),
            Material("lamp", (0.0, 0.0, 0.0, 1.0), specular=0.0, emissive=(6.0, 6.0, 6.0))]
    return make_scene([(*floor, 0), (*lamp, 1)], mats, [], camera=HEAD)


def test_light_sampling_bsdf_sampling_and_mis_agree():
    s = _emitter_scene()
    r = path_renderer(s, 12, spp=256, bounces=1, ipd=0.0)
    means, floor = {}, None
    for name, k in STRATEGIES.items():
        r.dscene.path_scene().strategy = k
        f = r.render()
        if floor is None:  # one set of pixels for every strategy (the AOV is one sample's)
            floor = _inner(f.aov("material")[..., 0] == 0)
        means[name] = f.aov("color")[floor].mean()
    assert means["mis"] > 0.05
    for name in ("nee", "bsdf"):
        assert abs(means[name] / means["mis"] - 1.0) < 0.04, means


def test_path_mode_replaces_the_shade_pass_and_direct_mode_is_unchanged():
    from analytic_scenes import renderer

    s = _plane_scene(-2.0, (0.3, 0.2, 0.0), 5.0, 0.6)
    s.materials[0].specular = 1.0
    path = path_renderer(s, 12, bounces=0)
    assert path.pass_names == ("gbuffer", "path", "inverse")
    direct = renderer(s, 12, 12)
    assert direct.pass_names == ("gbuffer+shade", "inverse")
    unfused = renderer(s, 12, 12, fused=False)
    a, b = direct.render(), unfused.render()
    np.testing.assert_array_equal(a.image, b.image)
    assert path.render().rays["shadow"] > 0


@pytest.mark.parametrize("bounces", [0, 2, 8])
def test_inside_a_glowing_sphere_every_bounce_adds_rho_to_the_power(bounces):
    """Inside a closed sphere whose wall emits Le and reflects rho, a path of N bounces sees
    Le (1 + rho + ... + rho^(N + 1)): emitter sampling, MIS and (past two bounces) Russian
    roulette, against the geometric series."""
    from path_scenes import icosphere

    rho, le = 0.6, 0.5
    v, i, uv = icosphere((0.0, 0.0, 0.0), 1.0, 1)
    mat = Material("wall", (rho, rho, rho, 1.0), specular=0.0, emissive=(le, le, le))
    s = make_scene([(v, i, uv, 0)], [mat], [], camera=HEAD)
    c, on, _ = _render(s, size=8, frames=48, bounces=bounces)
    assert on.all()
    expected = le * sum(rho**k for k in range(bounces + 2))
    assert abs(c.mean() / expected - 1.0) < 0.02, (c.mean(), expected)


def test_inside_a_sphere_lit_by_a_point_light_the_last_bounce_traces_no_ray():
    """A closed sphere of albedo rho lit by a point light I at its centre reads
    (rho I / (pi R^2)) (1 + rho + rho^2) at 2 bounces: every wall point sees the same irradiance
    and every other point alike. With no emitter and no sky the last vertex's BSDF ray could only
    find darkness, so each path traces 3 shadow rays and 2 bounce rays, not 3."""
    from path_scenes import icosphere

    rho, intensity, radius = 0.6, 2.0, 1.0
    v, i, uv = icosphere((0.0, 0.0, 0.0), radius, 3)
    mat = Material("wall", (rho, rho, rho, 1.0), specular=0.0)
    s = make_scene([(v, i, uv, 0)], [mat], [Light("point", (intensity,) * 3, position=(0.0, 0.0, 0.0))], camera=HEAD)
    c, on, f = _render(s, size=8, frames=32, bounces=2)
    assert on.all()
    expected = rho * intensity / (np.pi * radius**2) * (1.0 + rho + rho**2)
    assert abs(c.mean() / expected - 1.0) < 0.03, (c.mean(), expected)
    assert f.rays["shadow"] == 5 * f.rays["primary"]
