"""PeripheryBlur against a numpy twin: a separable Gaussian in (u, v) whose sigma grows with u from
the fovea's edge, untraced texels weightless, u clamped at the buffer's ends and v wrapping (the
angle). The frame with the blur must be the twin applied to the same frame without it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic_scenes import renderer
from fovray.render import Foveation
from fovray.render.structs import MAT_SKIPPED


def blur_twin(color: np.ndarray, material: np.ndarray, eyes, strength: float) -> np.ndarray:
    """eyes: the frame's EyeCamera values (s_fovea); the buffer's width is the colour's."""
    rows, cols2, _ = color.shape
    cols = cols2 // 2
    out = color.astype(np.float64)
    skipped = material[..., 0] == MAT_SKIPPED
    for along_v in (0, 1):
        src, dst = out, out.copy()
        for eye in range(2):
            e = eyes[eye]
            for col in range(cols):
                s = (col + 0.5) / float(cols)
                sigma = strength * min(max((s - e["s_fovea"]) / max(1.0 - e["s_fovea"], 1e-6), 0.0), 1.0)
                c = eye * cols + col
                if sigma < 0.25:
                    continue
                radius = min(math.ceil(3.0 * sigma), 12)
                for row in range(rows):
                    if skipped[row, c]:
                        continue
                    acc, wsum = np.zeros(3), 0.0
                    for k in range(-radius, radius + 1):
                        rr, cc = ((row + k) % rows, c) if along_v else (row, eye * cols + min(max(col + k, 0), cols - 1))
                        if not skipped[rr, cc]:
                            w = math.exp(-0.5 * k * k / (sigma * sigma))
                            acc += w * src[rr, cc]
                            wsum += w
                    dst[row, c] = acc / wsum
        out = dst
    return out


@pytest.mark.parametrize("strength, gaze", [(1.0, (0.5, 0.5)), (3.0, (0.2, 0.7))])
def test_blur_is_its_numpy_twin(strength, gaze):
    from fovray.scene import default_scene

    # the classic map at a small buffer: every texel is traced or skipped by the display's edge;
    # strength 3 reaches radius 9 in u and wraps rows in v
    fov = dict(alpha=1.0, ratio=0.5, map="classic", inset=False)
    r = renderer(default_scene(), 80, 60, foveation=Foveation(blur=0.0, **fov))
    f0 = r.render(gaze=gaze)
    color, material = f0.lp_aov("color").copy(), f0.lp_aov("material").copy()
    eyes = f0.eye_params.numpy()
    assert (material[..., 0] == MAT_SKIPPED).any() and (material[..., 0] != MAT_SKIPPED).any()
    r.set_foveation(Foveation(blur=strength, **fov))
    f1 = r.render(gaze=gaze)
    assert np.array_equal(f1.lp_aov("material"), material)  # the same texels traced
    blurred = f1.lp_aov("color")
    ref = blur_twin(color, material, eyes, strength)
    assert np.abs(blurred - color).max() > 0.01  # the blur did something
    np.testing.assert_allclose(blurred, ref, rtol=1e-4, atol=1e-5)
