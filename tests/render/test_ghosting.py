"""No ghosting in the periphery (issue 31): a bright box sweeps across a dark wall at 18-42 deg
eccentricity with a still head and gaze (tests/moving_box.py). Where it has been and gone, the
TAA frame must fall back to the wall (a 1-spp no-TAA frame of the same pose) within k frames.

The closed form of k: a texel keeps a history the box left while its 3 x 3 neighbourhood still
sees the box (the disocclusion test's span, accumulate.py), i.e. while the trailing edge is within
about 1.5 texels; beyond that the depth test drops it at once. The edge moves s px a frame over
texels T px wide, so k = ceil(1.5 T / s) (3 here, T / s at most 2 at 40 deg). A history kept any
longer decays as (1 - w)^frames with w <= current_motion (0.5): at least 1/8 of the box's contrast
(> 15 levels) three frames on, far above the threshold."""

from __future__ import annotations

import math

import numpy as np
import pytest

import moving_box as mb
from fovray.render import Foveation

FRAMES = 16


def _k(width=80):
    """ceil(1.5 T / s) over the sweep: T the texel's larger spacing (radial, for alpha 1), s the
    box's speed on the display (its front face at a fixed depth)."""
    r = mb._renderer(mb.scene(), width, Foveation(ratio=0.25), True, mb.TaaSettings())
    r.render()
    e, cols = r.eye_params.numpy()[0], r.plan.cols
    f = 1.0 / float(e["inv_fx"])
    worst = 0.0
    for i in range(FRAMES - 1):
        x = mb.box_centre_x(i, FRAMES)
        radius = f * x / -mb.BOX_Z
        texel = max(radius * (float(e["L"]) - float(e["log_r0"])) / cols, radius * 2 * math.pi / r.plan.rows)
        speed = f * (mb.box_centre_x(i + 1, FRAMES) - x) / -mb.BOX_Z
        worst = max(worst, texel / speed)
    return math.ceil(1.5 * worst)


@pytest.mark.parametrize("clip", ["accumulate", "display"])
def test_the_box_leaves_no_trail_after_k_frames(clip):
    k = _k()
    assert k == 3
    got, truth, wall, still = mb.render(clip, frames=FRAMES)
    rows = mb.trails(got, truth, wall, still, k)
    late = [after for _, after, _, _, n in rows if n > 0]
    assert len(late) >= FRAMES - k - 2  # the box left pixels behind in almost every frame
    assert max(late) < 2.5, [round(x, 2) for x in late]
    # the measurement sees a trail where there is one: a frame after it left, the history has
    # not yet been dropped everywhere (the box is still within the neighbourhood)
    fresh = [exact for exact, _, _, n, _ in mb.trails(got, truth, wall, still, 1) if n > 0]
    assert max(fresh) > 8.0
    # and without the box, the clip of the wall matches the truth there
    assert max(floor for _, _, floor, _, n in rows if n > 0) < 0.1


@pytest.mark.parametrize("clip", ["accumulate", "display"])
def test_a_textured_wall_keeps_no_ghost_either(clip):
    """On a textured wall the variance clip is wide and cannot remove a ghost alone: the history
    record must be the surface the colour shows, so that the depth test drops the box's history
    once the neighbourhood no longer sees it (accumulate.py, `other_surface`). The trail from k
    frames on, above what the same clip leaves on the wall alone: 2.5 levels (accumulation; it
    was 4.2 when the record took this frame's surface), 2.2 (display TAA)."""
    got, truth, wall, still = mb.render(clip, frames=24, checker=24)
    rows = [r for r in mb.trails(got, truth, wall, still, 3) if r[4] > 0]
    excess = np.mean([after - floor for _, after, floor, _, _ in rows])
    assert excess < 3.2, excess


def test_set_vertices_refits_the_bvh_as_a_scene_built_there():
    from fovray.errors import FovrayError

    s = mb.scene()
    there = s.vertices.copy()
    there[4:, 0] += 0.7  # the box (the wall's quad comes first)
    moved = mb._renderer(s, 48, Foveation(enabled=False), False, mb.TaaSettings())
    before = moved.render().image.copy()
    moved.dscene.set_vertices(there)
    built = mb.scene()
    built.vertices[:] = there
    want = mb._renderer(built, 48, Foveation(enabled=False), False, mb.TaaSettings()).render().image
    got = moved.render().image
    assert np.abs(got.astype(int) - before.astype(int)).max() > 100  # the box moved
    np.testing.assert_array_equal(got, want)
    with pytest.raises(FovrayError, match="shape"):
        moved.dscene.set_vertices(there[:-1])
