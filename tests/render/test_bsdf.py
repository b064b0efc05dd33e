"""render/bsdf.py against its numpy twin (bsdf_np.py), and the twin against closed forms:
eval, pdf and sample agree; the pdf integrates to the upper hemisphere's share; the sampler's
quadrature equals a plain integral; a white GGX lobe never gains energy."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from fovray.render import bsdf, bsdf_np

N = 512


@wp.kernel
def bsdf_twin_kernel(n: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), l: wp.array(dtype=wp.vec3),
                     base: wp.array(dtype=wp.vec3), m: wp.array(dtype=wp.vec4), u: wp.array(dtype=wp.vec3),
                     f: wp.array(dtype=wp.vec3), pdf: wp.array(dtype=float), s: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    k = m[i]
    f[i] = bsdf.bsdf_eval(n[i], v[i], l[i], base[i], k[0], k[1], k[2])
    pdf[i] = bsdf.bsdf_pdf(n[i], v[i], l[i], base[i], k[0], k[1], k[2])
    s[i] = bsdf.bsdf_sample(n[i], v[i], base[i], k[0], k[1], k[2], u[i])


def _unit(rng, k):
    a = rng.normal(size=(k, 3))
    return a / np.linalg.norm(a, axis=1, keepdims=True)


def _inputs(seed=3):
    rng = np.random.default_rng(seed)
    n = _unit(rng, N)
    v, l = _unit(rng, N), _unit(rng, N)
    v = np.where((np.sum(v * n, 1) < 0)[:, None], -v, v)  # the view above the surface
    below = np.sum(l * n, 1) > 0
    below[N // 8:] = False
    l[below] *= -1.0
    l[: N // 8] = np.where((np.sum(l[: N // 8] * n[: N // 8], 1) > 0)[:, None], -l[: N // 8], l[: N // 8])
    # the first eighth of the light directions lie below the surface: f = pdf = 0 there
    base = rng.random((N, 3))
    metallic, rough, spec = rng.random(N), rng.uniform(0.05, 1.0, N), rng.choice([0.0, 0.5, 1.0], N)
    return n, v, l, base, metallic, rough, spec, rng.random((N, 3))


def test_eval_pdf_sample_agree_with_the_numpy_twin():
    n, v, l, base, met, rough, spec, u = _inputs()
    arrs = [wp.array(a.astype(np.float32), dtype=wp.vec3, device="cpu") for a in (n, v, l, base)]
    m = wp.array(np.stack([met, rough, spec, np.zeros(N)], 1).astype(np.float32), dtype=wp.vec4, device="cpu")
    uu = wp.array(u.astype(np.float32), dtype=wp.vec3, device="cpu")
    f, pdf, s = (wp.zeros(N, dtype=t, device="cpu") for t in (wp.vec3, float, wp.vec3))
    wp.launch(bsdf_twin_kernel, dim=N, inputs=[*arrs, m, uu, f, pdf, s], device="cpu")
    f_np = bsdf_np.bsdf_eval(n, v, l, base, met, rough, spec)
    pdf_np = bsdf_np.bsdf_pdf(n, v, l, base, met, rough, spec)
    s_np = bsdf_np.bsdf_sample(n, v, base, met, rough, spec, u)
    assert np.all(f_np[: N // 8] == 0) and np.all(pdf_np[: N // 8] == 0)
    np.testing.assert_allclose(f.numpy(), f_np, rtol=2e-3, atol=1e-5)
    np.testing.assert_allclose(pdf.numpy(), pdf_np, rtol=2e-3, atol=1e-5)
    np.testing.assert_allclose(s.numpy(), s_np, atol=2e-3)


@pytest.mark.parametrize("roughness", [0.3, 0.7, 1.0])
@pytest.mark.parametrize("metallic", [0.0, 1.0])
def test_sampler_quadrature_matches_a_plain_hemisphere_integral(roughness, metallic):
    """int f cos dl by the sampler's quadrature (f cos / pdf over its unit square) equals the
    midpoint rule in (cos theta, phi): sample, pdf and eval describe one distribution."""
    cos_v, base = 0.6, [0.9, 0.5, 0.2]
    k = 400
    mu, ph = [a.ravel() for a in np.meshgrid((np.arange(k) + 0.5) / k, (np.arange(k) + 0.5) / k * 2 * np.pi,
                                             indexing="ij")]
    s = np.sqrt(1 - mu * mu)
    ll = np.stack([s * np.cos(ph), s * np.sin(ph), mu], 1)
    m = len(mu)
    nn, v = np.broadcast_to([0, 0, 1.0], (m, 3)), np.broadcast_to([np.sqrt(1 - cos_v**2), 0, cos_v], (m, 3))
    args = (np.broadcast_to(base, (m, 3)), np.full(m, metallic), np.full(m, roughness), np.ones(m))
    plain = (bsdf_np.bsdf_eval(nn, v, ll, *args) * mu[:, None]).mean(0) * 2 * np.pi
    pdf_mass = bsdf_np.bsdf_pdf(nn, v, ll, *args).mean() * 2 * np.pi
    np.testing.assert_allclose(bsdf_np.directional_albedo(cos_v, base, metallic, roughness), plain, rtol=5e-3)
    assert 0.5 < pdf_mass <= 1.0 + 5e-3  # reflections below the horizon are lost, never gained


@pytest.mark.parametrize("roughness", [0.1, 0.25, 0.5, 0.75, 1.0])
def test_white_ggx_conserves_energy(roughness):
    """A white metal's single-scattering albedo is at most 1, and near 1 when smooth."""
    for cos_v in (0.1, 0.5, 0.9):
        e = bsdf_np.directional_albedo(cos_v, [1, 1, 1], 1.0, roughness)[0]
        assert e <= 1.0 + 1e-3
        if roughness <= 0.25:  # little is lost to the microfacets' shadowing, even at grazing views
            assert e > (0.97 if roughness <= 0.1 else 0.85)


def test_specular_zero_is_lambertian():
    e = bsdf_np.directional_albedo(0.3, [0.7, 0.4, 0.1], 0.0, 0.5, specular=0.0)
    np.testing.assert_allclose(e, [0.7, 0.4, 0.1], rtol=1e-9)
