"""The accumulation's launch settings (LaunchSettings.accumulate_max_registers, accumulate_block_dim):
checked like the others, a kernel module per variant, and the same frame whatever they are (a cap
or a block size changes how the GPU runs the kernel, never what it computes)."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from analytic_scenes import checker_texture, make_scene, quad, renderer
from fovray.errors import FovrayError
from fovray.render import Foveation
from fovray.render.accumulate import HISTORY_NAMES, MAX_ROWS, accumulate_kernel, row_of
from fovray.scene import Light, Material


def _scene():
    v, i, uv = quad((0.0, 0.0, -4.0), (3.0, 0, 0), (0, 3.0, 0))
    return make_scene([(v, i, uv * 6.0, 0)], [Material("checker", (1, 1, 1, 1), texture=0)],
                      [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))],
                      textures=[checker_texture(16)])


@pytest.mark.parametrize("kw,token", [({"accumulate_max_registers": 16}, "accumulate_max_registers 16"),
                                      ({"accumulate_max_registers": 64.0}, "accumulate_max_registers 64.0"),
                                      ({"accumulate_block_dim": 100}, "accumulate_block_dim 100"),
                                      ({"accumulate_block_dim": True}, "accumulate_block_dim True")])
def test_bad_accumulation_launch_settings_are_one_line_errors(kw, token):
    with pytest.raises(FovrayError) as e:
        renderer(_scene(), 16, 16, foveation=Foveation(), taa=True, **kw)
    assert token in str(e.value) and "\n" not in str(e.value)


def test_each_cap_and_block_size_is_a_kernel_of_its_own():
    assert accumulate_kernel(None, 128) is accumulate_kernel()
    kernels = {accumulate_kernel(c, b) for c in (None, 64) for b in (256, 128)}
    assert len({k.module for k in kernels}) == 4
    assert accumulate_kernel(64, 256).key.startswith("accumulate_buffer_r64_b256")


def test_the_frames_and_histories_do_not_depend_on_the_launch_settings():
    def frames(**kw):
        r = renderer(_scene(), 40, 32, foveation=Foveation(ratio=0.35), taa=True, **kw)
        out = []
        for g in ((0.45, 0.5), (0.5, 0.48), (0.55, 0.5)):
            img = r.render(gaze=g).image
            k = 1 - r.ctx.frame.parity
            out.append([np.asarray(img)] + [r.read_buffer(f"{n}_{k}").numpy().copy() for n in HISTORY_NAMES])
        assert r.launch.accumulate_max_registers == kw.get("accumulate_max_registers", 64)
        return out

    plain = frames()
    other = frames(accumulate_max_registers=None, accumulate_block_dim=256)
    for a, b in zip(plain, other):
        for x, y in zip(a, b):
            assert np.array_equal(x, y)


@wp.kernel
def _rows(idx: wp.array(dtype=int), pitch: int, inv_pitch: float, out: wp.array(dtype=int)):
    t = wp.tid()
    out[t] = row_of(idx[t], pitch, inv_pitch)


@pytest.mark.parametrize("pitch", [2, 3, 7, 96, 1000, 2064, 4128, 7680, 8191])
def test_the_kernels_row_is_the_integer_quotient(pitch):
    # every row's first and last texels and their neighbours (where a float quotient rounds
    # across) for the first rows and a spread of others up to MAX_ROWS (past 2^24 texels float(i)
    # is inexact), and a spread of texels
    n = min(MAX_ROWS, (2 ** 31 - 1) // pitch)
    rng = np.random.default_rng(pitch)
    k = np.unique(np.concatenate([np.arange(0, 3000), rng.integers(0, n, 20000), [n - 1]])).astype(np.int64)
    idx = np.concatenate([k * pitch - 1, k * pitch, k * pitch + 1, (k + 1) * pitch - 1,
                          rng.integers(0, n * pitch, 20000)])
    idx = idx[(idx >= 0) & (idx < n * pitch)].astype(np.int32)
    out = wp.zeros(len(idx), dtype=int, device="cpu")
    wp.launch(_rows, dim=len(idx), inputs=[wp.array(idx, dtype=int, device="cpu"), pitch, 1.0 / pitch, out],
              device="cpu")
    assert np.array_equal(out.numpy(), idx // pitch)
