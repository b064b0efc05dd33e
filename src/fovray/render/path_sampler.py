"""The path tracer's random numbers: a low-discrepancy R_d sequence (Roberts 2018, the Kronecker
sequence of the generalised golden ratio) rotated per texel and dimension (Cranley-Patterson).

Sample n of dimension k in texel t is frac(n alpha_k + r_{t,k}): over a pixel's samples
n = 0, 1, 2, ... each dimension is stratified (the sequence fills [0, 1)^D evenly for any run of
consecutive n), and the rotations r, hashed from the texel, its eye and layout, decorrelate
neighbouring texels. n is the frame's sample index (TemporalParams.sample_index: the frame number, and
with --spp N the N samples of a frame), so each sample is independent of the last. Arithmetic
is in 32-bit fixed point: the index grows without bound and a float would lose its low bits.
"""

from __future__ import annotations

import numpy as np
import warp as wp

DIMENSIONS = 64  # R_d dimensions; later ones are plain hashed random numbers


def rd_alphas(d: int = DIMENSIONS) -> np.ndarray:
    """alpha_k = phi_d^-(k+1), phi_d the root > 1 of x^(d+1) = x + 1, in 32-bit fixed point."""
    x = 2.0
    for _ in range(64):
        x = (1.0 + x) ** (1.0 / (d + 1))
    a = np.array([(1.0 / x) ** (k + 1) % 1.0 for k in range(d)])
    return np.floor(a * 2.0**32).astype(np.uint32)


@wp.func
def texel_seed(texel: int, salt: int):
    """A texel's rotation seed (texel: its index in its layout, both eyes; salt: the layout)."""
    return wp.rand_init(texel, salt)


@wp.func
def sample_1d(seed: wp.uint32, index: wp.uint32, k: int, alphas: wp.array(dtype=wp.uint32)):
    """Dimension k of sample `index` of the texel with this seed: a uniform in [0, 1) (24 bits)."""
    rot = wp.uint32(wp.randi(wp.rand_init(int(seed), k)))
    x = rot
    if k < alphas.shape[0]:
        x = index * alphas[k] + rot
    else:
        x = wp.uint32(wp.randi(wp.rand_init(int(seed ^ index), k)))
    return float(x >> wp.uint32(8)) * (1.0 / 16777216.0)


@wp.func
def sample_3d(seed: wp.uint32, index: wp.uint32, k: int, alphas: wp.array(dtype=wp.uint32)):
    return wp.vec3(sample_1d(seed, index, k, alphas), sample_1d(seed, index, k + 1, alphas),
                   sample_1d(seed, index, k + 2, alphas))
