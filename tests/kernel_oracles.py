"""Two kernels whose compiled resources have closed forms, for the tests of the CUDA probes
(benchmarks/kernel_resources.py, benchmarks/kernel_sass.py): `oracle_plain` loads and stores one
float and needs no stack; `oracle_local_vector` indexes a 32-float vector at run time, which
cannot live in registers, so it sits on the stack: 32 x 4 = 128 bytes."""

from __future__ import annotations

import warp as wp


@wp.kernel
def oracle_plain(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = a[i] * 2.0


@wp.kernel
def oracle_local_vector(a: wp.array(dtype=float), k: int):
    i = wp.tid()
    v = wp.vector(length=32, dtype=float)
    for j in range(32):
        v[j] = a[(i + j) % 64]
    a[i] = v[k % 32]


def oracle_module():
    """Their Warp module, with fovray's options (device.MODULE_OPTIONS): no adjoint, and no
    grid-stride loop, whose copy of the body doubles each access."""
    wp.set_module_options({"enable_backward": False, "default_grid_stride": False}, module=__name__)
    return wp.get_module(__name__)
