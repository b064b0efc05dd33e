"""The Python API with values the audit of the bad-input standard found slipping through: ints
too large for a float (OverflowError from math.isfinite) and a truthy string for a flag."""

from __future__ import annotations

import pytest

from fovray.errors import FovrayError
from fovray.render import Foveation, Renderer
from fovray.render.accumulate import AccumulationSettings
from fovray.scene import default_scene

HUGE = 10**400  # a Python int: compares with floats, but float() and math.isfinite raise on it


@pytest.fixture(scope="module")
def scene():
    return default_scene()


@pytest.mark.parametrize("make, word", [
    (lambda s: AccumulationSettings(current=HUGE), "AccumulationSettings.current"),
    (lambda s: Renderer(s, width=16, device="cpu", notice=None, vfov_deg=HUGE), "field of view"),
    (lambda s: Renderer(s, width=16, device="cpu", notice=None, ipd=HUGE), "ipd"),
    (lambda s: Foveation(ratio=HUGE), "ratio"),
    (lambda s: Foveation(lens=(HUGE, 0)), "lens coefficients"),
    (lambda s: Foveation(lens=(0.1, -HUGE)), "lens coefficients"),
], ids=["accumulation", "vfov", "ipd", "ratio", "lens-k1", "lens-k2"])
def test_an_int_too_large_for_a_float_is_one_error(scene, make, word):
    with pytest.raises(FovrayError, match=word):
        make(scene)


def test_lens_coefficients_in_range_are_still_floats():
    from fovray.foveation.lens import lens_coefficients

    assert lens_coefficients((1, 0.5)) == (1.0, 0.5) and isinstance(lens_coefficients((1, 0))[0], float)
    with pytest.raises(FovrayError, match=r"\(2.5, 0\)"):
        lens_coefficients((2.5, 0))


@pytest.mark.parametrize("value", ["no", 0, None])
def test_use_graph_takes_a_bool(scene, value):
    with pytest.raises(FovrayError, match="use_graph"):
        Renderer(scene, width=16, device="cpu", notice=None, use_graph=value)
