"""The hidden area: target pixels a headset's lens never shows, as triangles in normalised target
coordinates (0..1, y down), rasterised with Direct3D's top-left rule so triangles that share an
edge cover each pixel centre once; and an approximate mesh where only its area is published."""

from __future__ import annotations

import math

import numpy as np

from ..errors import FovrayError


def triangle_mask(tri, width: int, height: int) -> np.ndarray:
    """(H, W) bool: pixel centres inside one triangle (normalised target coordinates, y down).

    Edges follow Direct3D's top-left rule, as a GPU drawing the runtime's mesh would: a centre on an
    edge counts only for a top (horizontal, interior below) or left edge, so triangles sharing an
    edge cover each centre once."""
    v = np.asarray(tri, dtype=np.float64) * (width, height)
    area2 = (v[1, 0] - v[0, 0]) * (v[2, 1] - v[0, 1]) - (v[1, 1] - v[0, 1]) * (v[2, 0] - v[0, 0])
    out = np.zeros((height, width), dtype=bool)
    if area2 == 0:
        return out
    if area2 < 0:  # make the interior the positive side of every edge
        v = v[[0, 2, 1]]
    x0 = max(int(math.floor(v[:, 0].min() - 0.5)), 0)
    x1 = min(int(math.ceil(v[:, 0].max() - 0.5)), width - 1)
    y0 = max(int(math.floor(v[:, 1].min() - 0.5)), 0)
    y1 = min(int(math.ceil(v[:, 1].max() - 0.5)), height - 1)
    if x1 < x0 or y1 < y0:
        return out
    px = (np.arange(x0, x1 + 1) + 0.5)[None, :]
    py = (np.arange(y0, y1 + 1) + 0.5)[:, None]
    inside = np.ones((y1 - y0 + 1, x1 - x0 + 1), dtype=bool)
    for i in range(3):
        a, b = v[i], v[(i + 1) % 3]
        dx, dy = b[0] - a[0], b[1] - a[1]
        e = dx * (py - a[1]) - dy * (px - a[0])
        top_left = dy < 0 or (dy == 0 and dx > 0)
        inside &= (e > 0) | ((e == 0) & top_left)
    out[y0:y1 + 1, x0:x1 + 1] = inside
    return out


def hidden_area_mask(eye) -> np.ndarray:
    """(H, W) bool: True where the pixel centre lies in any hidden-area triangle (`triangle_mask`)."""
    mask = np.zeros((eye.height, eye.width), dtype=bool)
    for tri in eye.hidden_area:
        mask |= triangle_mask(tri, eye.width, eye.height)
    return mask


def hidden_fraction(eye) -> float:
    """Fraction of the target's pixels that need no ray."""
    return float(hidden_area_mask(eye).mean())


def mesh_area(triangles) -> float:
    """Sum of the triangles' areas in normalised coordinates (the runtime's 'mesh area' figure)."""
    return float(_areas(np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 2)).sum())


def _outline_triangles(fov, ext: tuple, n: float, segments: int) -> np.ndarray:
    """Hidden triangles between the target's edge and a quadrant-wise superellipse
    |x / a|^n + |y / b|^n = 1 (tangent plane, a, b the visible extents on the axes)."""
    tl, tr, tu, td = fov.tangents()
    el, er, eu, ed = ext
    corners = np.arctan2([tu, tu, td, td], [tl, tr, tl, tr])
    th = np.unique(np.concatenate([np.linspace(-math.pi, math.pi, segments + 1), corners]))
    c, s = np.cos(th), np.sin(th)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # distance along each ray to the target's edge
        sx = np.where(c > 0, tr / c, np.where(c < 0, tl / c, np.inf))
        sy = np.where(s > 0, tu / s, np.where(s < 0, td / s, np.inf))
        a = np.where(c >= 0, er, -el)
        b = np.where(s >= 0, eu, -ed)
        r = (np.abs(c / a) ** n + np.abs(s / b) ** n) ** (-1.0 / n)
    edge = np.minimum(sx, sy)
    u = np.stack([c, s], axis=-1)
    outer, inner = u * edge[:, None], u * np.minimum(edge, r)[:, None]
    ia, ib, oa, ob = inner[:-1], inner[1:], outer[:-1], outer[1:]
    t = np.concatenate([np.stack([ia, oa, ob], axis=1), np.stack([ia, ob, ib], axis=1)])
    return np.stack([(t[..., 0] - tl) / (tr - tl), (tu - t[..., 1]) / (tu - td)], axis=-1)


def _areas(t: np.ndarray) -> np.ndarray:
    a, b = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    return 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


MIN_EXTENT_TAN = 1e-3


def outline_hidden_area(fov, fraction: float, extents=None, segments: int = 256,
                        where: str = "headset") -> np.ndarray:
    """APPROXIMATE hidden area where a runtime's mesh is not published but its area is: the target
    minus a visible region bounded by a quadrant-wise superellipse about the optical axis through
    the visible extents on the axes (`extents`, default the frustum's edges; hmdq records them as
    "head FOV"), its exponent found by bisection so that `mesh_area` equals `fraction`."""
    tl, tr, tu, td = fov.tangents()
    ext = fov.tangents() if extents is None else extents.tangents()
    m = MIN_EXTENT_TAN  # the outline's radii divide by the extents: none may vanish
    inside = tl <= ext[0] <= -m and m <= ext[1] <= tr and td <= ext[3] <= -m and m <= ext[2] <= tu
    if not (tl < 0 < tr and td < 0 < tu and inside):
        raise FovrayError(f"{where}: hidden_area 'outline' is not usable: allowed only for a frustum that contains "
                          "its optical axis, with extents inside it (angleLeft <= left < 0 < right <= angleRight, "
                          f"same for down/up; each at least {math.degrees(math.atan(m)):.2g} deg from the axis)")
    if fraction <= 0:
        return np.zeros((0, 3, 2))
    lo, hi = math.log(0.5), math.log(1000.0)  # hidden area falls as the exponent grows
    most, least = (float(_areas(_outline_triangles(fov, ext, math.exp(v), segments)).sum()) for v in (lo, hi))
    if not least <= fraction <= most:
        raise FovrayError(f"{where}: hidden_area fraction {fraction!r} is not usable: allowed "
                          f"{least:.4f}..{most:.4f} for these extents")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _areas(_outline_triangles(fov, ext, math.exp(mid), segments)).sum() > fraction:
            lo = mid
        else:
            hi = mid
    t = _outline_triangles(fov, ext, math.exp(0.5 * (lo + hi)), segments)
    return t[_areas(t) > 1e-12]
