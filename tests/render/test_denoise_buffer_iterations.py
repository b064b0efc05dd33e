"""DenoiseSettings.buffer_iterations (render/denoise.py): the foveated log-polar buffer's a-trous
passes, apart from the full frame's and the inset's. Unset it is today's filter to the bit; set,
the buffer's passes are its own count of the numpy twin's steps, the last one remodulating."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from analytic_scenes import renderer
from fovray.errors import FovrayError
from fovray.foveation import texel_spacing
from fovray.render import Foveation
from fovray.render.denoise import DenoiseSettings, atrous_np, atrous_step, planes
from fovray.scene import default_scene

FOV = Foveation(ratio=0.5)


def _path(fov, settings=None, frames=2):
    r = renderer(default_scene(), 48, 32, foveation=fov, shading="path", denoise_settings=settings)
    for _ in range(frames):
        r.render(gaze=(0.4, 0.55))
    return r.read_buffer("color").numpy().copy(), r.render(gaze=(0.4, 0.55)).image


def _denoise_pass(r):
    return next(p for p in r.graph.passes if p.name == "denoise")


def test_unset_is_the_same_count_as_every_layer_to_the_bit():
    base = _path(FOV)
    for same in (DenoiseSettings(), DenoiseSettings(buffer_iterations=5)):
        got = _path(FOV, same)
        np.testing.assert_array_equal(got[0], base[0])
        np.testing.assert_array_equal(got[1], base[1])


def test_the_buffer_count_changes_the_foveated_buffer_only():
    fewer = _path(FOV, DenoiseSettings(buffer_iterations=3))
    assert np.abs(fewer[0] - _path(FOV)[0]).max() > 1e-3  # the buffer's filter is shorter
    full = Foveation(enabled=False)  # the full-resolution frame keeps `iterations`
    np.testing.assert_array_equal(_path(full, DenoiseSettings(buffer_iterations=2))[0], _path(full)[0])
    r = renderer(default_scene(), 48, 32, foveation=FOV, denoise=True,
                 denoise_settings=DenoiseSettings(buffer_iterations=4))
    steps = _denoise_pass(r).steps
    assert [a.stride for a in steps["buffer"]] == [1, 2, 4, 8] and [a.final for a in steps["buffer"]] == [0, 0, 0, 1]
    assert [a.stride for a in steps["inset"]] == [1, 2, 4, 8, 16] and steps["inset"][-1].final == 1
    full = renderer(default_scene(), 48, 32, denoise=True, denoise_settings=DenoiseSettings(buffer_iterations=4))
    assert len(_denoise_pass(full).steps["buffer"]) == 5


def test_four_buffer_passes_are_four_twin_steps_then_the_albedo():
    r = renderer(default_scene(), 96, 72, foveation=FOV, denoise=True,
                 denoise_settings=DenoiseSettings(buffer_iterations=4))
    f = r.render(gaze=(0.4, 0.55))  # writes the guide
    b = {n: r.read_buffer(n).numpy().copy() for n in ("position", "normal", "material", "albedo")}
    rows, cols2 = b["material"].shape
    cols = cols2 // 2
    rng = np.random.default_rng(4)
    src = np.concatenate([rng.uniform(0.0, 1.0, (rows, cols2, 3)), rng.uniform(0.0, 0.05, (rows, cols2, 1))],
                         axis=-1).astype(np.float32)
    wp.copy(planes(r.read_buffer("denoise_a")), wp.array(np.moveaxis(src, -1, 0).copy(), dtype=float, device="cpu"))
    for a in _denoise_pass(r).steps["buffer"]:  # Denoise.execute's buffer launches, after denoise_input
        wp.launch(atrous_step, dim=(rows, cols2), inputs=[a], device="cpu")
    got = r.read_buffer("color").numpy()
    recs = f.eye_params.numpy()
    for eye in (0, 1):
        e = recs[eye]
        sl = np.s_[:, eye * cols:(eye + 1) * cols]
        du, dv = texel_spacing(np.arange(cols) + 0.5, cols, rows, e["L"], r.plan.alpha, e["log_r0"])
        want = src[sl].astype(np.float64)
        for i in range(4):
            want = atrous_np(want, b["position"][sl], b["normal"][sl], b["material"][sl], e["origin"],
                             np.maximum(du, dv) * e["inv_fx"], 2 ** i, wrap=True)
        hit = b["material"][sl] >= 0
        assert hit.sum() > 100
        want = np.where(hit[..., None], want[..., :3] * b["albedo"][sl], want[..., :3])
        np.testing.assert_allclose(got[sl], want, rtol=5e-3, atol=5e-4)
        assert np.abs(want - src[sl][..., :3]).max(-1)[hit].mean() > 1e-2  # it did filter


@pytest.mark.parametrize("bad", [0, 9, 2.0, True, "4"])
def test_a_bad_buffer_count_is_refused(bad):
    with pytest.raises(FovrayError, match="buffer_iterations .* is not usable: allowed an integer 1..8"):
        DenoiseSettings(buffer_iterations=bad)


def test_the_renderer_and_the_cli_take_the_setting():
    with pytest.raises(FovrayError, match="denoise_settings .* is not usable: allowed a DenoiseSettings"):
        renderer(default_scene(), 48, 32, denoise_settings={"buffer_iterations": 4})
    r = renderer(default_scene(), 48, 32, foveation=FOV, denoise_settings=DenoiseSettings(buffer_iterations=3))
    assert r.resized(64, 48).denoise_settings.buffer_iterations == 3
    import argparse

    from fovray.options import add_frame_arguments, denoise_settings_from_options

    p = argparse.ArgumentParser()
    add_frame_arguments(p)
    path = ["--shading", "path", "--denoise-buffer-iterations"]
    assert denoise_settings_from_options(p.parse_args([])) is None
    assert denoise_settings_from_options(p.parse_args([*path, "4"])).buffer_iterations == 4
    with pytest.raises(FovrayError, match="--denoise-buffer-iterations 0 is not usable: allowed an integer 1..8"):
        denoise_settings_from_options(p.parse_args([*path, "0"]))
    for off in (["--denoise-buffer-iterations", "4"], ["--denoise", "off", *path, "4"]):  # no denoiser to set
        with pytest.raises(FovrayError, match="--denoise-buffer-iterations 4 is not usable without the denoiser"):
            denoise_settings_from_options(p.parse_args(off))


def test_a_sweep_spec_carries_the_setting():
    from fovray import sweep

    s = DenoiseSettings(buffer_iterations=4)
    spec = sweep.RendererSpec(width=24, height=16, device="cpu", shading="path", denoise_settings=s)
    assert spec.build().denoise_settings == s
    assert spec.key != sweep.RendererSpec(width=24, height=16, device="cpu", shading="path").key  # never mixed up
