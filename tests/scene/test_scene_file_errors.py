"""Hostile scene files: each gets one FovrayError line naming the file and the bad value, and the
file is left as it was. Classes: glTF structure (accessors, buffers, nodes, cameras, lights,
materials), OBJ/MTL/PLY content, coordinates and directions that break float32, scene.json."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fovray.errors import FovrayError
from fovray.scene import load_scene
from scene_files import gltf_doc, png_bytes, write_gltf


def _fails(p: Path, *needles) -> str:
    before = p.read_bytes()
    with pytest.raises(FovrayError) as ei:
        load_scene(p)
    msg = str(ei.value)
    assert "\n" not in msg and "\r" not in msg, msg
    for n in needles:
        assert str(n) in msg, (n, msg)
    assert p.read_bytes() == before
    return msg


def _with_node(j, node):
    j["nodes"].append(node)
    j["scenes"][0]["nodes"].append(len(j["nodes"]) - 1)


def _camera(yfov, **node):
    def edit(j):
        j["cameras"] = [{"type": "perspective", "perspective": {"yfov": yfov, "znear": 0.1}}]
        _with_node(j, {"camera": 0, **node})
    return edit


def _light(light, **node):
    def edit(j):
        j["extensionsUsed"] = ["KHR_lights_punctual"]
        j.setdefault("extensions", {})["KHR_lights_punctual"] = {"lights": [light]}
        _with_node(j, {"extensions": {"KHR_lights_punctual": {"light": 0}}, **node})
    return edit


def _set(*path_and_value):
    *path, value = path_and_value

    def edit(j):
        d = j
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
    return edit


N3 = np.tile([0.0, 0.0, 1.0], (3, 1))

GLTF_CASES = {
    "vec2_positions": (_set("accessors", 1, "type", "VEC2"), ["POSITION", "VEC2", "allowed VEC3"]),
    "scalar_normals": (_set("accessors", 2, "type", "SCALAR"), ["NORMAL", "SCALAR", "allowed VEC3"]),
    "float_indices": (_set("accessors", 0, "componentType", 5126), ["indices", "5126", "unsigned"]),
    "signed_indices": (_set("accessors", 0, "componentType", 5122), ["indices", "5122"]),
    "vec3_indices": (lambda j: j["accessors"][0].update(type="VEC3", count=1), ["indices", "VEC3"]),
    "unknown_type": (_set("accessors", 1, "type", "VEC5"), ["accessors[1].type", "'VEC5'", "VEC3"]),
    "unknown_component": (_set("accessors", 1, "componentType", 1), ["componentType 1", "5126"]),
    "uv_count_mismatch": (_set("accessors", 3, "count", 2), ["TEXCOORD_0", "2 elements", "POSITION 3"]),
    "index_count_not_triangles": (_set("accessors", 0, "count", 2), ["2 triangle vertices", "multiple of 3"]),
    "color_3_components": (_set("materials", 0, "pbrMetallicRoughness", "baseColorFactor", [1, 1, 1]),
                           ["baseColorFactor", "[1, 1, 1]", "4 finite numbers"]),
    "color_nan": (_set("materials", 0, "pbrMetallicRoughness", "baseColorFactor", [1, float("nan"), 1, 1]),
                  ["baseColorFactor", "nan"]),
    "color_negative": (_set("materials", 0, "pbrMetallicRoughness", "baseColorFactor", [1, -2, 1, 1]), ["-2", "0.0..1.0"]),
    "color_string": (_set("materials", 0, "pbrMetallicRoughness", "baseColorFactor", "red"), ["'red'"]),
    "view_past_buffer": (_set("bufferViews", 1, "byteLength", 10**6), ["bufferViews[1]", "runs past the end of buffer 0"]),
    "view_offset_past_buffer": (_set("bufferViews", 1, "byteOffset", 100), ["bufferViews[1]", "runs past"]),
    "accessor_past_view": (_set("accessors", 1, "count", 100), ["accessors[1]", "100 x VEC3", "runs past the end of bufferViews[1]"]),
    "accessor_offset_past_view": (_set("accessors", 1, "byteOffset", 4), ["accessors[1]", "runs past"]),
    "buffer_longer_than_data": (_set("buffers", 0, "byteLength", 10**6), ["byteLength 1000000", "holds"]),
    "stride_too_small": (_set("bufferViews", 1, "byteStride", 4), ["byteStride 4", "smaller than one VEC3"]),
    "huge_count_no_view": (lambda j: j["accessors"].append({"componentType": 5126, "type": "MAT4", "count": 10**9}),
                           ["accessors[4]", "without a bufferView"]),
    "huge_integer_count": (_set("accessors", 1, "count", 10**40), ["accessors[1].count", "integer"]),
    "bool_index": (_set("meshes", 0, "primitives", 0, "indices", True), ["indices True"]),
    "mesh_out_of_range": (_set("nodes", 0, "mesh", 7), ["nodes[0].mesh 7", "0..0"]),
    "material_out_of_range": (_set("meshes", 0, "primitives", 0, "material", 3), ["material 3", "0..0"]),
    "accessor_ref_out_of_range": (_set("meshes", 0, "primitives", 0, "attributes", "POSITION", 99), ["POSITION 99"]),
    "view_ref_out_of_range": (_set("accessors", 1, "bufferView", 99), ["bufferView 99"]),
    "texture_ref_out_of_range": (_set("materials", 0, "pbrMetallicRoughness", "baseColorTexture", {"index": 5}), ["index 5"]),
    "texture_without_source": (lambda j: (j.update(textures=[{}]), _set("materials", 0, "pbrMetallicRoughness",
                                           "baseColorTexture", {"index": 0})(j)), ["textures[0]", "no source"]),
    "node_cycle": (_set("nodes", 0, "children", [0]), ["node 0", "forest"]),
    "node_two_parents": (lambda j: (j["nodes"].extend([{"children": [0]}, {"children": [0]}])), ["two parents", "forest"]),
    "child_out_of_range": (_set("nodes", 0, "children", [4]), ["children entry 4"]),
    "matrix_wrong_length": (_set("nodes", 0, "matrix", [1, 0, 0]), ["nodes[0].matrix", "16 finite numbers"]),
    "scale_inf": (_set("nodes", 0, "scale", [1, float("inf"), 1]), ["nodes[0].scale", "inf"]),
    "zero_quaternion": (_set("nodes", 0, "rotation", [0, 0, 0, 0]), ["rotation", "non-zero quaternion"]),
    "scene_out_of_range": (_set("scene", 3), ["scene 3", "0..0"]),
    "primitives_not_list": (_set("meshes", 0, "primitives", {"a": 1}), ["primitives", "list"]),
    "mode_out_of_range": (_set("meshes", 0, "primitives", 0, "mode", 9), ["mode 9", "0..6"]),
    "no_position": (_set("meshes", 0, "primitives", 0, "attributes", {}), ["no POSITION"]),
    "required_extension_unknown": (_set("extensionsRequired", ["KHR_materials_transmission"]),
                                   ["requires extension 'KHR_materials_transmission'", "allowed KHR_lights_punctual"]),
    "data_uri_not_base64": (_set("buffers", 0, "uri", "data:application/octet-stream,AAAA"), ["base64 data URIs only"]),
    "camera_yfov_pi": (_camera(math.pi), ["cameras[0].perspective.yfov", "3.14159", "(0, pi)"]),
    "camera_yfov_zero": (_camera(0.0), ["yfov 0.0"]),
    "camera_yfov_string": (_camera("wide"), ["yfov 'wide'"]),
    "camera_scale_zero": (_camera(0.8, scale=[0, 0, 0]), ["camera 0", "view direction", "length"]),
    "camera_subnormal": (_camera(0.8, scale=[1e-320, 1e-320, 1e-320]), ["camera 0", "view direction"]),
    "camera_far_away": (_camera(0.8, translation=[1e20, 0, 0]), ["camera 0 position", "1e+20"]),
    "camera_aspect_negative": (lambda j: (_camera(0.8)(j), j["cameras"][0]["perspective"].update(aspectRatio=-1)),
                               ["aspectRatio -1"]),
    "light_nan_intensity": (_light({"type": "point", "intensity": float("nan")}), ["intensity nan"]),
    "light_inf_intensity": (_light({"type": "point", "intensity": float("inf")}), ["intensity inf"]),
    "light_negative_intensity": (_light({"type": "point", "intensity": -1}), ["intensity -1", "0 .. 1e+30"]),
    "light_negative_color": (_light({"type": "point", "color": [1, -1, 1]}), ["color [1, -1, 1]"]),
    "light_color_2": (_light({"type": "point", "color": [1, 1]}), ["color [1, 1]", "3 finite numbers"]),
    "light_huge_product": (_light({"type": "point", "color": [1e20, 1, 1], "intensity": 1e20}), ["color x intensity"]),
    "light_zero_direction": (_light({"type": "directional"}, scale=[0, 0, 0]), ["light 0 direction", "length"]),
    "light_subnormal_direction": (_light({"type": "directional"}, scale=[1e-310, 1e-310, 1e-310]), ["light 0 direction"]),
    "light_far_away": (_light({"type": "point"}, translation=[0, 3e38, 0]), ["light 0 position", "3e+38"]),
    "light_ref_out_of_range": (lambda j: (_light({"type": "point"})(j), j["nodes"][-1]["extensions"]["KHR_lights_punctual"]
                                          .update(light=2)), ["light 2"]),
}


@pytest.mark.parametrize("name", sorted(GLTF_CASES))
@pytest.mark.parametrize("how", ["data", "glb"])
def test_hostile_gltf(tmp_path, name, how):
    edit, needles = GLTF_CASES[name]
    j, data = gltf_doc(normals=N3, uvs=[[0, 0], [1, 0], [0, 1]])
    edit(j)
    p = write_gltf(tmp_path / f"h.{'glb' if how == 'glb' else 'gltf'}", j, data, how)
    _fails(p, p.name, *needles)


def test_gltf_out_of_range_indices_and_coordinates(tmp_path):
    p = write_gltf(tmp_path / "oob.gltf", *gltf_doc(indices=(0, 1, 5)))
    _fails(p, "oob.gltf", "vertex index 5", "0..2")
    for bad in (3e38, 1e13):
        p = write_gltf(tmp_path / "far.glb", *gltf_doc(positions=[[0, 0, 0], [bad, 0, 0], [0, 1, 0]]), "glb")
        _fails(p, "far.glb", "vertex 1", "+-1e+12", "float32")
    p = write_gltf(tmp_path / "inf.glb", *gltf_doc(positions=[[0, 0, 0], [0, np.inf, 0], [0, 1, 0]]), "glb")
    _fails(p, "inf.glb", "NaN/inf", "vertex 1")
    # a transform that makes finite vertices overflow is caught the same way
    j, data = gltf_doc()
    j["nodes"][0]["scale"] = [1e30, 1, 1]
    _fails(write_gltf(tmp_path / "scaled.gltf", j, data), "scaled.gltf", "vertex 1", "+-1e+12")


def test_gltf_uv_nan_and_corrupt_glb(tmp_path):
    p = write_gltf(tmp_path / "uv.gltf", *gltf_doc(uvs=[[0, 0], [np.nan, 0], [0, 1]]))
    _fails(p, "uv.gltf", "texture coordinate 1", "finite")
    good = write_gltf(tmp_path / "g.glb", *gltf_doc(), "glb").read_bytes()
    for k, data in enumerate([good[:30], good[:-8], good[:12] + b"\xff\xff\xff\x7f" + good[16:], b"glTF" + b"\0" * 16]):
        p = tmp_path / f"c{k}.glb"
        p.write_bytes(data)
        _fails(p, p.name)


def _obj(tmp_path, text, name="h.obj", enc="utf-8") -> Path:
    p = tmp_path / name
    p.write_bytes(text.encode(enc))
    return p


TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


@pytest.mark.parametrize("text,needles", [
    ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ["line 1", "'v 0 0'", "3 coordinates"]),
    ("v 0 0 0 1 2 3 4 5\n" + TRI + "f 1 2 3\n", ["line 1", "3 coordinates"]),
    ("v 0 0 x\n" + TRI + "f 1 2 3\n", ["line 1", "'v 0 0 x'", "numbers"]),
    ("v 0 0 nan\n" + TRI + "f 1 2 3\n", ["line 1", "finite"]),
    (TRI + "f 0 1 2\n", ["line 4", "face index 0", "OBJ counts from 1"]),
    (TRI + "f 1 2 4\n", ["line 4", "face index 4", "1..3"]),
    (TRI + "f 1 2 -4\n", ["line 4", "face index -4", "-3..-1"]),
    (TRI + "f 1 2\n", ["line 4", "3 or more vertices"]),
    (TRI + "f 1 2 a\n", ["line 4", "face index 'a'"]),
    (TRI + "vt 0 0\nf 1/1 2/2 3/1\n", ["line 5", "face index 2 (vt)", "1..1"]),
    (TRI + "vn 0 0 1\nf 1//1 2//1 3//2\n", ["face index 2 (vn)"]),
    (TRI + "f 1/2/3/4 2 3\n", ["face vertex '1/2/3/4'"]),
    (TRI + "vt 0\nf 1 2 3\n", ["line 4", "'vt 0'", "u v"]),
    (TRI + "f -3 -2 -1\nv 0 0 1\n", ["line 5", "relative (negative) face index on line 4"]),
    ("v 0 0 0\nv 3e38 0 0\nv 0 1 0\nf 1 2 3\n", ["vertex 1", "+-1e+12"]),
    ("v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n", ["vertex 1"]),
    (TRI, ["0 triangles"]),
])
def test_hostile_obj(tmp_path, text, needles):
    _fails(_obj(tmp_path, text), "h.obj", *needles)


def test_obj_latin1_comment_and_bom_load(tmp_path):
    s = load_scene(_obj(tmp_path, "# mod\xe9lis\xe9 par Ren\xe9\n" + TRI + "f 1 2 3 # fin\n", "a.obj", "latin-1"))
    assert s.triangle_count == 1
    s = load_scene(_obj(tmp_path, "\ufeff" + TRI + "f -3 -2 -1\n", "b.obj"))
    assert s.triangle_count == 1
    (tmp_path / "l.mtl").write_bytes("# couleur d\xe9j\xe0 vue\nnewmtl r\xe9d\nKd 1 0 0\n".encode("latin-1"))
    s = load_scene(_obj(tmp_path, "mtllib l.mtl\n" + TRI + "usemtl r\xe9d\nf 1 2 3\n", "c.obj", "latin-1"))
    assert s.materials[0].base_color == pytest.approx((1, 0, 0, 1))


@pytest.mark.parametrize("mtl,files,needles", [
    ("newmtl a\nmap_Kd gone.png\n", {}, ["texture 'gone.png'", "line 2", "not found"]),
    ("newmtl a\nmap_Kd bad.png\n", {"bad.png": b"not a png"}, ["cannot decode texture 'bad.png'", "map_Kd", "line 2"]),
    ("newmtl a\nmap_Kd cut.png\n", {"cut.png": png_bytes()[:40]}, ["cannot decode texture 'cut.png'"]),
    ("newmtl a\nmap_Kd -s 2 2 1 t.png\n", {"t.png": png_bytes()}, ["'-s 2 2 1 t.png'", "not found"]),
    ("newmtl a\nKd 1 nan 0\n", {}, ["line 2", "'Kd 1 nan 0'", "finite"]),
    ("newmtl a\nKd 1 2 0\n", {}, ["'Kd 1 2 0'", "0..1"]),
    ("newmtl a\nKd 1 0\n", {}, ["'Kd 1 0'", "1 or 3 numbers"]),
    ("newmtl a\nd -1\n", {}, ["'d -1'"]),
])
def test_hostile_mtl(tmp_path, mtl, files, needles):
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    (tmp_path / "m.mtl").write_text(mtl)
    _fails(_obj(tmp_path, "mtllib m.mtl\n" + TRI + "usemtl a\nf 1 2 3\n"), "m.mtl", *needles)


def test_missing_mtllib(tmp_path):
    _fails(_obj(tmp_path, "mtllib nope.mtl\n" + TRI + "f 1 2 3\n"), "'nope.mtl'", "not found", "h.obj")


PLY = "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\n" \
      "element face {f}\nproperty list uchar int vertex_indices\nend_header\n"


@pytest.mark.parametrize("data,needles", [
    (PLY.format(n=10**11, f=1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ["'vertex' count 100000000000", "bytes"]),
    (PLY.format(n=3, f=1).replace("ascii", "binary_little_endian") + "\0" * 20, ["'vertex' count 3", "36 bytes"]),
    (PLY.format(n=3, f=1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n", ["vertex index 9", "0..2"]),
    (PLY.format(n=3, f=1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", ["vertex index -1"]),
    (PLY.format(n=3, f=1) + "0 0 0\n3e38 0 0\n0 1 0\n3 0 1 2\n", ["vertex 1", "+-1e+12"]),
    (PLY.format(n=3, f=1).replace("property float z\n", "") + "0 0\n1 0\n0 1\n3 0 1 2\n", ["x, y and z"]),
    (PLY.format(n=3, f=1).replace("ascii", "utf8"), ["format"]),
    (PLY.format(n=3, f=1).replace("float x", "quad x") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ["'property quad x'"]),
    (PLY.format(n="-3", f=1), ["'element vertex -3'"]),
    ("ply\nformat ascii 1.0\nelement vertex 3\n", ["end_header"]),
    (PLY.format(n=3, f=1).replace("uchar int", "uchar float") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ["integer vertex indices"]),
    (PLY.format(n=3, f=1).replace("element face 1\n", "element face 1000000000\nproperty uchar q\n") + "0 0 0\n1 0 0\n0 1 0\n",
     ["'face'"]),
])
def test_hostile_ply(tmp_path, data, needles):
    p = tmp_path / "h.ply"
    p.write_bytes(data.encode())
    _fails(p, "h.ply", *needles)


def test_ply_latin1_comment_loads(tmp_path):
    p = tmp_path / "c.ply"
    p.write_bytes((PLY.format(n=3, f=1).replace("ply\n", "ply\ncomment caf\xe9\n", 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").encode("latin-1"))
    assert load_scene(p).triangle_count == 1


def _scene_json(tmp_path, obj) -> Path:
    write_gltf(tmp_path / "m.gltf", *gltf_doc())
    p = tmp_path / "scene.json"
    p.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return p


CAM = {"position": [0, 0, 1], "target": [0, 0, 0]}


@pytest.mark.parametrize("obj,needles", [
    ("[" * 100000 + "]" * 100000, ["nested too deeply"]),
    ('{"mesh": "m.gltf", "notes": ' + "{\"a\": " * 50000 + "1" + "}" * 50000 + "}", ["nested too deeply"]),
    ('{"mesh": "m.gltf", "camera": {"position": [0, 0, ' + "9" * 5000 + '], "target": [0, 0, 0]}}', ["integer of more than", "digits"]),
    ({"mesh": "m.gltf", "camera": {"position": [0, 0, 10**400], "target": [0, 0, 0]}}, ["camera.position", "3 finite numbers"]),
    ({"mesh": "m.gltf", "camera": {"position": [0, 0, 1e20], "target": [0, 0, 0]}}, ["camera.position", "1e+20", "+-1e+12"]),
    ({"mesh": "m.gltf", "camera": {"position": [1e6, 0, 0], "target": [1e6 + 1e-5, 0, 0]}}, ["camera.target", "float32"]),
    ({"mesh": "m.gltf", "camera": {**CAM, "vfov_deg": 1e-300}}, ["vfov_deg", "1e-300", "0.001"]),
    ({"mesh": "m.gltf", "camera": {**CAM, "vfov_deg": True}}, ["vfov_deg", "True"]),
    ({"mesh": "m.gltf", "camera": {**CAM, "aspect": 1e9}}, ["aspect", "1000000000.0", "1000"]),
    ({"mesh": "m.gltf", "camera": {**CAM, "up": [1e-200, 0, 0]}}, ["camera.up", "1e-200", "length"]),
    ({"mesh": "m.gltf", "camera": {**CAM, "fov": 40}}, ["camera: key 'fov'", "allowed position, target, up, vfov_deg, aspect"]),
    ({"mesh": "m.gltf", "lites": []}, ["key 'lites'", "allowed name, mesh, up, camera, lights, gaze_targets"]),
    ({"mesh": "m.gltf", "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [1, 1, 1], "color": 1}]},
     ["lights[0]: key 'color'", "allowed type, position, direction, intensity"]),
    ({"mesh": "m.gltf", "gaze_targets": [{"name": "a", "position": [0, 0, 0], "pos": 1}]}, ["gaze_targets[0]: key 'pos'"]),
    ('{"mesh": "m.gltf", "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [NaN, 1, 1]}]}', ["intensity", "nan"]),
    ('{"mesh": "m.gltf", "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [Infinity, 1, 1]}]}', ["intensity", "inf"]),
    ({"mesh": "m.gltf", "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [-1, 1, 1]}]}, ["intensity", "non-negative"]),
    ({"mesh": "m.gltf", "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [1e31, 1, 1]}]}, ["intensity", "1e+30"]),
    ({"mesh": "m.gltf", "lights": [{"type": "point", "position": [0, 3e38, 0], "intensity": [1, 1, 1]}]}, ["lights[0].position", "+-1e+12"]),
    ({"mesh": "m.gltf", "lights": [{"type": "directional", "direction": [1e-200, 1e-200, 0], "intensity": [1, 1, 1]}]},
     ["lights[0].direction", "1e-200", "length"]),
    ({"mesh": "m.gltf", "lights": [{"type": "directional", "direction": [1e-320, 0, 0], "intensity": [1, 1, 1]}]},
     ["lights[0].direction"]),
    ({"mesh": "m.gltf", "gaze_targets": [{"name": "a", "position": [0, float("inf"), 0]}]}, ["gaze_targets[0].position"]),
    ({"mesh": "m.gltf", "gaze_targets": "a"}, ["'gaze_targets'", "list"]),
    ({"mesh": "m.gltf", "lights": [5]}, ["lights[0]", "object"]),
    ({"mesh": ["m.gltf"]}, ["'mesh'", "['m.gltf']"]),
    ({"mesh": "m.gltf\u0000.glb"}, ["'mesh'"]),
    ({"mesh": "m.gltf", "name": None}, ["'name'", "None"]),
    ({"mesh": "m.gltf", "up": "y"}, ["'up'", "'y'"]),
    ('{"mesh": "m.gltf"', ["cannot parse"]),
    (b"\xff\xfe{}".decode("latin-1"), ["cannot parse"]),
])
def test_hostile_scene_json(tmp_path, obj, needles):
    p = _scene_json(tmp_path, obj)
    _fails(p, str(p), *needles)


def test_scene_json_descriptive_keys_are_allowed(tmp_path):
    p = _scene_json(tmp_path, {"mesh": "m.gltf", "title": "t", "notes": {"x": [1, 2]}, "units": "m", "triangles": 1,
                               "gaze_targets": [{"name": "a", "position": [0, 0, 0], "node": "n"}]})
    assert load_scene(p).gaze_targets[0].name == "a"


def test_subnormal_but_scaled_direction_normalises(tmp_path):
    # a direction with a tiny but usable length is normalised without underflow
    p = _scene_json(tmp_path, {"mesh": "m.gltf", "lights": [
        {"type": "directional", "direction": [0, -3e-6, -4e-6], "intensity": [1, 1, 1]}]})
    d = load_scene(p).lights[0].direction
    assert d == pytest.approx((0, -0.6, -0.8)) and np.isfinite(d).all()


def _png_header_only(w: int, h: int) -> bytes:
    """A PNG that claims w x h texels and holds none: only a decoder that reads the pixels notices."""
    import struct as st
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return st.pack(">I", len(data)) + kind + data + st.pack(">I", zlib.crc32(kind + data))

    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", st.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) + chunk(b"IEND", b"")


def test_oversized_textures_refused_before_decoding(tmp_path):
    (tmp_path / "huge.png").write_bytes(_png_header_only(60000, 50000))  # past PIL's own bomb limit
    (tmp_path / "big.png").write_bytes(_png_header_only(9000, 9000))  # under it, over ours
    j, data = gltf_doc(uvs=[[0, 0], [1, 0], [0, 1]])
    j["images"] = [{"uri": "huge.png"}]
    j["textures"] = [{"source": 0}]
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    _fails(write_gltf(tmp_path / "t.gltf", j, data), "t.gltf", "images[0]", "more than", "texels")
    j["images"] = [{"uri": "big.png"}]
    _fails(write_gltf(tmp_path / "t.gltf", j, data), "t.gltf", "images[0]", "9000x9000", "texels")
    for name, needle in (("huge.png", "more than"), ("big.png", "9000x9000")):
        (tmp_path / "m.mtl").write_text(f"newmtl a\nmap_Kd {name}\n")
        _fails(_obj(tmp_path, "mtllib m.mtl\n" + TRI + "usemtl a\nf 1 2 3\n"), repr(name), needle, "texels")
