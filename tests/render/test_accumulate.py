"""Temporal accumulation in the log-polar buffer (render/accumulate.py): a still view keeps its
image, a saccade keeps the history (the grid moved with the gaze), a disoccluded texel restarts,
and a still, jittered periphery converges with less flicker than display-space TAA's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from analytic_scenes import checker_texture, grey, make_scene, quad, renderer
from fovray.display.camera import HeadPose
from fovray.errors import FovrayError
from fovray.render import Foveation
from fovray.render import FRAME_PASSES
from fovray.render.accumulate import AccumulationSettings, BufferAccumulation
from fovray.render.reproject import map_record, reproject
from fovray.render.taa import TaaSettings
from fovray.scene import Light, Material

NO_JITTER = TaaSettings(jitter=False)


def _wall_scene(with_box=False, cells=16, repeat=6.0):
    v, i, uv = quad((0.0, 0.0, -4.0), (3.0, 0, 0), (0, 3.0, 0))
    parts = [(v, i, uv * repeat, 0)]
    mats = [Material("checker", (1, 1, 1, 1), texture=0)]
    if with_box:
        bv, bi, buv = quad((0.3, 0.0, -2.0), (0.6, 0, 0), (0, 0.6, 0))
        parts.append((bv, bi, buv, 1))
        mats.append(grey("white", 1.0))
    return make_scene(parts, mats, [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))],
                      textures=[checker_texture(cells)])


def _head(x=0.0):
    p = np.array([x, 0.0, 0.0])
    return HeadPose(p, p + np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))


def _history(r):
    """(accumulated colour, moments) the last frame wrote."""
    k = 1 - r.ctx.frame.parity
    return r.read_buffer(f"accum_color_{k}").numpy().copy(), r.read_buffer(f"accum_moments_{k}").numpy().copy()


def test_accumulation_runs_with_taa_when_foveated_and_only_then():
    s = _wall_scene()
    names = renderer(s, 48, 32, foveation=Foveation(), taa=True).pass_names
    assert "accumulate" in names and "blur" not in names  # the accumulated texels are box-filtered already
    assert "accumulate" not in renderer(s, 48, 32, foveation=Foveation()).pass_names
    assert "accumulate" not in renderer(s, 48, 32, taa=True).pass_names  # full resolution: display TAA
    old = renderer(s, 48, 32, foveation=Foveation(), taa=True, taa_settings=TaaSettings(accumulate=False))
    assert "accumulate" not in old.pass_names
    with pytest.raises(FovrayError, match="current_floor"):
        AccumulationSettings(current=0.1, current_floor=0.2)


def test_a_still_unjittered_view_keeps_its_buffer():
    s = _wall_scene()
    plain = renderer(s, 64, 48, foveation=Foveation(blur=0))  # an accumulated buffer is not blurred
    plain.render(gaze=(0.4, 0.5))
    want = plain.read_buffer("color").numpy().copy()
    traced = plain.read_buffer("material").numpy() != -2
    r = renderer(s, 64, 48, foveation=Foveation(), taa=True, taa_settings=NO_JITTER)
    for _ in range(4):
        r.render(gaze=(0.4, 0.5))
    acc, mom = _history(r)
    got = r.read_buffer("color").numpy()
    np.testing.assert_allclose(got[traced], want[traced], atol=1e-4)
    assert np.all(mom[..., 2][traced] > 3.5)  # every traced texel kept its four frames


def test_a_saccade_reprojects_the_buffer_instead_of_resetting_it():
    s = _wall_scene()
    r = renderer(s, 64, 48, foveation=Foveation(), taa=True, taa_settings=NO_JITTER)
    for _ in range(3):
        r.render(gaze=(0.3, 0.5))
    f = r.render(gaze=(0.7, 0.4))
    assert f.taa["history"] is False  # display TAA resets (the inset moved)...
    _, mom = _history(r)
    traced = r.read_buffer("material").numpy() >= 0
    # ...the buffer does not: a texel whose point the old annulus held keeps its history
    assert np.mean(mom[..., 2][traced] > 1.5) > 0.6


def test_a_disoccluded_texel_restarts_and_the_others_keep_their_history():
    s = _wall_scene(with_box=True)
    fov = Foveation(ratio=0.5)
    r = renderer(s, 64, 48, foveation=fov, taa=True, taa_settings=NO_JITTER, ipd=0.0)
    for _ in range(3):
        r.render(head=_head(0.0), gaze=(0.2, 0.5))
    before = r.read_buffer("material").numpy().copy()
    prev = r.eye_params.numpy().copy()
    r.render(head=_head(0.8), gaze=(0.2, 0.5))
    _, mom = _history(r)
    mat = r.read_buffer("material").numpy()
    pos = r.read_buffer("position").numpy()
    cols, rows = r.plan.cols, r.plan.rows
    revealed, kept = np.zeros(mat.shape, bool), np.zeros(mat.shape, bool)
    for eye in (0, 1):
        sl = np.s_[:, eye * cols:(eye + 1) * cols]
        u, v, ok = reproject(pos[sl].reshape(-1, 3), prev[eye], map_record(r.plan))
        x = np.clip(np.floor(u).astype(int), 0, cols - 1).reshape(rows, cols)
        y = (np.floor(v).astype(int) % rows).reshape(rows, cols)
        then = before[sl][y, x]
        now = mat[sl]
        near_box = np.zeros((rows, cols), bool)  # this frame's 3 x 3 texels hold the box: an edge
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                near_box |= np.roll(now, dy, 0)[:, np.clip(np.arange(cols) + dx, 0, cols - 1)] == 1
        inside = ok.reshape(rows, cols) & (u.reshape(rows, cols) > 1.5)
        revealed[sl] = inside & (now == 0) & (then == 1) & ~near_box
        kept[sl] = inside & (now == then) & ~near_box
    assert revealed.sum() >= 3
    assert np.all(mom[..., 2][revealed] == 1.0)
    assert np.mean(mom[..., 2][kept] > 1.5) > 0.9


def _flicker(images, far):
    a = np.asarray(images, dtype=float)
    return np.abs(np.diff(a, axis=0)).mean(axis=-1)[:, far].mean()


def test_a_still_jittered_periphery_flickers_less_than_with_display_taa():
    s = _wall_scene(cells=32)
    fov = Foveation(ratio=0.25)
    kw = {"texture_lod": False}  # the checker aliases as fine geometry would
    clips = {}
    for name, ts in (("old", TaaSettings(accumulate=False)), ("new", TaaSettings())):
        r = renderer(s, 64, 48, foveation=fov, taa=True, taa_settings=ts, **kw)
        clips[name] = [r.render(gaze=(0.5, 0.5)).image for _ in range(16)]
    yy, xx = np.mgrid[0:48, 0:128]
    far = np.hypot(xx % 64 + 0.5 - 32, yy + 0.5 - 24) > 14  # beyond the inset
    assert _flicker(clips["new"][8:], far) < 0.7 * _flicker(clips["old"][8:], far)



def test_the_eyes_take_different_jitters_with_the_accumulation_only():
    s = _wall_scene()
    # the whole texel's jitter (no bound in display pixels): the offsets' difference is clearest
    r = renderer(s, 48, 32, foveation=Foveation(), taa=True, taa_settings=TaaSettings(buffer_jitter_px=0.0))
    r.render()
    shift = r.render().eye_params.numpy()["jitter_shift"]
    np.testing.assert_array_equal(shift, [[0.0, 0.0], [0.5, 0.5]])
    old = renderer(s, 48, 32, foveation=Foveation(), taa=True, taa_settings=TaaSettings(accumulate=False))
    assert np.all(old.render().eye_params.numpy()["jitter_shift"] == 0.0)
    # the right eye's G-buffer sees other points than the left's: the same texel, another offset
    pos = r.read_buffer("position").numpy()
    cols = r.plan.cols
    hit = np.isfinite(pos[:, :cols, 0]) & np.isfinite(pos[:, cols:, 0])
    moved = np.linalg.norm(pos[:, :cols][hit] - pos[:, cols:][hit], axis=-1)
    ipd_only = renderer(s, 48, 32, foveation=Foveation(), taa=True, taa_settings=TaaSettings(accumulate=False))
    ipd_only.render()
    ipd_only.render()
    p2 = ipd_only.read_buffer("position").numpy()
    hit2 = np.isfinite(p2[:, :cols, 0]) & np.isfinite(p2[:, cols:, 0])
    same = np.linalg.norm(p2[:, :cols][hit2] - p2[:, cols:][hit2], axis=-1)
    assert np.median(moved) > 1.5 * np.median(same)


class _BilinearHistory(BufferAccumulation):
    """The accumulation as it was before run 15: its history fetched bilinearly."""

    def bind(self, ctx) -> None:
        super().bind(dataclasses.replace(ctx, accumulation=AccumulationSettings(sharp_history=False)))


def test_a_panning_head_keeps_the_history_as_sharp_as_its_samples():
    """With the grid's jitter off, a static wall under a panning head has one right answer: the
    frame without TAA at the same pose (every texel samples its centre, the history only
    reprojects). A bilinear fetch, repeated every frame the surface moves, blurs the history by a
    tent a frame; the Catmull-Rom fetch stays near the samples."""
    s = _wall_scene(cells=8, repeat=1.0)  # edges a few texels apart: no aliasing for the history to average
    fov = Foveation(ratio=0.25, blur=0.0)  # the accumulated frame has no blur pass
    heads = [_head(0.004 * k) for k in range(14)]
    plain = renderer(s, 64, 48, foveation=fov, texture_lod=False)
    truth = [plain.render(head=h, gaze=(0.5, 0.5)).image.astype(float) for h in heads]
    yy, xx = np.mgrid[0:48, 0:128]
    far = np.hypot(xx % 64 + 0.5 - 32, yy + 0.5 - 24) > 14  # beyond the inset
    err = {}
    for name, passes in (("sharp", FRAME_PASSES),
                         ("bilinear", tuple(_BilinearHistory if p is BufferAccumulation else p for p in FRAME_PASSES))):
        r = renderer(s, 64, 48, foveation=fov, taa=True, taa_settings=NO_JITTER, texture_lod=False, passes=passes)
        frames = [r.render(head=h, gaze=(0.5, 0.5)).image.astype(float) for h in heads]
        err[name] = np.mean([np.abs(f[..., :3] - t[..., :3])[far].mean() for f, t in zip(frames[6:], truth[6:])])
    # measured: 1.65 against 2.07 sRGB levels (deterministic: no jitter, no noise)
    assert err["sharp"] < 0.85 * err["bilinear"], err
