"""numpy twins of render/bsdf.py (same formulas, vectorised over rows of (N, 3) arrays), and the
quadrature of a BSDF's directional albedo that the furnace tests compare against."""

from __future__ import annotations

import numpy as np

from ..display.transform import luminance

MIN_ALPHA = 2.0e-3
DIELECTRIC_F0 = 0.04


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _normalize(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def onb(n):
    """(tangent, bitangent) of unit normals n (Duff et al. 2017), as bsdf.onb_tangent/onb_bitangent."""
    s = np.where(n[..., 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (s + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    t = np.stack([1.0 + s * n[..., 0] ** 2 * a, s * b, -s * n[..., 0]], axis=-1)
    bt = np.stack([b, s + n[..., 1] ** 2 * a, -n[..., 1]], axis=-1)
    return t, bt


def ggx_alpha(roughness):
    return np.maximum(np.asarray(roughness, float) ** 2, MIN_ALPHA)


def ggx_d(nh, a2):
    d = nh * nh * (a2 - 1.0) + 1.0
    return a2 / (np.pi * d * d)


def smith_g1(nv, a2):
    return 2.0 * nv / (nv + np.sqrt(a2 + (1.0 - a2) * nv * nv))


def smith_v(nv, nl, a2):
    gv = nl * np.sqrt(nv * nv * (1.0 - a2) + a2)
    gl = nv * np.sqrt(nl * nl * (1.0 - a2) + a2)
    return 0.5 / np.maximum(gv + gl, 1e-12)


def fresnel(base, metallic, specular, vh):
    k = (np.clip(1.0 - np.abs(vh), 0.0, 1.0) ** 5)[..., None]
    m = np.asarray(metallic, float)[..., None]
    s = np.asarray(specular, float)[..., None]
    f0 = DIELECTRIC_F0 * s * (1.0 - m) + base * m
    return f0 + (s * (1.0 - m) + m - f0) * k


def specular_probability(n, v, base, metallic, specular):
    f = fresnel(base, metallic, specular, np.maximum(_dot(n, v), 0.0))
    ls = luminance(f)
    ld = luminance((1.0 - f) * base) * (1.0 - np.asarray(metallic, float))
    tot = ls + ld
    return np.where(tot > 0.0, ls / np.where(tot > 0.0, tot, 1.0), 1.0)


def bsdf_eval(n, v, l, base, metallic, roughness, specular):
    """f(v, l) per row: (N, 3)."""
    nv, nl = _dot(n, v), _dot(n, l)
    ok = (nv > 0.0) & (nl > 0.0)
    h = _normalize(v + l)
    a2 = ggx_alpha(roughness) ** 2
    f = fresnel(base, metallic, specular, _dot(v, h))
    with np.errstate(invalid="ignore", divide="ignore"):
        spec = f * (ggx_d(np.maximum(_dot(n, h), 0.0), a2) * smith_v(nv, nl, a2))[..., None]
    diffuse = (1.0 - f) * base * ((1.0 - np.asarray(metallic, float)) / np.pi)[..., None]
    return np.where(ok[..., None], diffuse + spec, 0.0)


def bsdf_pdf(n, v, l, base, metallic, roughness, specular):
    nv, nl = _dot(n, v), _dot(n, l)
    ok = (nv > 0.0) & (nl > 0.0)
    h = _normalize(v + l)
    a2 = ggx_alpha(roughness) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        spec = smith_g1(nv, a2) * ggx_d(np.maximum(_dot(n, h), 0.0), a2) / (4.0 * nv)
    ps = specular_probability(n, v, base, metallic, specular)
    return np.where(ok, ps * spec + (1.0 - ps) * nl / np.pi, 0.0)


def sample_vndf(n, v, alpha, u1, u2):
    t, b = onb(n)
    alpha = np.broadcast_to(np.asarray(alpha, float), u1.shape)
    vs = _normalize(np.stack([alpha * _dot(v, t), alpha * _dot(v, b), _dot(v, n)], axis=-1))
    phi = 2.0 * np.pi * u1
    z = (1.0 - u2) * (1.0 + vs[..., 2]) - vs[..., 2]
    st = np.sqrt(np.clip(1.0 - z * z, 0.0, 1.0))
    hs = np.stack([st * np.cos(phi), st * np.sin(phi), z], axis=-1) + vs
    hl = _normalize(np.stack([alpha * hs[..., 0], alpha * hs[..., 1], np.maximum(hs[..., 2], 0.0)], axis=-1))
    return hl[..., :1] * t + hl[..., 1:2] * b + hl[..., 2:] * n


def sample_cosine(n, u1, u2):
    t, b = onb(n)
    r, phi = np.sqrt(u1), 2.0 * np.pi * u2
    z = np.sqrt(np.maximum(1.0 - u1, 0.0))
    return (r * np.cos(phi))[..., None] * t + (r * np.sin(phi))[..., None] * b + z[..., None] * n


def bsdf_sample(n, v, base, metallic, roughness, specular, u):
    """Directions drawn with density bsdf_pdf; u: (N, 3) uniforms."""
    spec = u[:, 0] < specular_probability(n, v, base, metallic, specular)
    h = sample_vndf(n, v, ggx_alpha(roughness), u[:, 1], u[:, 2])
    mirror = 2.0 * _dot(v, h)[..., None] * h - v
    return np.where(spec[..., None], mirror, sample_cosine(n, u[:, 1], u[:, 2]))


def directional_albedo(cos_v: float, base, metallic: float, roughness: float, specular: float = 1.0,
                       n: int = 384) -> np.ndarray:
    """int f(v, l) n.l dl over the hemisphere at a view cos_v (the furnace's one-bounce bound): the
    midpoint rule over each lobe's unit square of samples, E = sum over lobes of P(lobe) int f cos
    / pdf du, which stays accurate for a mirror-like lobe that a rule in angles would miss."""
    g = (np.arange(n) + 0.5) / n
    u1, u2 = [a.ravel() for a in np.meshgrid(g, g, indexing="ij")]
    m = len(u1)
    nn = np.broadcast_to([0.0, 0.0, 1.0], (m, 3))
    sv = np.sqrt(max(1.0 - cos_v * cos_v, 0.0))
    v = np.broadcast_to([sv, 0.0, cos_v], (m, 3))
    b = np.broadcast_to(np.asarray(base, float), (m, 3))
    mt, r, sp = np.full(m, float(metallic)), np.full(m, float(roughness)), np.full(m, float(specular))
    ps = float(specular_probability(nn[:1], v[:1], b[:1], mt[:1], sp[:1])[0])
    out = np.zeros(3)
    h = sample_vndf(nn, v, ggx_alpha(r), u1, u2)
    for p_lobe, ll in ((ps, 2.0 * _dot(v, h)[:, None] * h - v), (1.0 - ps, sample_cosine(nn, u1, u2))):
        if p_lobe > 0.0:
            out += p_lobe * _lobe_mean(nn, v, ll, b, mt, r, sp)
    return out


def _lobe_mean(n, v, ll, b, mt, r, sp):
    pdf = bsdf_pdf(n, v, ll, b, mt, r, sp)
    f = bsdf_eval(n, v, ll, b, mt, r, sp)
    ok = pdf > 0.0
    return np.where(ok[:, None], f * np.maximum(ll[:, 2:], 0.0) / np.where(ok, pdf, 1.0)[:, None], 0.0).mean(axis=0)
