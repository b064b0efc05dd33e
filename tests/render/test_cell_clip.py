"""AccumulationSettings.cell_clip (render/accumulate.py): where it applies, against a numpy twin,
and what it is for: a bright object against the sky under a panning head keeps its colour from
trailing outward onto the sky (the Cornell box's static error, docs/periphery.md, "The Cornell box
in motion")."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from analytic_scenes import grey, make_scene, quad, renderer
from fovray.display.camera import HeadPose
from fovray.errors import FovrayError
from fovray.render import Foveation
from fovray.render.accumulate import CELL_CLIPS, AccumulationSettings, cell_clips
from fovray.render.reproject import FAR
from fovray.render.taa import TaaSettings
from fovray.scene import Light


def cell_clips_np(mode: str, lo: np.ndarray, hi: np.ndarray, depth_tol: float) -> np.ndarray:
    """Numpy twin of accumulate.cell_clips: does the cell clip apply where the 3 x 3 texels'
    distances span [lo, hi] (a miss counts as FAR)?"""
    if mode == "silhouettes":
        return (hi >= 0.5 * FAR) & (lo < 0.5 * FAR)
    if mode == "depth_edges":
        return hi > lo * (1.0 + depth_tol)
    return np.full(lo.shape, mode == "everywhere")


@wp.kernel
def _cell_clips(mode: int, span: wp.array(dtype=wp.vec2), tol: float, out: wp.array(dtype=wp.int32)):
    i = wp.tid()
    out[i] = wp.where(cell_clips(mode, span[i], tol), 1, 0)


def test_where_the_cell_clip_applies_agrees_with_the_numpy_twin():
    rng = np.random.default_rng(3)
    d = np.concatenate([rng.uniform(0.5, 9.0, 64), np.full(16, FAR)])
    lo, hi = np.minimum(*rng.choice(d, (2, 400))), np.maximum(*rng.choice(d, (2, 400)))
    lo[:20] = hi[:20] = FAR  # all sky
    span = wp.array(np.stack([lo, hi], 1).astype(np.float32), dtype=wp.vec2, device="cpu")
    for k, mode in enumerate(CELL_CLIPS):
        out = wp.zeros(len(lo), dtype=wp.int32, device="cpu")
        wp.launch(_cell_clips, dim=len(lo), inputs=[k, span, 0.05, out], device="cpu")
        want = cell_clips_np(mode, lo.astype(np.float32), hi.astype(np.float32), 0.05)
        np.testing.assert_array_equal(out.numpy().astype(bool), want, err_msg=mode)
    assert cell_clips_np("silhouettes", lo, hi, 0.05).any() and not cell_clips_np("silhouettes", lo, hi, 0.05).all()


def test_an_unknown_cell_clip_is_refused():
    assert AccumulationSettings().cell_clip == "off"  # the default leaves the accumulation as it was
    with pytest.raises(FovrayError, match="cell_clip 'sky' is not usable: allowed off, silhouettes"):
        AccumulationSettings(cell_clip="sky")


def _head(x):
    p = np.array([x, 0.0, 0.0])
    return HeadPose(p, p + np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))


def test_a_bright_card_against_the_sky_does_not_trail_onto_it_with_the_silhouette_clip():
    """With the grid's jitter off a panning head has one right answer: the frame without TAA at
    the same pose. A white card about the gaze against the sky, its edges beyond the inset (the sky
    outward of them, as about the Cornell box): the 3 x 3 variance
    box of a sky texel next to the edge spans card and sky, so with the clip off its history keeps
    the card's colour a texel outward; the silhouette clip bounds it by its cell, all sky."""
    v, i, uv = quad((0.0, 0.0, -2.0), (0.75, 0, 0), (0, 0.55, 0))
    s = make_scene([(v, i, uv, 0)], [grey("white", 1.0)],
                   [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))])
    fov = Foveation(ratio=0.25, blur=0.0)
    heads = [_head(0.01 * k) for k in range(14)]
    plain = renderer(s, 64, 48, foveation=fov)
    truth = [plain.render(head=h, gaze=(0.5, 0.5)).image.astype(float) for h in heads]
    yy, xx = np.mgrid[0:48, 0:128]
    far = np.hypot(xx % 64 + 0.5 - 32, yy + 0.5 - 24) > 14  # beyond the inset
    err = {}
    for name in ("off", "silhouettes"):
        r = renderer(s, 64, 48, foveation=fov, taa=True, taa_settings=TaaSettings(jitter=False),
                     accumulation=AccumulationSettings(cell_clip=name))
        frames = [r.render(head=h, gaze=(0.5, 0.5)).image.astype(float) for h in heads]
        per = []
        for f, t in zip(frames[4:], truth[4:]):
            sky = far & (np.abs(t - t[0, 0]).max(-1) <= 2.0)  # the truth's sky (the corner's), where a trail shows
            per.append(np.abs(f - t).mean(-1)[sky].mean())
        err[name] = float(np.mean(per))
    # measured (CPU, 64 x 48): 0.28 against 1.89 sRGB levels (deterministic: no jitter, no noise)
    assert err["off"] > 0.5, err  # there is a trail to remove
    assert err["silhouettes"] < 0.5 * err["off"], err


def test_the_renderer_takes_accumulation_settings_and_its_twin_keeps_them():
    """Renderer(accumulation=...) reaches the accumulation pass (a different gamma, a different
    frame), resized() keeps it, and anything but an AccumulationSettings is refused in one line."""
    v, i, uv = quad((0.0, 0.0, -2.0), (0.75, 0, 0), (0, 0.55, 0))
    s = make_scene([(v, i, uv, 0)], [grey("white", 1.0)],
                   [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))])
    fov, heads = Foveation(ratio=0.25, blur=0.0), [_head(0.01 * k) for k in range(4)]
    images = {}
    for gamma in (1.25, 0.05):
        r = renderer(s, 64, 48, foveation=fov, taa=True, accumulation=AccumulationSettings(gamma=gamma))
        images[gamma] = [r.render(head=h, gaze=(0.5, 0.5)).image for h in heads][-1]
        assert r.resized(48, 36).accumulation == r.accumulation
    assert not np.array_equal(images[1.25], images[0.05])
    with pytest.raises(FovrayError, match="accumulation .* is not usable: allowed an AccumulationSettings"):
        renderer(s, 64, 48, accumulation={"gamma": 1.0})
