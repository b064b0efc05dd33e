"""The path tracer's BSDF: glTF 2.0 metallic-roughness (the spec's appendix B), on the device.

    f(v, l) = (1 - F) (1 - metallic) base / pi  +  F D(h) V(v, l)
    F       = F0 + (F90 - F0) (1 - |v.h|)^5,  F0 = mix(0.04 s, base, metallic), F90 = mix(s, 1, metallic)
    D       = GGX (Trowbridge-Reitz), alpha = roughness^2
    V       = G2 / (4 |n.v| |n.l|), Smith's height-correlated masking-shadowing (Heitz 2014)

(Schlick, per channel; s is KHR_materials_specular's specularFactor, 1 by default: s = 0 makes a
dielectric purely Lambertian, base / pi, as Mitsuba's `diffuse` BSDF.)
This is the appendix's `mix(fresnel_mix(diffuse, specular), conductor_fresnel(base, specular),
metallic)` with one Schlick term whose F0 is mixed by metallic: what its sample implementation
computes. It is single scattering: a rough metal loses the energy of its microfacets'
inter-reflections (the furnace test measures the loss against the numpy twin's quadrature).

Sampling: one of two lobes, chosen with the probability the specular lobe's Fresnel weight at n.v
takes of both lobes' weights: GGX's visible normals (Dupuy & Benyoub 2023, spherical caps) or
the cosine hemisphere. pdf() is the mixture of both lobes' densities (one-sample MIS), so the
weight f cos / pdf stays bounded whichever lobe drew the direction. All vectors are world space,
unit, pointing away from the surface; `u` holds three uniforms (lobe, and the lobe's two).
bsdf_np.py holds the numpy twins (tests/render/test_bsdf.py keeps them in agreement).
"""

from __future__ import annotations

import warp as wp

from ..display.transform import wp_luminance

MIN_ALPHA = 2.0e-3  # GGX alpha floor: a mirror's D is a delta the sampler cannot evaluate
DIELECTRIC_F0 = 0.04  # glTF's ior 1.5


@wp.func
def onb_tangent(n: wp.vec3):
    """A unit tangent of n (Duff et al. 2017, branch-free): with onb_bitangent, a right-handed frame."""
    s = wp.where(n[2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (s + n[2])
    b = n[0] * n[1] * a
    return wp.vec3(1.0 + s * n[0] * n[0] * a, s * b, -s * n[0])


@wp.func
def onb_bitangent(n: wp.vec3):
    s = wp.where(n[2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (s + n[2])
    b = n[0] * n[1] * a
    return wp.vec3(b, s + n[1] * n[1] * a, -n[1])


@wp.func
def ggx_alpha(roughness: float):
    return wp.max(roughness * roughness, MIN_ALPHA)


@wp.func
def ggx_d(nh: float, a2: float):
    d = nh * nh * (a2 - 1.0) + 1.0
    return a2 / (wp.pi * d * d)


@wp.func
def smith_g1(nv: float, a2: float):
    return 2.0 * nv / (nv + wp.sqrt(a2 + (1.0 - a2) * nv * nv))


@wp.func
def smith_v(nv: float, nl: float, a2: float):
    """Height-correlated G2 / (4 n.v n.l)."""
    gv = nl * wp.sqrt(nv * nv * (1.0 - a2) + a2)
    gl = nv * wp.sqrt(nl * nl * (1.0 - a2) + a2)
    return 0.5 / wp.max(gv + gl, 1.0e-12)


@wp.func
def fresnel(base: wp.vec3, metallic: float, specular: float, vh: float):
    """Schlick's Fresnel of the mixed layers: F0 = mix(0.04 s, base, metallic), F90 = mix(s, 1, metallic)."""
    k = wp.pow(wp.clamp(1.0 - wp.abs(vh), 0.0, 1.0), 5.0)
    f0 = wp.vec3(DIELECTRIC_F0 * specular) * (1.0 - metallic) + base * metallic
    f90 = specular * (1.0 - metallic) + metallic
    return f0 + (wp.vec3(f90) - f0) * k


@wp.func
def specular_probability(n: wp.vec3, v: wp.vec3, base: wp.vec3, metallic: float, specular: float):
    """The chance of drawing the GGX lobe: its Fresnel weight at n.v over both lobes' weights."""
    f = fresnel(base, metallic, specular, wp.max(wp.dot(n, v), 0.0))
    ls = wp_luminance(f)
    ld = wp_luminance(wp.cw_mul(wp.vec3(1.0) - f, base)) * (1.0 - metallic)
    if ls + ld <= 0.0:
        return 1.0
    return ls / (ls + ld)


@wp.func
def bsdf_eval(n: wp.vec3, v: wp.vec3, l: wp.vec3, base: wp.vec3, metallic: float, roughness: float, specular: float):
    """f(v, l) (no cosine); 0 below the surface on either side."""
    nv = wp.dot(n, v)
    nl = wp.dot(n, l)
    if nv <= 0.0 or nl <= 0.0:
        return wp.vec3(0.0)
    h = wp.normalize(v + l)
    a = ggx_alpha(roughness)
    a2 = a * a
    f = fresnel(base, metallic, specular, wp.dot(v, h))
    spec = f * (ggx_d(wp.max(wp.dot(n, h), 0.0), a2) * smith_v(nv, nl, a2))
    diffuse = wp.cw_mul(wp.vec3(1.0) - f, base) * ((1.0 - metallic) / wp.pi)
    return diffuse + spec


@wp.func
def bsdf_pdf(n: wp.vec3, v: wp.vec3, l: wp.vec3, base: wp.vec3, metallic: float, roughness: float, specular: float):
    """Solid-angle density of bsdf_sample drawing l."""
    nv = wp.dot(n, v)
    nl = wp.dot(n, l)
    if nv <= 0.0 or nl <= 0.0:
        return 0.0
    h = wp.normalize(v + l)
    a = ggx_alpha(roughness)
    a2 = a * a
    # visible normals: D_v(h) = G1(v) max(v.h, 0) D(h) / n.v, and dl/dh = 1 / (4 v.h)
    spec = smith_g1(nv, a2) * ggx_d(wp.max(wp.dot(n, h), 0.0), a2) / (4.0 * nv)
    ps = specular_probability(n, v, base, metallic, specular)
    return ps * spec + (1.0 - ps) * nl / wp.pi


@wp.func
def sample_vndf(n: wp.vec3, v: wp.vec3, alpha: float, u1: float, u2: float):
    """A microfacet normal from GGX's distribution of normals visible from v (Dupuy & Benyoub
    2023: a spherical cap in the stretched hemisphere)."""
    t = onb_tangent(n)
    b = onb_bitangent(n)
    vs = wp.normalize(wp.vec3(alpha * wp.dot(v, t), alpha * wp.dot(v, b), wp.dot(v, n)))
    phi = 2.0 * wp.pi * u1
    z = (1.0 - u2) * (1.0 + vs[2]) - vs[2]
    st = wp.sqrt(wp.clamp(1.0 - z * z, 0.0, 1.0))
    hs = wp.vec3(st * wp.cos(phi), st * wp.sin(phi), z) + vs
    hl = wp.normalize(wp.vec3(alpha * hs[0], alpha * hs[1], wp.max(hs[2], 0.0)))
    return hl[0] * t + hl[1] * b + hl[2] * n


@wp.func
def sample_cosine(n: wp.vec3, u1: float, u2: float):
    r = wp.sqrt(u1)
    phi = 2.0 * wp.pi * u2
    z = wp.sqrt(wp.max(1.0 - u1, 0.0))
    return r * wp.cos(phi) * onb_tangent(n) + r * wp.sin(phi) * onb_bitangent(n) + z * n


@wp.func
def bsdf_sample(n: wp.vec3, v: wp.vec3, base: wp.vec3, metallic: float, roughness: float, specular: float, u: wp.vec3):
    """A direction l drawn with density bsdf_pdf (it may fall below the surface: then pdf and f are 0)."""
    if u[0] < specular_probability(n, v, base, metallic, specular):
        h = sample_vndf(n, v, ggx_alpha(roughness), u[1], u[2])
        return 2.0 * wp.dot(v, h) * h - v
    return sample_cosine(n, u[1], u[2])
