"""The a-trous denoiser (render/denoise.py): one pass against its numpy twin on a real frame's
G-buffer (log-polar, theta wrapped; and the inset's Cartesian grid), and direct shading with
injected noise, which it removes without blurring the texture (albedo is demodulated)."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from analytic_scenes import checker_texture, make_scene, quad, renderer
from fovray.errors import FovrayError
from fovray.foveation import texel_spacing
from fovray.render import Foveation
from fovray.render import FRAME_PASSES
from fovray.render.denoise import (GUIDE_PLANES, AtrousArgs, DenoiseSettings, atrous_np, atrous_step, row_shifts,
                                   write_guide)
from fovray.render.graph import BUFFER, INSET, Pass, Reflection, Resource
from fovray.render.structs import map_params
from fovray.scene import Light, Material, default_scene


@wp.kernel
def _multiply_noise(color: wp.array2d(dtype=wp.vec3), seed: int, amount: float):
    i, j = wp.tid()
    s = wp.rand_init(seed, i * color.shape[1] + j)
    color[i, j] = color[i, j] * (1.0 + amount * (2.0 * wp.randf(s) - 1.0))


class InjectNoise(Pass):
    """Zero-mean multiplicative noise on the shaded colour (buffer and inset), new every frame:
    a stand-in for a path tracer's 1-spp radiance."""

    name = "noise"
    amount = 0.6

    def __init__(self):
        self.frame = 0

    def reflect(self, plan):
        return Reflection(inputs=("color", "inset_color"),
                          outputs=(Resource("color", BUFFER, wp.vec3), Resource("inset_color", INSET, wp.vec3)))

    def execute(self, ctx):
        self.frame += 1
        for name in ("color", "inset_color"):
            a = ctx.buffers[name]
            wp.launch(_multiply_noise, dim=a.shape, device=ctx.device, inputs=[a, self.frame * 7919, self.amount])


NOISY = FRAME_PASSES[:3] + (InjectNoise,) + FRAME_PASSES[3:]


def _checker_room():
    v, i, uv = quad((0.0, 0.0, -3.0), (3.0, 0, 0), (0, 3.0, 0))
    fv, fi, fuv = quad((0.0, -1.0, -2.0), (3.0, 0, 0), (0, 0, 2.0))
    return make_scene([(v, i, uv * 3.0, 0), (fv, fi, fuv, 1)],
                      [Material("checker", (1, 1, 1, 1), texture=0), Material("floor", (0.6, 0.6, 0.6, 1))],
                      [Light("point", (8.0, 8.0, 8.0), position=(0.5, 1.0, -1.0))], textures=[checker_texture(8)])


def test_denoise_is_a_plan_flag_off_by_default():
    s = _checker_room()
    assert "denoise" not in renderer(s, 48, 32, foveation=Foveation()).pass_names
    r = renderer(s, 48, 32, foveation=Foveation(), denoise=True)
    ours = ("accumulate", "denoise")
    assert r.plan.denoise and ours == tuple(n for n in r.pass_names if n in ours)
    assert renderer(s, 48, 32, foveation=Foveation(), shading="path").plan.denoise  # on by default when path traced
    assert not renderer(s, 48, 32, shading="path", spp=4).plan.denoise  # never on the converged reference
    assert not renderer(s, 48, 32, shading="path", denoise=False).plan.denoise
    with pytest.raises(FovrayError, match="denoise"):
        renderer(s, 48, 32, denoise="on")
    with pytest.raises(FovrayError, match="iterations"):
        DenoiseSettings(iterations=0)


@wp.kernel
def _guide(position: wp.array2d(dtype=wp.vec3), normal: wp.array2d(dtype=wp.vec3),
           material: wp.array2d(dtype=wp.int32), guide: wp.array3d(dtype=float)):
    i, j = wp.tid()
    write_guide(position, normal, wp.where(material[i, j] >= 0, 1, 0), i, j, guide)


@pytest.mark.parametrize("stride", [1, 4, 16, 64])  # 64: two strides pass the whole buffer (101 rows)
@pytest.mark.parametrize("final", [0, 1])
@pytest.mark.parametrize("mode", [1, 0])  # log-polar (rows wrap), and a Cartesian grid (the inset's)
def test_one_atrous_pass_agrees_with_its_numpy_twin(stride, final, mode):
    r = renderer(default_scene(), 96, 72, foveation=Foveation(ratio=0.5))
    f = r.render(gaze=(0.4, 0.55))
    b = {n: r.read_buffer(n).numpy().copy() for n in ("position", "normal", "material", "albedo")}
    rows, cols2 = b["material"].shape
    cols = cols2 // 2
    rng = np.random.default_rng(stride)
    src = np.concatenate([rng.uniform(0.0, 1.0, (rows, cols2, 3)), rng.uniform(0.0, 0.05, (rows, cols2, 1))],
                         axis=-1).astype(np.float32)
    guide = wp.zeros((GUIDE_PLANES, rows, cols2), dtype=float, device="cpu")
    wp.launch(_guide, dim=(rows, cols2), device="cpu",
              inputs=[*(r.read_buffer(n) for n in ("position", "normal", "material")), guide])
    dst = wp.zeros((4, rows, cols2), dtype=float, device="cpu")
    color = wp.zeros((rows, cols2), dtype=wp.vec3, device="cpu")
    a = AtrousArgs()
    a.eyes, a.map, a.mode, a.cols, a.rows, a.stride = r.eye_params, map_params(r.plan), mode, cols, rows, stride
    a.row_shift = row_shifts(stride, rows)
    a.src, a.dst, a.guide = wp.array(np.moveaxis(src, -1, 0).copy(), dtype=float, device="cpu"), dst, guide
    a.final, a.albedo, a.color = final, r.read_buffer("albedo"), color
    s = DenoiseSettings()
    a.sigma_l, a.sigma_n, a.sigma_z = s.sigma_l, s.sigma_n, s.sigma_z
    wp.launch(atrous_step, dim=(rows, cols2), inputs=[a], device="cpu")
    got = np.moveaxis(dst.numpy(), 0, -1)
    recs = f.eye_params.numpy()
    for eye in (0, 1):
        e = recs[eye]
        sl = np.s_[:, eye * cols:(eye + 1) * cols]
        du, dv = texel_spacing(np.arange(cols) + 0.5, cols, rows, e["L"], r.plan.alpha, e["log_r0"])
        size = np.maximum(du, dv) if mode == 1 else np.ones(cols)
        want = atrous_np(src[sl], b["position"][sl], b["normal"][sl], b["material"][sl], e["origin"],
                         size * e["inv_fx"], stride, wrap=mode == 1)
        hit = b["material"][sl] >= 0
        assert hit.sum() > 100
        if final:  # the last pass remodulates: colour = illumination x albedo, where a surface was hit
            want = np.where(hit[..., None], want[..., :3] * b["albedo"][sl], want[..., :3])
            np.testing.assert_allclose(color.numpy()[sl], want, rtol=2e-3, atol=2e-4)
            continue
        np.testing.assert_allclose(got[sl][hit], want[hit], rtol=2e-3, atol=2e-4)
        np.testing.assert_array_equal(got[sl][~hit], src[sl][~hit])
        moved = np.abs(want[hit] - src[sl][hit]).max(-1)
        if stride < cols or mode == 1:  # else (a Cartesian grid) no tap but the centre's column is in it
            assert np.mean(moved > 1e-3) > 0.5  # it did filter


def _error(img, ref, mask):
    return np.abs(img.astype(float) - ref.astype(float)).mean(-1)[mask].mean()


# blur 0: the denoised buffer skips the periphery blur (PeripheryBlur.enabled), so the clean and
# raw frames it is held against are reconstructed the same way, unblurred
@pytest.mark.parametrize("fov", [Foveation(ratio=0.5, blur=0.0), Foveation(enabled=False)])
def test_injected_noise_is_removed_without_blurring_the_texture(fov):
    s = _checker_room()
    clean = renderer(s, 64, 48, foveation=fov).render().image
    noisy = renderer(s, 64, 48, foveation=fov, passes=NOISY)
    den = renderer(s, 64, 48, foveation=fov, passes=NOISY, denoise=True)
    for _ in range(6):
        a = noisy.render().image
        d = den.render().image
    mask = clean.sum(-1) > 30  # lit, not the background
    assert _error(d, clean, mask) < 0.4 * _error(a, clean, mask)  # CPU 64 x 48: 0.26 foveated, 0.13 full
    # the checker's edges survive: the denoised image's own contrast at them is the clean one's
    gx = lambda im: np.abs(np.diff(im.astype(float).mean(-1), axis=1))  # noqa: E731
    edges = gx(clean) > 40
    assert gx(d)[edges].mean() > 0.8 * gx(clean)[edges].mean()


def test_the_periphery_blur_is_skipped_when_the_denoiser_filters_the_buffer():
    # the denoiser's buffer is accumulated and a-trous filtered: a blur after it only lost detail
    # (grey room, path, CPU 96 px, ratio 0.25: JOD 8.31 with it, 8.45 without)
    s = _checker_room()
    fov = Foveation(ratio=0.5, blur=2.0)
    assert "blur" in renderer(s, 64, 48, foveation=fov).pass_names  # without the denoiser it stays
    den = renderer(s, 64, 48, foveation=fov, passes=NOISY, denoise=True)
    assert "blur" not in den.pass_names
    sharp = renderer(s, 64, 48, foveation=Foveation(ratio=0.5, blur=0.0), passes=NOISY, denoise=True)
    for _ in range(3):
        a, b = den.render().image, sharp.render().image
    np.testing.assert_array_equal(a, b)  # the same frames, blur 2 or none
