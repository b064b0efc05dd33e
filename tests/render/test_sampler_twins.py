"""The sampler's kernels against their numpy twins: wrap modes on texel indices, and the
KHR_texture_transform matrix against the extension's own formula."""

from __future__ import annotations

import math

import numpy as np
import pytest
import warp as wp

from fovray.render.textures import uv_matrix, wp_wrap_index, wrap_index
from fovray.scene import TextureTransform


@wp.kernel
def _wrap_kernel(i: wp.array(dtype=int), n: int, mode: int, out: wp.array(dtype=int)):
    k = wp.tid()
    out[k] = wp_wrap_index(i[k], n, mode)


@pytest.mark.parametrize("mode", [0, 1, 2])
@pytest.mark.parametrize("n", [1, 2, 5])
def test_wrap_index_kernel_matches_numpy(mode, n):
    i = np.arange(-23, 24, dtype=np.int32)
    out = wp.zeros(i.size, dtype=int, device="cpu")
    wp.launch(_wrap_kernel, dim=i.size, inputs=[wp.array(i, dtype=int, device="cpu"), n, mode, out], device="cpu")
    np.testing.assert_array_equal(out.numpy(), wrap_index(i, n, mode))
    expect = {0: np.mod(i, n), 1: np.clip(i, 0, n - 1)}.get(mode)
    if expect is None:  # mirrored repeat: 0 1 .. n-1 n-1 .. 1 0 0 1 ..
        period = np.concatenate([np.arange(n), np.arange(n)[::-1]])
        expect = period[np.mod(i, 2 * n)]
    np.testing.assert_array_equal(wrap_index(i, n, mode), expect)


def test_uv_matrix_is_the_extensions_translation_rotation_scale():
    tt = TextureTransform(offset=(0.25, -0.5), rotation=0.3, scale=(2.0, 0.5))
    u, v = 0.7, 0.2
    # KHR_texture_transform's README: scale, then rotate, then offset (the rotation's sign as three.js has it;
    # Khronos TextureTransformTest renders with every arrow on its green square)
    su, sv = u * 2.0, v * 0.5
    c, s = math.cos(0.3), math.sin(0.3)
    want = (c * su + s * sv + 0.25, -s * su + c * sv - 0.5)
    got = uv_matrix(tt) @ np.array([u, v, 1.0])
    np.testing.assert_allclose(got[:2], want, atol=1e-6)
    np.testing.assert_array_equal(uv_matrix(None), np.eye(3))
