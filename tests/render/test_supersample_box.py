"""`spp N` is a box filter over each pixel (the converged reference every sweep scores against):
the mean of N jittered samples of a pixel equals the mean of the finer pixels it covers.

The oracle is the same renderer without supersampling: a frame k times finer at one sample per
pixel, box-downsampled by k, integrates each coarse pixel over the same square. Direct shading is
deterministic, so the two agree up to the k x k grid against N random samples. Before the fix the
supersampled frame reconstructed every sample at the pixel centre (bilinear, as TAA does): a tent
of two pixels, clamped at the image's edges, 20 to 30 % off along the border of the Cornell box
against Mitsuba 3's box filter."""

from __future__ import annotations

import numpy as np
import pytest

from fovray.render import Foveation

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def _linear(r) -> np.ndarray:
    return r.render(gaze=(0.5, 0.5)).aov("color").astype(np.float64)


def test_supersampled_pixel_is_the_mean_over_its_square(cpu_renderer):
    n, k = 12, 8  # coarse pixels per eye; fine pixels per coarse pixel's side
    full = Foveation(enabled=False)
    coarse = _linear(cpu_renderer(n, n, foveation=full, spp=256, ipd=0.0))
    fine = _linear(cpu_renderer(n * k, n * k, foveation=full, ipd=0.0))
    # both eyes side by side: (rows, 2 * width, 3); downsample each eye by k
    down = fine.reshape(n, k, 2 * n, k, 3).mean(axis=(1, 3))
    scale = float(np.abs(down).max())
    err = np.abs(coarse - down) / scale
    # the border ring is where a tent and a box differ most: hold it to the same bound as the rest
    border = np.zeros((n, 2 * n), bool)
    border[[0, -1], :] = border[:, [0, n - 1, n, -1]] = True
    # measured: 0.0009 / 0.0009 / 0.023 with the box; 0.0078 / 0.0086 / 0.100 reconstructed at centres
    assert err.mean() < 0.003, err.mean()
    assert err[border].mean() < 0.003, err[border].mean()
    assert err.max() < 0.05, err.max()
