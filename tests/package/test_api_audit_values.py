"""The Python API with values the audit of the bad-input standard found slipping through: ints
too large for a float (OverflowError from math.isfinite), a truthy string for a flag, and glTF
maps on another uv than their material's, sampled at the wrong texels without a word."""

from __future__ import annotations

import pytest

from fovray.display.camera import HeadPose
from fovray.errors import FovrayError
from fovray.motion import Fixation, GazeTrace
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


def _maps_gltf(tmp_path, name, clamped=False, **material):
    """A quad with `material`; texture 0 repeats, texture 1 (with `clamped`) clamps to its edge."""
    import numpy as np

    from gltf_fixtures import Gltf, quad_xy

    g = Gltf()
    g.texture(np.full((2, 2, 4), 128, np.uint8))
    if clamped:
        g.texture(np.full((2, 2, 4), 128, np.uint8), {"wrapS": 33071, "wrapT": 33071})
    p, i = quad_xy()[:2]
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    g.node(mesh=g.mesh(p, i, material=g.material(**material), TEXCOORD_0=g.acc(uv), TEXCOORD_1=g.acc(3 * uv)))
    return g.write(tmp_path / f"{name}.gltf")


SCALED = {"extensions": {"KHR_texture_transform": {"scale": [4, 4]}}}


@pytest.mark.parametrize("material, field", [
    ({"normalTexture": {"index": 0, "texCoord": 1}}, "normal_texture"),
    ({"pbrMetallicRoughness": {"metallicRoughnessTexture": {"index": 0, "texCoord": 1}}}, "metallic_roughness_texture"),
    ({"emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": 0, "texCoord": 1}}, "emissive_texture"),
    ({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, **SCALED}}, "normalTexture": {"index": 0}}, "normal_texture"),
    ({"normalTexture": {"index": 0}, "emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": 0, **SCALED}},
     "emissive_texture"),
], ids=["normal-uv1", "mr-uv1", "emissive-uv1", "base-scaled-normal-not", "normal-not-emissive-scaled"])
def test_a_map_on_other_uv_than_its_material_is_one_warning_not_wrong_texels(tmp_path, capsys, material, field):
    """The renderer samples every map of a material at one uv (TEXCOORD_0 under the base colour's
    transform): a map asking for TEXCOORD_1 or another transform was sampled there silently."""
    from fovray.scene import load_scene

    m = load_scene(_maps_gltf(tmp_path, "maps", **material)).materials[0]
    warnings = [ln for ln in capsys.readouterr().err.splitlines() if "does not honour" in ln]
    assert getattr(m, field) == -1 and len(warnings) == 1 and "maps.gltf" in warnings[0], warnings


def test_maps_sharing_the_materials_uv_are_kept(tmp_path, capsys):
    from fovray.scene import load_scene

    m = load_scene(_maps_gltf(tmp_path, "same", pbrMetallicRoughness={"baseColorTexture": {"index": 0, **SCALED}},
                              normalTexture={"index": 0, **SCALED})).materials[0]
    assert m.texture >= 0 and m.normal_texture >= 0 and m.uv_transform.scale == (4.0, 4.0)
    alone = load_scene(_maps_gltf(tmp_path, "alone", normalTexture={"index": 0, **SCALED})).materials[0]
    assert alone.normal_texture >= 0 and alone.uv_transform.scale == (4.0, 4.0)  # no base map: the normal map's uv
    assert "does not honour" not in capsys.readouterr().err


@pytest.mark.parametrize("field", ["position", "target", "up"])
def test_a_head_pose_beyond_the_scene_coordinates_names_itself(field):
    """|target - position| of a 1e300 m pose overflows: it failed later as 'up ... is parallel to the
    view direction', naming a value that was fine."""
    import numpy as np

    pose = {"position": [0.0, 1.0, 3.0], "target": [0.0, 1.0, 0.0], "up": [0.0, 1.0, 0.0]}
    pose[field] = [1e300, 1.0, 3.0]
    with pytest.raises(FovrayError, match=f"head pose {field} .* within"):
        HeadPose(*(np.array(pose[k]) for k in ("position", "target", "up")))


@pytest.mark.parametrize("make", [
    lambda r: r.render(gaze=(HUGE, 0.5)),
    lambda r: r.render(fixate=(HUGE, 0.0, 0.0)),
    lambda r: r.render(fixate=("a", 0.0, 0.0)),
    lambda r: r.set_head(HeadPose([HUGE, 0, 0], [0, 0, -1], [0, 1, 0])),
], ids=["gaze", "fixate", "fixate-word", "head"])
def test_per_frame_values_too_large_for_a_float_are_one_error(scene, make):
    r = Renderer(scene, width=16, device="cpu", notice=None)
    with pytest.raises(FovrayError, match="is not usable"):
        make(r)


@pytest.mark.parametrize("make", [
    lambda: GazeTrace([0.0, 1.0], [[HUGE, 0.5], [0.5, 0.5]]),
    lambda: Fixation((HUGE, 0, 0)),
    lambda: Fixation(("a", 0, 0)),
], ids=["trace", "fixation", "fixation-word"])
def test_motion_gaze_sources_refuse_values_that_are_no_floats(make):
    with pytest.raises(FovrayError, match="not usable"):
        make()


def test_a_map_with_another_wrap_mode_is_one_warning_and_a_lone_maps_sampler_is_kept(tmp_path, capsys):
    from fovray.scene import load_scene

    base = {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
    m = load_scene(_maps_gltf(tmp_path, "wrap", clamped=True, normalTexture={"index": 1}, **base)).materials[0]
    err = [ln for ln in capsys.readouterr().err.splitlines() if "wrap modes" in ln]
    assert m.normal_texture >= 0 and m.wrap == (10497, 10497) and len(err) == 1 and "normalTexture" in err[0]
    alone = load_scene(_maps_gltf(tmp_path, "lone", clamped=True, normalTexture={"index": 1})).materials[0]
    assert alone.wrap == (33071, 33071)  # no base colour map: the normal map's sampler, not REPEAT
    assert "wrap modes" not in capsys.readouterr().err
