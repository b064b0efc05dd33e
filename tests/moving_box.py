"""A small bright box sweeping across a dark wall through the periphery (20-40 deg eccentricity),
with a still head and gaze: the ghosting oracle of the buffer accumulation (issue 31).

The box moves rigidly, one step a frame, through `DeviceScene.set_vertices` (a BVH refit) from
`render_clip`'s `before` hook. The truth of frame i is a 1-spp frame without TAA of the same
renderer settings and box position; where the box has been and gone, that truth is the wall. The
trail of frame i at lag k is the mean |luminance - truth| (sRGB levels) over the pixels the box
(its front, sides, edges and reconstruction smear: anything that differs from the wall alone) last
touched k or more frames before. A history that the disocclusion or the clip resets falls back to
the wall within a frame or two; a ghost decays as (1 - w)^frames with w as small as
AccumulationSettings.current_floor (0.04), 25 frames to fall to a third.
"""

from __future__ import annotations

import math

import numpy as np

from analytic_scenes import box, checker_texture, grey, make_scene, point_light, quad, renderer
from fovray.display.camera import HeadPose
from fovray.motion.clip import render_clip
from fovray.motion.gaze import FixedGaze
from fovray.render import Foveation
from fovray.render.taa import TaaSettings
from fovray.scene import Material

WALL_Z, BOX_Z, BOX_DEPTH, BOX_SIZE = -4.0, -3.0, 0.4, 0.4
VFOV = 90.0  # so that 40 deg is on the display horizontally
ECC = (18.0, 42.0)  # the box centre's eccentricity, first and last frame (degrees)


class StillHead:
    """A HeadPath that stays at the origin, looking down -Z."""

    def at(self, t):
        return HeadPose(np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))


def box_centre_x(i: int, frames: int) -> float:
    ecc = ECC[0] + (ECC[1] - ECC[0]) * i / max(frames - 1, 1)
    return -BOX_Z * math.tan(math.radians(ecc))


def scene(with_box: bool = True, checker: int = 0):
    """The wall (albedo 0.1; with `checker` n, an n x n checker of 0.03 and 0.2) lit by a point
    light at the head, so the box casts no visible shadow, and the white box (albedo 1.0) at
    eccentricity ECC[0]."""
    v, i, uv = quad((0.0, 0.0, WALL_Z), (7.0, 0, 0), (0, 7.0, 0))
    parts = [(v, i, uv, 0)]
    wall = grey("wall", 0.1)
    textures = ()
    if checker:
        wall = Material("checker", (1, 1, 1, 1), texture=0)
        textures = [checker_texture(checker, 0.03, 0.2)]
    if with_box:
        x = box_centre_x(0, 2)
        h = BOX_SIZE / 2
        parts.append((*box((x - h, -h, BOX_Z - BOX_DEPTH), (x + h, h, BOX_Z)), 1))
    return make_scene(parts, [wall, grey("box", 1.0)], [point_light((0.0, 0.0, 0.0), 60.0)], textures=textures)


def luminance(image) -> np.ndarray:
    a = np.asarray(image, np.float64)[..., :3]
    return a @ np.array([0.2126, 0.7152, 0.0722])


def _renderer(s, width, fov, taa, ts):
    return renderer(s, width, width, foveation=fov, taa=taa, taa_settings=ts, vfov_deg=VFOV, ipd=0.0)


def render(clip: str, frames: int = 16, width: int = 80, ratio: float = 0.25, probe=None, checker: int = 0):
    """(luminance per frame, truth per frame, the wall alone's truth, the wall alone's clip) for
    clip 'accumulate' (foveated, the
    buffer accumulation), 'display' (foveated, TaaSettings(accumulate=False)), 'full' (full
    resolution + TAA) or 'none' (foveated, no TAA: the truth itself). probe(renderer, i), if
    given, sees the TAA clip's renderer after each frame (its buffers)."""
    fov = Foveation(enabled=False) if clip == "full" else Foveation(ratio=ratio)
    taa, ts = {"accumulate": (True, TaaSettings()), "display": (True, TaaSettings(accumulate=False)),
               "full": (True, TaaSettings()), "none": (False, TaaSettings())}[clip]
    s = scene(checker=checker)
    wall_v = s.vertices.copy()
    box_rows = slice(4, None)  # the wall's quad comes first
    times = np.arange(frames) / 90.0

    def moved(i):
        v = wall_v.copy()
        v[box_rows, 0] += box_centre_x(max(i, 0), frames) - box_centre_x(0, frames)
        return v

    def run(r, look=None, move=True):
        out = []

        def each(i, f, img, ms):
            out.append(luminance(img))
            if look is not None:
                look(r, i)

        render_clip(r, StillHead(), FixedGaze(None), times, None, each,
                    before=lambda i, t: r.dscene.set_vertices(moved(i)) if move else None)
        return out

    got = run(_renderer(s, width, fov, taa, ts), probe)
    truth = got if clip == "none" else run(_renderer(s, width, fov, False, TaaSettings()))
    bare = scene(False, checker)
    wall = luminance(_renderer(bare, width, fov, False, TaaSettings()).render(head=StillHead().at(0)).image)
    still = [wall] * frames if clip == "none" else run(_renderer(bare, width, fov, taa, ts), move=False)
    return got, truth, wall, still


def trails(got, truth, wall, still, lag: int, touched_levels: float = 1.0):
    """Per frame: (trail at exactly `lag` frames after the box left, at `lag` or more, and the
    floor: the same clip of the wall alone (`still`) against its truth over those `lag` or more
    pixels, what a textured wall's aliasing and jitter leave without any box; pixel counts of
    the first two)."""
    touched = np.array([np.abs(t - wall) > touched_levels for t in truth])
    last = np.full(wall.shape, -10**6)
    rows = []
    for i, (g, t) in enumerate(zip(got, truth)):
        last = np.where(touched[i], i, last)
        err = np.abs(g - t)
        since = i - last
        exact, after = since == lag, (since >= lag) & (since < 10**5)
        floor = np.abs(still[i] - wall)
        rows.append((float(err[exact].mean()) if exact.any() else float("nan"),
                     float(err[after].mean()) if after.any() else float("nan"),
                     float(floor[after].mean()) if after.any() else float("nan"), int(exact.sum()), int(after.sum())))
    return rows
