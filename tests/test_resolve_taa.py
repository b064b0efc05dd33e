"""The fused resolve + TAA pass (TaaSettings.fused_resolve): where it runs, and that it shows
what the inverse pass and TemporalAA show where their neighbourhoods cannot differ (no history,
a still unjittered view), with the same surface under each pixel."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from analytic_scenes import renderer
from fovray.pipeline import Foveation
from fovray.render.taa import TaaSettings
from test_taa import _head, _wall_scene

FUSED = TaaSettings(fused_resolve=True)
# every reconstruction the kernel has: full resolution, the annular map (its inset and the band
# blending inset and buffer), the classic map (texels under the inset filled), a 4 x 4 filter,
# a lens pre-distortion
VIEWS = {"full": Foveation(enabled=False), "annular": Foveation(), "classic": Foveation(map="classic"),
         "catmull-rom": Foveation(filter="catmull-rom"), "lens": Foveation(ratio=0.5, lens="dk1")}


def _pair(scene, foveation, settings=TaaSettings(), w=48, h=32):
    two = renderer(scene, w, h, foveation=foveation, taa=True, taa_settings=settings)
    one = renderer(scene, w, h, foveation=foveation, taa=True, taa_settings=dataclasses.replace(settings, fused_resolve=True))
    return two, one


def _written_depth(r):
    return r._buffers[f"taa_depth_{1 - r.ctx.scratch['parity']}"].numpy().astype(np.float64)


def test_the_fused_pass_replaces_the_inverse_pass_and_taa_only_with_taa():
    s = _wall_scene()
    two, one = _pair(s, Foveation())
    assert two.pass_names[-2:] == ("inverse", "taa")
    assert one.pass_names[-1] == "resolve+taa" and "inverse" not in one.pass_names and "taa" not in one.pass_names
    assert set(one.render(profile=True).timings_ms) == {"gbuffer+shade", "blur", "resolve+taa", "frame"}
    # without TAA the setting changes nothing: the inverse pass encodes, or the samples are averaged
    assert renderer(s, 48, 32, taa_settings=FUSED).pass_names[-1] == "inverse"
    ss = renderer(s, 48, 32, spp=4, taa_settings=FUSED)
    assert ss.pass_names[-2:] == ("inverse", "supersample") and ss.render().aov("color").shape == (32, 96, 3)
    one.setsampling(taa=False)
    assert one.pass_names[-1] == "inverse"


@pytest.mark.parametrize("view", list(VIEWS))
def test_a_frame_without_history_is_the_inverse_pass_image(view):
    """The first frame of a history is this frame alone: the fused reconstruction at the jittered
    samples is the inverse pass's (a level at most: TemporalAA reads it back in half floats)."""
    two, one = _pair(_wall_scene(with_box=True), VIEWS[view])
    a, b = two.render(), one.render()
    assert not b.taa["history"] and b.taa["jitter"] != [0.0, 0.0]
    diff = np.abs(a.image.astype(int) - b.image.astype(int))
    assert diff.max() <= 1 and np.mean(diff == 0) > 0.98
    # and the two surface points under each pixel agree: the nearest texel the tap read is the
    # texel TemporalAA maps the pixel to (both show the same distance)
    da, db = _written_depth(two), _written_depth(one)
    assert np.array_equal(np.isnan(da), np.isnan(db)) and np.array_equal(np.isinf(da), np.isinf(db))
    hit = np.isfinite(da)
    assert hit.mean() > 0.3
    assert np.mean(np.isclose(da[hit], db[hit], rtol=1e-3)) > 0.995


@pytest.mark.parametrize("view", VIEWS)
def test_a_still_unjittered_view_is_the_two_pass_taa_image(view):
    """A still camera without jitter: every frame the same samples, the history the same image,
    so the neighbourhood (texels or display window) clips nothing away and both show the frame."""
    s = _wall_scene(with_box=True)
    two, one = _pair(s, VIEWS[view], TaaSettings(jitter=False))
    plain = renderer(s, 48, 32, foveation=VIEWS[view]).render().image.astype(int)
    for _ in range(4):
        a, b = two.render().image.astype(int), one.render().image.astype(int)
    assert np.abs(a - b).max() <= 1 and np.abs(b - plain).max() <= 1


def test_the_fused_history_follows_a_turning_head_as_the_two_pass_one_does():
    """In motion the two differ only by their clip neighbourhoods: the same history, taken from the
    same surfaces, so their images stay close (and both differ from the stale last frame)."""
    s = _wall_scene(cells=8, repeat=2.0)
    two, one = _pair(s, Foveation())
    plain = renderer(s, 48, 32, foveation=Foveation())
    for k in range(6):
        h = _head(yaw_deg=0.5 * k)
        a, b = two.render(head=h).image.astype(float), one.render(head=h).image.astype(float)
    want = plain.render(head=h).image.astype(float)
    stale = plain.render(head=_head(yaw_deg=0.0)).image.astype(float)
    assert np.abs(a - b).mean() < 0.25 * np.abs(stale - want).mean()
    assert np.abs(b - want).mean() < 0.7 * np.abs(stale - want).mean()


def test_the_colour_aov_is_the_accumulated_image():
    s = _wall_scene()
    r = renderer(s, 48, 32, foveation=Foveation(), taa=True, taa_settings=FUSED)
    for k in range(3):
        f = r.render(head=_head(yaw_deg=0.5 * k))
    color = f.aov("color")
    assert color.shape == (32, 96, 3) and np.isfinite(color).all()
    srgb = np.where(color <= 0.0031308, 12.92 * color, 1.055 * np.clip(color, 0, 1) ** (1 / 2.4) - 0.055)
    assert np.abs(np.round(np.clip(srgb, 0, 1) * 255) - f.image[..., :3].astype(int)).max() <= 1
