"""The Python API refuses what it cannot use with one FovrayError naming the argument and what is
allowed: never a TypeError, AttributeError, numpy's own message, or a silent truncation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fovray.display.camera import HeadPose
from fovray.errors import FovrayError
from fovray.render import Foveation, Renderer
from fovray.scene import default_scene


@pytest.fixture(scope="module")
def scene():
    return default_scene()


@pytest.mark.parametrize("kw, word", [
    ({"width": 8.9}, "width"), ({"height": "64"}, "height"), ({"ipd": math.nan}, "ipd"), ({"ipd": "x"}, "ipd"),
    ({"tile": None}, "tile"), ({"tile": (8,)}, "tile"), ({"block_dim": 100}, "block_dim"),
    ({"ambient": math.nan}, "ambient"), ({"background": (1, 2)}, "background"), ({"vfov_deg": 0.0}, "field of view"),
    ({"max_registers": 8}, "max_registers"), ({"fused": "yes"}, "fused"), ({"persistent": 1}, "persistent"),
    ({"pair_eyes": "no"}, "pair_eyes"), ({"bvh": "kd"}, "bvh"),
    ({"bvh_leaf": 0}, "bvh_leaf"), ({"device": "gpu"}, "device"), ({"preset": 3}, "preset"),
    ({"preset": "quest9"}, "quest9"), ({"foveation": "on"}, "foveation"), ({"passes": (int,)}, "passes"),
    ({"taa": 1}, "taa"), ({"spp": 0}, "spp"), ({"texture_lod": None}, "texture_lod"), ({"hidden_area": 0}, "hidden_area"),
])
def test_bad_renderer_arguments_name_themselves(scene, kw, word):
    kw = {"width": 16, "device": "cpu", **kw}
    with pytest.raises(FovrayError, match=word):
        Renderer(scene, notice=None, **kw)


def test_a_scene_that_is_not_a_scene_is_refused():
    with pytest.raises(FovrayError, match="scene None is not usable"):
        Renderer(None)


@pytest.mark.parametrize("kw, word", [
    ({"enabled": "no"}, "enabled"), ({"inset": 1}, "inset"), ({"lens": (1,)}, "lens"),
    ({"lens": ("a", "b")}, "lens"), ({"ratio": math.nan}, "ratio"), ({"alpha": "2"}, "alpha"),
    ({"alpha": True}, "alpha"), ({"blur": None}, "blur"), ({"buffer": (3.5, 4)}, "buffer"),
    ({"buffer": (64,)}, "buffer"),
])
def test_bad_foveation_settings_name_themselves(kw, word):
    # a Foveation checks itself when made, and again when replace() changes it
    with pytest.raises(FovrayError, match=word):
        Foveation(**kw)
    with pytest.raises(FovrayError, match=word):
        dataclasses.replace(Foveation(), **kw)


def test_foveation_is_frozen():
    f = Foveation()
    with pytest.raises(dataclasses.FrozenInstanceError):
        f.ratio = 0.1
    assert dataclasses.replace(f, ratio=0.1).ratio == 0.1 and f.ratio == 0.25
    assert Foveation(buffer=[8, 6]).buffer == (8, 6)  # a list (JSON, argparse) is kept as a tuple


def test_bad_per_frame_inputs_name_themselves(scene):
    r = Renderer(scene, width=16, height=12, device="cpu", notice=None)
    with pytest.raises(FovrayError, match="fixation point .* is not usable"):
        r.render(fixate=(math.nan, 0.0, 0.0))
    with pytest.raises(FovrayError, match="fixation point .* is not usable"):
        r.render(fixate="vase")
    with pytest.raises(FovrayError, match="gaze .* is not usable"):
        r.render(gaze="centre")
    with pytest.raises(FovrayError, match="either a gaze or a fixation point"):
        r.render(gaze=(0.5, 0.5), fixate=(0.0, 1.0, -1.0))
    with pytest.raises(FovrayError, match="head .* is not usable"):
        r.render(head=(0, 0, 0))
    with pytest.raises(FovrayError, match="head .* is not usable"):
        r.set_head("up")
    with pytest.raises(FovrayError, match="ipd"):
        r.set_ipd(None)
    with pytest.raises(FovrayError, match="foveation"):
        r.set_foveation(None)
    with pytest.raises(FovrayError, match="not a usable direction"):
        r.render(head=HeadPose(np.zeros(3), np.array([1e-320, 0.0, 0.0]), np.array([0, 1.0, 0])))


def test_settings_are_read_only(scene):
    r = Renderer(scene, width=16, height=12, device="cpu", notice=None)
    for name in ("width", "height", "ipd", "head", "foveation", "device"):
        with pytest.raises(AttributeError):
            setattr(r, name, getattr(r, name))
