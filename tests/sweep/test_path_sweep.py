"""`fovray sweep --shading path`: frames scored against a converged full-resolution reference of
--ref-spp path samples, rendered once per (scene, gaze). CPU, the built-in room at 24 px."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fovray.errors import FovrayError

W = 24


@pytest.fixture(scope="module")
def path_renderer():
    from fovray.render import Renderer
    from fovray.scene import load_scene

    return Renderer(load_scene(None), width=W, height=W, device="cpu", notice=None, shading="path", bounces=1)


def _counting(monkeypatch, r) -> list[int]:
    """The spp of every sampling change the renderer is asked for."""
    asked, real = [], r.setsampling

    def setsampling(*, taa=None, spp=None):
        asked.append(spp)
        return real(taa=taa, spp=spp)

    monkeypatch.setattr(r, "setsampling", setsampling)
    return asked


def _settings():
    from fovray import sweep

    return sweep.sweep_settings([0.25], [1.0], blur=1.0)


def test_path_reference_has_ref_spp_samples_once_per_scene_and_gaze(path_renderer, monkeypatch):
    from fovray import sweep

    asked = _counting(monkeypatch, path_renderer)
    settings = sweep.sweep_settings([0.5, 0.25], [1.0], blur=1.0)
    result = sweep.run_sweep([path_renderer, path_renderer], settings, gaze=[(0.5, 0.5), (0.45, 0.5)], frames=1,
                             warmup=0, metrics=("psnr",), progress=False, notice=None, ref_spp=4)
    assert [s for s in asked if s is not None and s > 1] == [4, 4]  # two groups, one reference each
    assert len(result["groups"]) == 2
    for h in result["groups"]:
        assert h["shading"] == "path" and h["bounces"] == 1
        assert h["reference"]["spp"] == 4 and h["reference"]["ms"] > 0
    full = [r for r in result["settings"] if not r["foveated"]]
    assert len(full) == 2
    # the full row is the 1-spp frame against the 4-spp reference: noisy, not identical
    assert all(math.isfinite(r["psnr"]) and 10 < r["psnr"] < 60 for r in full)
    assert all(math.isfinite(r["psnr"]) for r in result["settings"])
    assert "path, 1 bounces | frames 1 spp | reference: full resolution, 4 spp" in sweep.format_table(result)
    assert path_renderer.foveation.enabled  # its own foveation back, spp 1 again
    assert path_renderer.render().rays["primary"] <= 2 * W * W


def test_ref_spp_one_is_the_full_frame_itself(path_renderer):
    from fovray import sweep

    result = sweep.run_sweep(path_renderer, _settings(), frames=1, warmup=0, metrics=("psnr",), progress=False,
                             notice=None, ref_spp=1)
    full = next(r for r in result["settings"] if not r["foveated"])
    assert full["psnr"] == math.inf and result["header"]["reference"]["spp"] == 1


def test_history_draws_frames_before_the_scored_one(path_renderer, monkeypatch):
    from fovray import sweep

    base = path_renderer.frame_index
    sweep.run_sweep(path_renderer, _settings(), frames=1, warmup=0, metrics=("psnr",), progress=False,
                    notice=None, ref_spp=1, history=0)
    without = path_renderer.frame_index - base
    base = path_renderer.frame_index
    result = sweep.run_sweep(path_renderer, _settings(), frames=1, warmup=0, metrics=("psnr",), progress=False,
                             notice=None, ref_spp=1, history=3)
    assert path_renderer.frame_index - base == without + 2 * 3  # the full frame's task and the setting's
    assert result["header"]["history"] == 3


def test_the_samples_of_a_frame_are_independent():
    """The mean of N path samples converges: its variance over frames falls at least as 1/N (the
    sampler is stratified, so it may fall faster); samples that repeated would not fall at all."""
    from fovray.render import Renderer
    from fovray.scene import load_scene
    from fovray.display.transform import DisplaySettings

    # the estimator's own samples: the denoiser (on by default when path traced) would average frames
    r = Renderer(load_scene(None), width=16, height=16, device="cpu", notice=None, shading="path", bounces=1,
                 display=DisplaySettings(tonemap="clip"), denoise=False)
    from fovray.render import Foveation

    r.set_foveation(Foveation(enabled=False))
    var = {}
    for n in (1, 4, 16):
        with r.settings(spp=n):
            frames = np.stack([r.render().aov("color") for _ in range(8)])
        var[n] = float(frames.var(axis=0, ddof=1).mean())
    assert var[1] > 1e-5  # the 1-spp frame is noisy to begin with
    assert 0 < var[16] < var[4] < var[1]
    assert var[4] <= 1.5 * var[1] / 4
    assert var[16] <= 1.5 * var[1] / 16


def test_direct_mode_is_unchanged():
    from fovray import sweep
    from fovray.render import Renderer
    from fovray.scene import load_scene

    r = Renderer(load_scene(None), width=W, height=W, device="cpu", notice=None)
    result = sweep.run_sweep(r, _settings(), frames=1, warmup=0, metrics=("psnr",), progress=False, notice=None)
    full = next(x for x in result["settings"] if not x["foveated"])
    assert full["psnr"] == math.inf  # the reference is the full frame itself
    assert result["header"]["reference"]["spp"] == 1 and result["header"]["shading"] == "direct"
    assert "path" not in sweep.format_table(result)
    with pytest.raises(FovrayError, match="reference spp 4 is not usable with shading 'direct'"):
        sweep.run_sweep(r, _settings(), frames=1, warmup=0, progress=False, notice=None, ref_spp=4)


def test_plan_defaults_per_shading():
    from fovray import sweep
    from fovray.sweep.tasks import DEFAULT_REF_SPP

    direct, path = sweep.RendererSpec(width=W, height=W), sweep.RendererSpec(width=W, height=W, shading="path")
    tasks = sweep.plan_tasks([(direct, None, None), (path, None, None)], _settings())
    refs = [t for t in tasks if t.is_reference]
    assert [t.ref_spp for t in refs] == [1, DEFAULT_REF_SPP]
    again = sweep.plan_tasks([(path, None, None)], _settings(), ref_spp=16)
    assert again[0].ref_spp == 16 and again[0].key != refs[1].key  # --resume never mixes references


@pytest.mark.parametrize("args, needle", [
    (["--shading", "path", "--ref-spp", "0"], "reference spp 0 is not usable: allowed an integer 1..1024"),
    (["--shading", "path", "--ref-spp", "5000"], "reference spp 5000 is not usable"),
    (["--ref-spp", "4"], "reference spp 4 is not usable with shading 'direct'"),
    (["--shading", "path", "--history", "-1"], "history -1 is not usable: allowed an integer 0..1000"),
    (["--motion", "pan", "--ref-spp", "4"], "--ref-spp 4 is not usable with --motion"),
    (["--motion", "pan", "--history", "2"], "--history 2 is not usable with --motion"),
])
def test_bad_ref_spp_is_one_line(args, needle, tmp_path, capsys):
    from fovray.cli import main

    code = main(["sweep", *args, "--device", "cpu", "--width", str(W), "--height", str(W),
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert needle in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out").exists()
