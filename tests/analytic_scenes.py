"""Analytic test scenes and their closed-form answers, shared by the render and foveation tests.

Everything here is plain numpy: quads and boxes as triangle soups, ray-plane intersection, the
bilinear repeating texture lookup, a 2-D convex hull with signed distance, and sRGB encoding.
"""

from __future__ import annotations

import numpy as np

from fovray.display.transform import DisplaySettings
from fovray.render import Foveation, Renderer
from fovray.scene import CameraSpec, Light, Material, Scene

# One head pose for most tests: at the origin, looking down -Z, +Y up (right = +X).
HEAD = CameraSpec(position=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0), vfov_deg=60.0)


def quad(centre, ex, ey):
    """Rectangle centre +- ex +- ey, front side towards cross(ex, ey) (counter-clockwise seen from there).

    Returns vertices (4, 3), indices (2, 3) and glTF UVs: (0, 0) at the corner centre - ex + ey
    (top-left when ey points up), u along +ex, v along -ey.
    """
    c, ex, ey = (np.asarray(a, np.float64) for a in (centre, ex, ey))
    v = np.array([c - ex - ey, c + ex - ey, c + ex + ey, c - ex + ey])
    uv = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    return v, np.array([[0, 1, 2], [0, 2, 3]]), uv


def box(lo, hi):
    """Axis-aligned box, 12 outward-facing triangles (UVs all zero)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    c, h = (lo + hi) / 2, (hi - lo) / 2
    E = np.eye(3)
    parts = []
    for k, ka, kb in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):  # cross(E[ka], E[kb]) = E[k]
        for s in (1.0, -1.0):
            # the front side is cross(ex, ey) = s * E[k]: outwards
            ex, ey = s * h[ka] * E[ka], h[kb] * E[kb]
            parts.append(quad(c + s * h[k] * E[k], ex, ey))
    v = np.concatenate([p[0] for p in parts])
    i = np.concatenate([p[1] + 4 * k for k, p in enumerate(parts)])
    return v, i, np.zeros((len(v), 2))


def make_scene(parts, materials, lights, camera=HEAD, textures=(), normals=None, name="analytic"):
    """parts: list of (vertices, indices, uvs, material index)."""
    verts, idx, uvs, mats, off = [], [], [], [], 0
    for v, i, uv, m in parts:
        verts.append(v)
        idx.append(np.asarray(i) + off)
        uvs.append(uv)
        mats.append(np.full(len(i), m))
        off += len(v)
    return Scene(
        name,
        np.concatenate(verts).astype(np.float32),
        np.concatenate(idx).astype(np.int32),
        np.concatenate(mats).astype(np.int32),
        list(materials),
        normals=None if normals is None else np.asarray(normals, np.float32),
        uvs=np.concatenate(uvs).astype(np.float32),
        textures=[np.asarray(t, np.float32) for t in textures],
        lights=list(lights),
        camera=camera,
    )


CLIP = DisplaySettings("clip")  # tone mapping off: radiance in [0, 1] encodes as sRGB


def renderer(scene, width, height, foveation=None, **kw):
    """A CPU renderer whose image is the plain sRGB encode of its radiance (`clip` at EV 0), so
    that closed forms of the radiance are closed forms of the pixels."""
    kw.setdefault("device", "cpu")
    kw.setdefault("notice", None)
    kw.setdefault("display", CLIP)
    return Renderer(scene, width=width, height=height, foveation=foveation or Foveation(enabled=False), **kw)


def ray_plane(origin, dirs, point, normal):
    """Distance t along unit `dirs` (..., 3) from `origin` to the plane through `point` with `normal`."""
    n = np.asarray(normal, np.float64)
    return ((np.asarray(point, np.float64) - origin) @ n) / (dirs @ n)


def pixel_centres(width, height):
    """(H, W) arrays of display x and y at pixel centres."""
    y, x = np.mgrid[0:height, 0:width] + 0.5
    return x, y


def bilinear_repeat(tex, u, v):
    """The renderer's texture filter in numpy: bilinear, repeating, glTF UVs (row 0 = top)."""
    th, tw = tex.shape[:2]
    x = (u - np.floor(u)) * tw - 0.5
    y = (v - np.floor(v)) * th - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0, y0 = x0 % tw, y0 % th
    x1, y1 = (x0 + 1) % tw, (y0 + 1) % th
    top = tex[y0, x0] * (1 - fx) + tex[y0, x1] * fx
    bot = tex[y1, x0] * (1 - fx) + tex[y1, x1] * fx
    return top * (1 - fy) + bot * fy


def checker_texture(n, lo=0.05, hi=0.9):
    """n x n checkerboard, linear RGBA, slightly tinted so the three channels differ."""
    j, i = np.mgrid[0:n, 0:n]
    c = np.where((i + j) % 2 == 0, hi, lo)
    return np.stack([c, 0.9 * c, 0.8 * c + 0.05, np.ones_like(c)], axis=-1).astype(np.float32)


def srgb_encode(x):
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def convex_hull(points):
    """Counter-clockwise convex hull (Andrew's monotone chain) of 2-D points."""
    pts = sorted(map(tuple, np.asarray(points, np.float64)))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def signed_distance_inside(hull, x, y):
    """Distance inside a CCW convex polygon (positive inside, negative outside: a lower bound there)."""
    d = np.full(np.shape(x), np.inf)
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        e = b - a
        n = np.array([-e[1], e[0]]) / np.linalg.norm(e)  # inward for CCW
        d = np.minimum(d, (x - a[0]) * n[0] + (y - a[1]) * n[1])
    return d


def psnr(a, b, mask=None):
    """PSNR in dB of two uint8 images (peak 255), over the masked pixels."""
    a, b = a.astype(np.float64), b.astype(np.float64)
    if mask is not None:
        a, b = a[mask], b[mask]
    mse = np.mean((a - b) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


def grey(name="grey", c=0.8):
    return Material(name, (c, c, c, 1.0))


def point_light(position, power):
    return Light("point", (power, power, power), position=tuple(map(float, position)))


def eye_half(a, eye: int, width: int | None = None):
    """One eye's half of a side-by-side stereo array (width: half of `a`'s unless given)."""
    width = a.shape[1] // 2 if width is None else width
    return a[:, eye * width : (eye + 1) * width]
