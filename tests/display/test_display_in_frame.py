"""The display transform inside the frame: exposure scales what the image shows and nothing else,
automatic exposure maps a uniform frame's luminance to the key whatever its light, and the sidecar
records what was applied (closed forms on a plane of uniform radiance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic_scenes import make_scene, quad, renderer, srgb_encode
from fovray.display.transform import DisplaySettings
from fovray.render import Foveation
from fovray.scene import Light, Material

ALBEDO = np.array([0.5, 0.5, 0.5])


def plane_scene(irradiance: float):
    """A grey plane filling the view, lit head-on by a directional light: radiance
    albedo * (E + ambient) in every pixel (direct mode's Lambert term has no 1/pi)."""
    v, i, uv = quad((0, 0, -2.0), (10, 0, 0), (0, 10, 0))
    return make_scene([(v, i, uv, 0)], [Material("grey", (*ALBEDO, 1.0))],
                      [Light("directional", (irradiance,) * 3, direction=(0.0, 0.0, -1.0))])


def radiance(irradiance: float, ambient: float = 0.05) -> float:
    return float(ALBEDO[0] * (irradiance + ambient))


@pytest.mark.parametrize("irradiance", [0.2, 3.0])
def test_auto_exposure_maps_a_uniform_frame_to_the_key(irradiance):
    r = renderer(plane_scene(irradiance), 24, 24, display=DisplaySettings("clip", auto=True))
    f = r.render()
    want = np.round(srgb_encode(np.array(0.18)) * 255)
    assert np.all(np.abs(f.image.astype(int) - want) <= 1)
    ev = f.sidecar()["display_transform"]["measured_ev"]
    assert ev == pytest.approx(math.log2(0.18 / radiance(irradiance)), abs=1e-3)


def test_auto_exposure_meters_the_foveated_buffers_too():
    r = renderer(plane_scene(1.0), 48, 48, foveation=Foveation(ratio=0.25),
                 display=DisplaySettings("clip", auto=True))
    img = r.render().image
    assert np.all(np.abs(img.astype(int) - np.round(srgb_encode(np.array(0.18)) * 255)) <= 1)


@pytest.mark.parametrize("ev", [-1.0, 1.0])
def test_an_ev_scales_the_image_by_two_to_the_ev_and_leaves_the_colour_aov_linear(ev):
    scene = plane_scene(0.4)
    base = renderer(scene, 16, 16).render()
    f = renderer(scene, 16, 16, display=DisplaySettings("clip", ev)).render()
    want = np.round(srgb_encode(np.array(radiance(0.4) * 2.0 ** ev)) * 255)
    assert np.all(np.abs(f.image.astype(int) - want) <= 1)
    np.testing.assert_array_equal(f.aov("color"), base.aov("color"))
    assert f.sidecar()["display_transform"]["exposure"] == ev


def test_the_default_tone_mapper_keeps_a_bright_frame_off_255_and_is_recorded():
    scene = plane_scene(4.0)  # radiance 2.0: clip shows 255
    clipped = renderer(scene, 16, 16).render().image
    assert clipped.min() == 255
    f = renderer(scene, 16, 16, display=DisplaySettings()).render()
    assert f.image.max() < 255
    assert f.sidecar()["display_transform"]["tonemap"] == "agx"


def test_set_display_changes_the_image_without_new_buffers():
    r = renderer(plane_scene(0.4), 16, 16)
    before = r.render().image.copy()
    buffers = dict(r.graph.buffers)
    r.set_display(DisplaySettings("clip", 1.0))
    after = r.render().image
    assert (after.astype(int) > before.astype(int)).all()
    assert all(r.graph.buffers[k] is a for k, a in buffers.items())
