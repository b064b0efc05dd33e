"""The log-polar grid's jitter with the accumulation (texels.buffer_jitter, TaaSettings.buffer_jitter
and buffer_jitter_px): the kernels' jittered samples against the numpy twin, and what the bound is
for: a still head over an edge keeps less static error than with the whole texel's jitter."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from analytic_scenes import checker_texture, grey, make_scene, quad, renderer
from fovray.foveation import texel_spacing
from fovray.render import Foveation
from fovray.render.reproject import buffer_jitter, map_record, texel_points
from fovray.render.structs import EyeCamera, MapParams, TemporalParams, map_params
from fovray.render.taa import TaaSettings
from fovray.render.texels import raygen_logpolar
from fovray.scene import Light, Material, default_scene


@wp.kernel
def _samples(eyes: wp.array(dtype=EyeCamera), m: MapParams, t: TemporalParams, out: wp.array3d(dtype=float)):
    eye, row, col = wp.tid()
    p = raygen_logpolar(col, row, eyes[eye], m, t)
    out[eye, row, 2 * col] = p[0]
    out[eye, row, 2 * col + 1] = p[1]


def _kernel_points(r, recs, jitter, scale, px):
    t = TemporalParams()
    t.jitter = wp.vec2(*jitter)
    t.buffer_jitter, t.buffer_jitter_px = scale, px
    rows, cols = r.plan.rows, r.plan.cols
    out = wp.zeros((2, rows, 2 * cols), dtype=float, device="cpu")
    eyes = wp.array(recs, dtype=EyeCamera, device="cpu")
    wp.launch(_samples, dim=(2, rows, cols), inputs=[eyes, map_params(r.plan), t, out], device="cpu")
    o = out.numpy().astype(np.float64)
    return o[..., 0::2], o[..., 1::2]


@pytest.mark.parametrize("alpha", [1.0, 2.0])
@pytest.mark.parametrize("scale, px", [(1.0, 0.0), (0.5, 0.0), (1.0, 0.5), (0.7, 1.5)])
def test_the_kernels_jittered_samples_agree_with_the_numpy_twin(alpha, scale, px):
    r = renderer(default_scene(), 64, 48, foveation=Foveation(alpha=alpha, ratio=0.5), taa=True)
    recs = r.render(gaze=(0.4, 0.55)).eye_params.numpy().copy()
    m = map_record(r.plan)
    jitter = (0.31, -0.27)
    kx, ky = _kernel_points(r, recs, jitter, scale, px)
    for k, rec in enumerate(recs):
        j = buffer_jitter(rec, m, r.plan.cols, jitter, scale, px)
        x, y = texel_points(rec, m, r.plan.cols, r.plan.rows, jitter=j)
        np.testing.assert_allclose(kx[k], x, atol=2e-3, rtol=1e-5)
        np.testing.assert_allclose(ky[k], y, atol=2e-3, rtol=1e-5)
    assert np.any(recs[1]["jitter_shift"] != 0.0)  # the right eye's own offsets were twinned too
    # the bound binds where texels are large, and only there
    rec = recs[0]
    j = buffer_jitter(rec, m, r.plan.cols, jitter, scale, px)
    su, sv = texel_spacing(np.arange(r.plan.cols) + 0.5, m["bw"], m["bh"], rec["L"], m["alpha"], rec["log_r0"])
    reach = np.abs(j) * np.stack([su, sv], 1)  # display pixels
    assert np.all(reach <= np.abs(np.array(jitter)) * scale * np.stack([su, sv], 1) + 1e-12)
    if px > 0.0:
        assert np.all(reach <= px * 0.5 + 1e-9)  # |jitter| < 0.5 of the bound's texel
        assert (np.stack([su, sv], 1) > px).any()  # this layout has texels larger than the bound


def test_no_bound_and_no_scale_is_the_frames_jitter():
    r = renderer(default_scene(), 64, 48, foveation=Foveation(ratio=0.5), taa=True)
    recs = r.render(gaze=(0.5, 0.5)).eye_params.numpy().copy()
    kx, ky = _kernel_points(r, recs, (0.2, 0.1), 1.0, 0.0)
    x, y = texel_points(recs[0], map_record(r.plan), r.plan.cols, r.plan.rows, jitter=(0.2, 0.1))
    np.testing.assert_allclose(kx[0], x, atol=2e-3, rtol=1e-5)
    np.testing.assert_allclose(ky[0], y, atol=2e-3, rtol=1e-5)


def _checker_wall(cells, repeat):
    v, i, uv = quad((0.0, 0.0, -4.0), (3.0, 0, 0), (0, 3.0, 0))
    return make_scene([(v, i, uv * repeat, 0)], [Material("checker", (1, 1, 1, 1), texture=0)],
                      [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))],
                      textures=[checker_texture(cells)])


def test_a_still_head_over_edges_keeps_less_static_error_than_with_the_whole_texels_jitter():
    """Edges a few texels apart, a still head: the truth is the supersampled frame (a box over each
    display pixel). The history averages the samples over the jitter's box, so a jitter of the
    whole texel blurs the edges by a texel of several pixels, beyond what the inverse pass's own
    reconstruction does; bounded to half a display pixel it blurs them less, and flickers less."""
    s = _checker_wall(8, 1.0)  # cells of about 4 x 4 texels at the periphery
    kw = {"texture_lod": False}
    truth = renderer(s, 64, 48, spp=16, **kw).render(gaze=(0.5, 0.5)).image.astype(float)
    got = {}
    for name, ts in (("new", TaaSettings()), ("whole texel", TaaSettings(buffer_jitter_px=0.0)),
                     ("unjittered", TaaSettings(jitter=False))):
        r = renderer(s, 64, 48, foveation=Foveation(ratio=0.25), taa=True, taa_settings=ts, **kw)
        clip = np.array([r.render(gaze=(0.5, 0.5)).image for _ in range(20)], dtype=float)[4:]
        e = r.eye_params.numpy()[0]
        yy, xx = np.mgrid[0:48, 0:128]
        far = np.hypot(xx % 64 + 0.5 - e["gaze"][0], yy + 0.5 - e["gaze"][1]) > e["inset_r"] + 2.0
        got[name] = (np.abs(clip.mean(0) - truth).mean(-1)[far].mean(),
                     np.abs(np.diff(clip, axis=0)).mean(-1)[:, far].mean())
    assert TaaSettings().buffer_jitter_px > 0.0  # the default is the bounded jitter
    # measured (CPU, 64 x 48): static 9.83 / 11.37 / 9.26 sRGB levels, flicker 0.12 / 0.24 / 0
    assert got["new"][0] < 0.93 * got["whole texel"][0]
    assert got["new"][1] < 0.7 * got["whole texel"][1]
    assert got["unjittered"][0] < got["new"][0]  # the blur is the jitter's: without it, less
