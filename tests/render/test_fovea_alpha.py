"""Issue 31 item 5: the fovea reads full resolution for every alpha. Within 5 % of the display's
diagonal of the gaze a foveated frame at ratio 0.5 is at least 35 dB against the full-resolution
frame for alpha 1..4 (r0 of the annular map is never inside the fovea), and the ray budget still
holds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fovray.foveation.inset import fovea_radius
from fovray.render import Foveation, Renderer
from fovray.scene import default_scene, load_scene

GAZE = (0.45, 0.55)


def _fovea_psnr(scene, alpha, width=128, height=128):
    kw = {"width": width, "height": height, "device": "cpu", "notice": None}
    full = Renderer(scene, foveation=Foveation(enabled=False), **kw).render(gaze=GAZE).image.astype(float)
    r = Renderer(scene, foveation=Foveation(ratio=0.5, alpha=alpha), **kw)
    f = r.render(gaze=GAZE)
    img = f.image.astype(float)
    rf = fovea_radius(width, height)
    yy, xx = np.mgrid[0:height, 0:2 * width]
    gx = np.where(xx < width, f.gaze_px[0][0], f.gaze_px[1][0] + width)
    gy = np.where(xx < width, f.gaze_px[0][1], f.gaze_px[1][1])
    fovea = np.hypot(xx + 0.5 - gx, yy + 0.5 - gy) <= rf
    mse = np.mean((img[fovea] - full[fovea]) ** 2)
    psnr = math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)
    r0 = [math.exp(e.log_r0) for e in f.layouts]
    return psnr, r0, rf, r.plan


@pytest.mark.parametrize("alpha", [1.0, 2.0, 3.0, 4.0])
def test_the_fovea_is_full_resolution_at_every_alpha(alpha):
    psnr, r0, rf, plan = _fovea_psnr(default_scene(), alpha)
    assert psnr >= 35.0, (alpha, psnr, r0)
    assert min(r0) >= rf - 1e-9
    assert abs(2 * plan.planned_rays / plan.full_rays - 0.5) < 0.02  # the budget still holds


@pytest.mark.parametrize("alpha", [2.0, 4.0])
def test_the_fovea_is_full_resolution_in_a_shared_room(shared_dir, alpha):
    scene = load_scene(shared_dir / "scenes" / "modern_living_room_wig42")
    psnr, r0, rf, plan = _fovea_psnr(scene, alpha)
    assert psnr >= 35.0, (alpha, psnr, r0)
    assert abs(2 * plan.planned_rays / plan.full_rays - 0.5) < 0.02
