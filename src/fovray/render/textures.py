"""Base-colour textures on the device, mip-mapped, sampled at the level the ray's footprint asks
for (ray cones: Akenine-Möller et al. 2019, "Texture Level of Detail Strategies for Real-Time
Ray Tracing"). A peripheral log-polar texel covers many display pixels: without a level of
detail its texture lookups alias before the periphery blur can act.

Level k of a texture is the 2^k x 2^k box average of level 0 (odd sizes: the last row/column
counts once more), down to 1 x 1. The numpy functions are the kernels' twins.

A material's sampler (glTF): wrapS/wrapT (repeat, clamp to edge, mirrored repeat) act on texel
indices, as OpenGL's do; magFilter (nearest or linear) applies at lod <= 0, minFilter above
(nearest/linear texels; no mipmaps, the nearest level, or trilinear between two)."""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from .structs import Geometry


def mip_chain(tex: np.ndarray) -> list[np.ndarray]:
    """(h, w, 4) -> [level 0, level 1, ...] down to 1 x 1, each a box average of the one above."""
    levels = [np.asarray(tex, np.float32)]
    while max(levels[-1].shape[:2]) > 1:
        a = levels[-1]
        h, w = a.shape[:2]
        if h % 2:
            a = np.concatenate([a, a[-1:]], axis=0)
        if w % 2:
            a = np.concatenate([a, a[:, -1:]], axis=1)
        a = 0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2])
        levels.append(a.astype(np.float32))
    return levels


def uv_density(vertices, indices, uvs) -> np.ndarray:
    """Per triangle: sqrt(uv area / world area), texture units per world unit (0 for degenerate)."""
    v = np.asarray(vertices, np.float64)[np.asarray(indices)]
    t = np.asarray(uvs, np.float64)[np.asarray(indices)]
    world = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    uv = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(world > 0, np.sqrt(uv / world), 0.0)
    return np.nan_to_num(d).astype(np.float32)


def texture_lod(t: float, spread: float, cos_theta: float, density: float, tex_w: int, tex_h: int) -> float:
    """The mip level a ray cone of `spread` radians hitting at distance t and angle theta needs."""
    footprint = t * spread / max(abs(cos_theta), 0.05)
    return math.log2(max(footprint * density * math.sqrt(tex_w * tex_h), 1e-30))


def upload(textures: list[np.ndarray]):
    """-> (tex_level0 per texture, tex_levels per texture, level table [offset, w, h], texels)."""
    first, count, table, texels, offset = [], [], [], [], 0
    for t in textures:
        first.append(len(table))
        chain = mip_chain(t)
        count.append(len(chain))
        for lv in chain:
            table.append((offset, lv.shape[1], lv.shape[0]))
            texels.append(lv.reshape(-1, 4))
            offset += lv.shape[0] * lv.shape[1]
    return first, count, table, texels


WRAP_REPEAT = wp.constant(0)
WRAP_CLAMP = wp.constant(1)
WRAP_MIRROR = wp.constant(2)
WRAP_CODE = {10497: 0, 33071: 1, 33648: 2}  # glTF sampler wrap -> the kernels' code
# glTF minFilter -> (nearest texels, mip mode: 0 level 0 only, 1 nearest level, 2 two levels blended)
MIN_FILTER_CODE = {9728: (1, 0), 9729: (0, 0), 9984: (1, 1), 9985: (0, 1), 9986: (1, 2), 9987: (0, 2)}


def sampler_code(wrap, filt) -> tuple[int, int, int, int]:
    """A material's (wrapS, wrapT) and (magFilter, minFilter) as the kernels' vec4i:
    (wrap S, wrap T, mag nearest, min nearest * 4 + mip mode)."""
    near, mip = MIN_FILTER_CODE.get(int(filt[1]), (0, 2))
    return WRAP_CODE.get(int(wrap[0]), 0), WRAP_CODE.get(int(wrap[1]), 0), int(int(filt[0]) == 9728), near * 4 + mip


def uv_matrix(tt) -> np.ndarray:
    """KHR_texture_transform as a 3 x 3 matrix on (u, v, 1): T(offset) R(rotation) S(scale), with
    the extension's rotation matrix (counter-clockwise in UV space, v down); identity for None."""
    if tt is None:
        return np.eye(3, dtype=np.float32)
    c, s = math.cos(tt.rotation), math.sin(tt.rotation)
    T = np.array([[1, 0, tt.offset[0]], [0, 1, tt.offset[1]], [0, 0, 1]], np.float64)
    R = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]], np.float64)
    S = np.diag([tt.scale[0], tt.scale[1], 1.0])
    return (T @ R @ S).astype(np.float32)


def wrap_index(i, n: int, mode: int):
    """Texel index i (any integer) into 0..n-1 under wrap `mode` (numpy twin of wp_wrap_index)."""
    i = np.asarray(i, np.int64)
    if mode == 1:
        return np.clip(i, 0, n - 1)
    if mode == 2:
        m = np.mod(i, 2 * n)
        return np.where(m >= n, 2 * n - 1 - m, m)
    return np.mod(i, n)


@wp.func
def wp_wrap_index(i: int, n: int, mode: int):
    # One integer remainder per index (C's %, the sign of i, then moved up by the period): the
    # same value as ((i % p) + p) % p, at half the cost. A remainder by a variable is some twenty
    # instructions, and every texture lookup the path tracer inlines holds several.
    if mode == WRAP_CLAMP:
        return wp.clamp(i, 0, n - 1)
    period = wp.where(mode == WRAP_MIRROR, 2 * n, n)
    m = i % period
    if m < 0:
        m += period
    if mode == WRAP_MIRROR and m >= n:
        m = 2 * n - 1 - m
    return m


@wp.func
def sample_level_wrapped(g: Geometry, level: int, uv: wp.vec2, wrap_s: int, wrap_t: int, nearest: int):
    """One level, bilinear (or nearest) under the sampler's wrap modes; uv in glTF convention."""
    info = g.tex_info[level]
    tw = info[1]
    th = info[2]
    u = uv[0]
    v = uv[1]
    if wrap_s == WRAP_REPEAT:  # keeps float precision far from the origin
        u = u - wp.floor(u)
    if wrap_t == WRAP_REPEAT:
        v = v - wp.floor(v)
    o = info[0]
    if nearest != 0:
        xn = wp_wrap_index(int(wp.floor(u * float(tw))), tw, wrap_s)
        yn = wp_wrap_index(int(wp.floor(v * float(th))), th, wrap_t)
        return g.texels[o + yn * tw + xn]
    x = u * float(tw) - 0.5
    y = v * float(th) - 0.5
    x0 = int(wp.floor(x))
    y0 = int(wp.floor(y))
    fx = x - float(x0)
    fy = y - float(y0)
    # each index its own remainder: deriving i + 1's from i's (one remainder an axis) saved 0.8 k
    # of the path kernel's 21 k instructions but spilled more at its register cap
    x1 = wp_wrap_index(x0 + 1, tw, wrap_s)
    y1 = wp_wrap_index(y0 + 1, th, wrap_t)
    x0 = wp_wrap_index(x0, tw, wrap_s)
    y0 = wp_wrap_index(y0, th, wrap_t)
    c00 = g.texels[o + y0 * tw + x0]
    c10 = g.texels[o + y0 * tw + x1]
    c01 = g.texels[o + y1 * tw + x0]
    c11 = g.texels[o + y1 * tw + x1]
    return (c00 * (1.0 - fx) + c10 * fx) * (1.0 - fy) + (c01 * (1.0 - fx) + c11 * fx) * fy


@wp.func
def sample_material_texture(g: Geometry, tex: int, uv: wp.vec2, lod: float, sampler: wp.vec4i):
    """A material's texture under its sampler (sampler_code): wrap modes, mag and min filters, and
trilinear between the two levels about `lod` (level 0 below 0: magnification is one level)."""
    first = g.tex_level0[tex]
    if lod <= 0.0:
        return sample_level_wrapped(g, first, uv, sampler[0], sampler[1], sampler[2])
    near = sampler[3] / 4
    mip = sampler[3] - 4 * near
    if mip == 0 or g.lod_enabled == 0:
        return sample_level_wrapped(g, first, uv, sampler[0], sampler[1], near)
    top = float(g.tex_levels[tex] - 1)
    lod = wp.min(lod, top)
    if mip == 1:
        return sample_level_wrapped(g, first + int(wp.floor(lod + 0.5)), uv, sampler[0], sampler[1], near)
    l0 = int(wp.floor(lod))
    f = lod - float(l0)
    a = sample_level_wrapped(g, first + l0, uv, sampler[0], sampler[1], near)
    if f <= 0.0:
        return a
    return a * (1.0 - f) + sample_level_wrapped(g, first + wp.min(l0 + 1, int(top)), uv, sampler[0], sampler[1], near) * f


@wp.func
def wp_texture_lod(t: float, spread: float, cos_theta: float, density: float, tex_w: int, tex_h: int):
    footprint = t * spread / wp.max(wp.abs(cos_theta), 0.05)
    return wp.log2(wp.max(footprint * density * wp.sqrt(float(tex_w * tex_h)), 1.0e-30))
