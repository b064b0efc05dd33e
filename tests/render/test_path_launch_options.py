"""The path tracer's launch options (path_fused, path_wavefront): each changes only the path
frame's leading launches, is kept by bench's uniform twin, and must be a bool."""

import pytest

from fovray.errors import FovrayError
from fovray.render import Renderer

BASE = dict(width=32, height=24, device="cpu", notice=None)
# option -> the path frame's first passes with it on (off: gbuffer, path)
LEADS = {"path_fused": ("gbuffer+path",), "path_wavefront": ("gbuffer", "path-wavefront")}


@pytest.mark.parametrize("option", sorted(LEADS))
def test_the_option_changes_only_the_path_frames_launches(default_scene, option):
    direct = Renderer(default_scene, **BASE).pass_names
    assert direct[0] == "gbuffer+shade"
    assert Renderer(default_scene, **{option: True}, **BASE).pass_names == direct  # direct mode: no path launch
    path = Renderer(default_scene, shading="path", **BASE).pass_names
    assert path[:2] == ("gbuffer", "path")  # off by default
    on = Renderer(default_scene, shading="path", **{option: True}, **BASE)
    assert on.pass_names == LEADS[option] + path[2:]
    assert getattr(on.launch, option) and not getattr(Renderer(default_scene, **BASE).launch, option)
    assert on.resized(16, 12).pass_names == on.pass_names  # bench's uniform twin keeps it


@pytest.mark.parametrize("option", sorted(LEADS))
@pytest.mark.parametrize("bad", ("yes", 1, None))
def test_an_option_that_is_not_a_bool_is_refused(default_scene, option, bad):
    with pytest.raises(FovrayError, match=rf"{option} .* is not usable: allowed True or False"):
        Renderer(default_scene, **{option: bad}, **BASE)
