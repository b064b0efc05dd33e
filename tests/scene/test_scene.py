"""Scene loading: shared scenes, glTF written on the fly, bad input (OBJ, PLY and the built-in room: test_scene_obj_ply.py)."""

from __future__ import annotations

import base64
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fovray.errors import FovrayError
from fovray.scene import load_scene, srgb_to_linear

SHARED_DIR = Path(__file__).resolve().parents[2].parent / "shared"

# ---------------------------------------------------------------------------------------------
# helpers


def _face_normals(scene):
    v = scene.vertices.astype(np.float64)
    i = scene.indices
    n = np.cross(v[i[:, 1]] - v[i[:, 0]], v[i[:, 2]] - v[i[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _raises_one_line(path_or_none, *needles, **kw) -> str:
    with pytest.raises(FovrayError) as ei:
        load_scene(path_or_none, **kw)
    msg = str(ei.value)
    assert "\n" not in msg and "\r" not in msg, msg
    for n in needles:
        assert str(n) in msg, (n, msg)
    return msg


def _write_gltf(path: Path, positions, indices, normals=None, nodes=None, extra=None):
    """A minimal .gltf with one embedded base64 buffer and one mesh (primitive 0)."""
    pos = np.asarray(positions, np.float32)
    idx = np.asarray(indices, np.uint32).reshape(-1)
    blobs = [idx.tobytes(), pos.tobytes()]
    if normals is not None:
        blobs.append(np.asarray(normals, np.float32).tobytes())
    views, off = [], 0
    for b in blobs:
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(b)})
        off += len(b)
    data = b"".join(blobs)
    accessors = [
        {"bufferView": 0, "componentType": 5125, "count": int(idx.size), "type": "SCALAR"},
        {"bufferView": 1, "componentType": 5126, "count": int(pos.shape[0]), "type": "VEC3",
         "min": np.nan_to_num(pos.min(0)).tolist(), "max": np.nan_to_num(pos.max(0)).tolist()},
    ]
    attrs = {"POSITION": 1}
    if normals is not None:
        accessors.append({"bufferView": 2, "componentType": 5126, "count": int(pos.shape[0]), "type": "VEC3"})
        attrs["NORMAL"] = 2
    j = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
        "bufferViews": views,
        "accessors": accessors,
        "materials": [{"name": "m", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1.0]}}],
        "meshes": [{"primitives": [{"attributes": attrs, "indices": 0, "material": 0}]}],
        "nodes": nodes if nodes is not None else [{"mesh": 0}],
    }
    j["scenes"] = [{"nodes": [k for k in range(len(j["nodes"])) if not any(k in n.get("children", []) for n in j["nodes"])]}]
    j["scene"] = 0
    if extra:
        j.update(extra)
    path.write_text(json.dumps(j))
    return path


# ---------------------------------------------------------------------------------------------
# the shared scenes


def _shared_names():
    d = SHARED_DIR / "scenes"
    names = sorted(p.name for p in d.iterdir() if (p / "scene.json").is_file()) if d.is_dir() else []
    return names or ["(none)"]


@pytest.mark.parametrize("name", _shared_names())
def test_shared_scene_matches_its_json(shared_scenes_dir, name):
    d = shared_scenes_dir / name
    if not (d / "scene.json").is_file():
        pytest.skip(f"no scene.json in {d}")
    meta = json.loads((d / "scene.json").read_text())
    s = load_scene(d)
    assert s.name == meta["name"]
    assert s.triangle_count == meta["triangles"]
    lo, hi = s.bounds
    np.testing.assert_allclose(lo, meta["bounds"][0], atol=1e-3)
    np.testing.assert_allclose(hi, meta["bounds"][1], atol=1e-3)
    assert s.vertices.dtype == np.float32 and s.indices.dtype == np.int32 and s.tri_material.dtype == np.int32
    assert s.tri_material.shape == (s.triangle_count,)
    assert 0 <= s.tri_material.min() and s.tri_material.max() < len(s.materials)
    for m in s.materials:
        assert -1 <= m.texture < len(s.textures)
    for t in s.textures:
        assert t.ndim == 3 and t.shape[2] == 4 and t.dtype == np.float32
    if s.uvs is not None:
        assert s.uvs.shape == (s.vertices.shape[0], 2)
    # these files store no normals (see their notes): face normals, not trimesh's lazily made ones
    assert s.normals is None
    cam = meta["camera"]
    np.testing.assert_allclose(s.camera.position, cam["position"])
    np.testing.assert_allclose(s.camera.target, cam["target"])
    np.testing.assert_allclose(s.camera.up, cam["up"])
    assert s.camera.vfov_deg == pytest.approx(cam["vfov_deg"])
    assert s.camera.aspect == pytest.approx(cam["aspect"])
    assert [l.kind for l in s.lights] == [l["type"] for l in meta["lights"]]
    for l, lj in zip(s.lights, meta["lights"]):
        np.testing.assert_allclose(l.intensity, lj["intensity"])
        if l.kind == "point":
            np.testing.assert_allclose(l.position, lj["position"])
        else:
            np.testing.assert_allclose(l.direction, lj["direction"], atol=1e-4)
    assert [(g.name, list(g.position)) for g in s.gaze_targets] == [(g["name"], g["position"]) for g in meta["gaze_targets"]]
    summary = s.summary()
    assert summary["name"] == name and summary["triangles"] == meta["triangles"]
    assert summary["path"] == str(d / "scene.json")
    json.dumps(summary)  # serialisable as a sidecar


def test_shared_glb_direct_and_json_agree(shared_scenes_dir):
    d = shared_scenes_dir / "cornell_box"
    if not d.is_dir():
        pytest.skip("cornell_box not in ../shared/scenes")
    a = load_scene(d / "scene.glb")
    b = load_scene(d / "scene.json")
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.name == "scene" and b.name == "cornell_box"
    assert a.lights and a.camera is not None  # defaults were added for the bare mesh


def test_shared_textured_scene_is_srgb_decoded(shared_scenes_dir):
    d = shared_scenes_dir / "spot_cow"
    if not d.is_dir():
        pytest.skip("spot_cow not in ../shared/scenes")
    lin = load_scene(d)
    raw = load_scene(d, decode_srgb=False)
    assert lin.textures and lin.uvs is not None
    np.testing.assert_allclose(lin.textures[0][..., :3], srgb_to_linear(raw.textures[0][..., :3]), atol=1e-5)


# ---------------------------------------------------------------------------------------------
# glTF written in the test


TEXELS = np.array(
    [[[255, 0, 0, 255], [0, 255, 0, 255]],  # top row: red, green
     [[0, 0, 255, 255], [128, 128, 128, 255]]],  # bottom row: blue, grey
    np.uint8,
)


def _textured_quad_glb(tmp_path: Path) -> tuple[Path, np.ndarray]:
    import trimesh

    img = Image.fromarray(TEXELS, "RGBA")
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    uv = v[:, :2].copy()  # trimesh's convention: v up, so local (0, 1) is the image's top-left
    mat = trimesh.visual.material.PBRMaterial(baseColorTexture=img, baseColorFactor=[255, 255, 255, 255])
    mesh = trimesh.Trimesh(v, f, visual=trimesh.visual.TextureVisuals(uv=uv, material=mat), process=False)
    T = trimesh.transformations.translation_matrix([1.0, 2.0, 3.0]) @ np.diag([2.0, 3.0, 1.0, 1.0])
    sc = trimesh.Scene()
    sc.add_geometry(mesh, node_name="quad", transform=T)
    path = tmp_path / "quad.glb"
    path.write_bytes(sc.export(file_type="glb"))
    return path, T


def test_gltf_node_transform_texture_and_uv_convention(tmp_path):
    path, T = _textured_quad_glb(tmp_path)
    before = path.read_bytes()
    s = load_scene(path)
    assert path.read_bytes() == before  # input untouched
    assert s.triangle_count == 2
    lo, hi = s.bounds
    np.testing.assert_allclose(lo, [1, 2, 3], atol=1e-6)
    np.testing.assert_allclose(hi, [3, 5, 3], atol=1e-6)
    assert s.normals is None  # the file has no NORMAL attribute
    assert len(s.textures) == 1 and s.textures[0].shape == (2, 2, 4)
    (mat,) = s.materials
    assert mat.texture == 0 and mat.base_color == pytest.approx((1, 1, 1, 1))
    # glTF convention: u = local x, v = 1 - local y (v grows downwards from the top-left)
    local = (s.vertices.astype(np.float64) - T[:3, 3]) / np.diag(T)[:3]
    np.testing.assert_allclose(s.uvs[:, 0], local[:, 0], atol=1e-6)
    np.testing.assert_allclose(s.uvs[:, 1], 1.0 - local[:, 1], atol=1e-6)
    # the texel at uv (0.25, 0.25) is the image's top-left texel (red), decoded sRGB -> linear
    tex = s.textures[0]
    h, w = tex.shape[:2]
    u, v = 0.25, 0.25
    np.testing.assert_allclose(tex[int(v * h), int(u * w)], [1, 0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(tex[1, 0], [0, 0, 1, 1], atol=1e-6)  # bottom-left blue
    np.testing.assert_allclose(tex[1, 1, :3], srgb_to_linear(128 / 255) * np.ones(3), atol=1e-6)
    assert tex[1, 1, 0] == pytest.approx(0.2158605, abs=1e-5)
    # the world-space top-left corner of the quad carries uv (0, 0)
    top_left = np.array([1.0, 5.0, 3.0])
    k = int(np.argmin(np.linalg.norm(s.vertices - top_left, axis=1)))
    np.testing.assert_allclose(s.uvs[k], [0, 0], atol=1e-6)
    raw = load_scene(path, decode_srgb=False)
    assert raw.textures[0][1, 1, 0] == pytest.approx(128 / 255)


def _lights_camera_gltf(tmp_path: Path) -> Path:
    s2 = math.sqrt(0.5)
    nodes = [
        {"name": "tri", "mesh": 0, "scale": [2.0, 1.0, 1.0], "children": [1]},
        {"name": "mirrored_child", "mesh": 0, "scale": [-0.5, 1.0, 1.0], "translation": [0, 0, -3]},
        {"name": "cam_turned", "camera": 0, "translation": [0, 1, 5], "rotation": [0, s2, 0, s2]},
        {"name": "cam_second", "camera": 0, "translation": [9, 9, 9]},
        {"name": "bulb", "translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"name": "sun", "rotation": [-s2, 0, 0, s2], "extensions": {"KHR_lights_punctual": {"light": 1}}},
    ]
    extra = {
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.01}}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1.0, 0.5, 0.25], "intensity": 4.0},
            {"type": "directional", "color": [1.0, 1.0, 1.0], "intensity": 2.5},
        ]}},
    }
    pos = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    n = np.full((3, 3), 1 / math.sqrt(3))
    return _write_gltf(tmp_path / "lit.gltf", pos, [0, 1, 2], normals=n, nodes=nodes, extra=extra)


def test_gltf_punctual_lights_camera_and_normals(tmp_path):
    s = load_scene(_lights_camera_gltf(tmp_path))
    assert s.triangle_count == 2
    # camera: first camera node; glTF cameras look down -Z, rotated +90 deg about Y -> looks along -X
    cam = s.camera
    np.testing.assert_allclose(cam.position, [0, 1, 5], atol=1e-9)
    fwd = np.subtract(cam.target, cam.position)
    np.testing.assert_allclose(fwd / np.linalg.norm(fwd), [-1, 0, 0], atol=1e-9)
    np.testing.assert_allclose(cam.up, [0, 1, 0], atol=1e-9)
    assert cam.vfov_deg == pytest.approx(math.degrees(0.8)) and cam.aspect == pytest.approx(1.5)
    # lights: intensity = colour * intensity; directional travels along the node's -Z
    point, sun = s.lights
    assert point.kind == "point" and sun.kind == "directional"
    np.testing.assert_allclose(point.position, [1, 2, 3])
    np.testing.assert_allclose(point.intensity, [4, 2, 1])
    np.testing.assert_allclose(sun.direction, [0, -1, 0], atol=1e-9)
    np.testing.assert_allclose(sun.intensity, [2.5, 2.5, 2.5])
    # normals: inverse transpose of scale (2, 1, 1) maps (1, 1, 1) to (1, 2, 2) / 3
    assert s.normals is not None and s.normals.shape == s.vertices.shape
    first = s.tri_material == 0
    np.testing.assert_allclose(s.normals[:3], np.tile([1 / 3, 2 / 3, 2 / 3], (3, 1)), atol=1e-6)
    assert first.all()
    # the mirrored child (world scale (-1, 1, 1)) keeps winding and normals on the same side
    fn = _face_normals(s)
    vn = s.normals[s.indices].mean(axis=1)
    assert (np.einsum("ij,ij->i", fn, vn) > 0.99).all()
    np.testing.assert_allclose(s.normals[3], np.array([-1, 1, 1]) / math.sqrt(3), atol=1e-6)


def test_gltf_mixed_normals_unwelds_faceted_primitives(tmp_path):
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    path = _write_gltf(tmp_path / "mixed.gltf", pos, [0, 1, 2, 1, 3, 2], normals=np.tile([0, 0, 1.0], (4, 1)))
    j = json.loads(path.read_text())
    # second mesh: same positions/indices, no NORMAL, translated
    j["meshes"].append({"primitives": [{"attributes": {"POSITION": 1}, "indices": 0}]})
    j["nodes"].append({"mesh": 1, "translation": [5, 0, 0], "rotation": [0, 1, 0, 0]})  # 180 deg about Y
    j["scenes"][0]["nodes"].append(1)
    path.write_text(json.dumps(j))
    s = load_scene(path)
    assert s.triangle_count == 4
    assert s.normals is not None
    assert s.vertices.shape[0] == 4 + 6  # the faceted primitive was unwelded
    fn = _face_normals(s)
    vn = s.normals[s.indices].mean(axis=1)
    np.testing.assert_allclose(np.einsum("ij,ij->i", fn, vn), 1.0, atol=1e-6)
    assert s.materials[s.tri_material[-1]].name == "default"  # primitive without material



def test_gltf_mesh_under_camera_node_and_exact_base_color(tmp_path):
    # trimesh's own scene graph drops the first camera node and with it this child: we walk the JSON
    nodes = [{"name": "cam", "camera": 0, "translation": [0, 0, 10], "children": [1]},
             {"name": "tri", "mesh": 0, "translation": [1, 0, 0]}]
    extra = {"cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}]}
    p = _write_gltf(tmp_path / "camchild.gltf", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 1, 2], nodes=nodes, extra=extra)
    j = json.loads(p.read_text())
    j["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = [0.003, 0.123456, 0.5, 0.75]
    p.write_text(json.dumps(j))
    s = load_scene(p)
    np.testing.assert_allclose(s.bounds[0], [1, 0, 10])
    np.testing.assert_allclose(s.bounds[1], [2, 1, 10])
    assert s.camera.position == (0, 0, 10) and s.camera.aspect is None
    assert s.materials[0].base_color == (0.003, 0.123456, 0.5, 0.75)  # not quantised to 8 bits


def _set(path, value):
    def edit(j):
        *head, last = path
        d = j
        for k in head:
            d = d[k]
        d[last] = value
    return edit


@pytest.mark.parametrize("edit,needles", [
    (_set(["extensionsRequired"], ["KHR_materials_transmission"]), ["KHR_materials_transmission", "not supported"]),
    (_set(["extensionsRequired"], ["EXT_meshopt_compression"]), ["EXT_meshopt_compression", "not supported"]),
    (_set(["extensionsRequired"], ["KHR_texture_basisu"]), ["KHR_texture_basisu", "KTX2/BasisU", "not supported"]),
    (_set(["accessors", 1, "sparse"], {"count": 1, "indices": {"bufferView": 0, "componentType": 5125},
                                       "values": {"bufferView": 1, "byteOffset": 1 << 20}}), ["sparse", "accessors[1]", "not usable"]),
    (_set(["materials", 0, "pbrMetallicRoughness", "baseColorTexture"], {"index": 0, "texCoord": 1}), ["TEXCOORD_1", "TEXCOORD_0"]),
    (_set(["asset", "version"], "1.0"), ["version 1.0", "2.0"]),
])
def test_gltf_unsupported_features(tmp_path, edit, needles):
    p = _write_gltf(tmp_path / "u.gltf", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 1, 2])
    j = json.loads(p.read_text())
    edit(j)
    p.write_text(json.dumps(j))
    _raises_one_line(p, "u.gltf", *needles)


def test_gltf_quantized_uvs_and_broken_image(tmp_path, capsys):
    p = _write_gltf(tmp_path / "q.gltf", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 1, 2])
    j = json.loads(p.read_text())
    j["accessors"].append({"bufferView": 0, "componentType": 5123, "normalized": True, "count": 3, "type": "VEC2"})
    j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = len(j["accessors"]) - 1
    p.write_text(json.dumps(j))
    s = load_scene(p)  # KHR_mesh_quantization: unsigned shorts / 65535
    assert s.uvs is not None and s.uvs.dtype == np.float32 and (0 <= s.uvs).all() and (s.uvs <= 1).all()
    j["meshes"][0]["primitives"][0]["attributes"].pop("TEXCOORD_0")
    j["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(b"not a png").decode()}]
    j["textures"] = [{"source": 0}]
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    p.write_text(json.dumps(j))
    _raises_one_line(p, "q.gltf", "cannot decode", "material 0")
    assert "Traceback" not in capsys.readouterr().err  # trimesh's own log of the bad image is muted

def test_bare_mesh_gets_framing_camera_and_default_lights(tmp_path):
    pos = [[-1, -1, 0], [1, -1, 0], [0, 1, 0]]
    s = load_scene(_write_gltf(tmp_path / "bare.gltf", pos, [0, 1, 2]))
    cam = s.camera
    c = np.array([0.0, 0.0, 0.0])
    np.testing.assert_allclose(cam.target, c)
    r = math.sqrt(2 * 2 + 2 * 2 + 0) / 2
    assert cam.position[2] > 0 and np.linalg.norm(np.subtract(cam.position, c)) >= r / math.sin(math.radians(22.5)) - 1e-9
    assert cam.vfov_deg == 45
    kinds = sorted(l.kind for l in s.lights)
    assert kinds == ["directional", "point"]
    point = next(l for l in s.lights if l.kind == "point")
    assert point.position[1] > 0 and point.position[2] > 0  # above-front
    assert s.gaze_targets == []


def test_scene_json_overrides_gltf_camera_and_lights(tmp_path):
    _lights_camera_gltf(tmp_path)
    (tmp_path / "scene.json").write_text(json.dumps({
        "name": "lit", "mesh": "lit.gltf",
        "camera": {"position": [0, 0, 4], "target": [0, 0, 0], "vfov_deg": 30},
        "lights": [{"type": "directional", "direction": [0, 0, -2], "intensity": [1, 1, 1]}],
        "gaze_targets": [{"name": "tip", "position": [0, 1, 0]}],
    }))
    s = load_scene(tmp_path)
    assert s.name == "lit" and s.camera.position == (0, 0, 4) and s.camera.vfov_deg == 30
    assert s.camera.aspect is None and s.camera.up == (0, 1, 0)
    assert len(s.lights) == 1 and s.lights[0].direction == (0, 0, -1)
    assert s.gaze_target("tip").position == (0, 1, 0)
    with pytest.raises(FovrayError, match="'nose'.*tip"):
        s.gaze_target("nose")
    # without camera/lights in the json, the glTF's own are kept
    (tmp_path / "scene.json").write_text(json.dumps({"mesh": "lit.gltf"}))
    s = load_scene(tmp_path / "scene.json")
    assert s.name == tmp_path.name and len(s.lights) == 2 and s.camera.position == pytest.approx((0, 1, 5))


# ---------------------------------------------------------------------------------------------
# bad input: one FovrayError line naming the bad value


def test_missing_file(tmp_path):
    p = tmp_path / "nope.glb"
    _raises_one_line(p, "scene file not found", str(p))
    _raises_one_line(str(tmp_path / "nope.json"), "scene file not found", "nope.json")


def test_directory_without_scene_json(tmp_path):
    _raises_one_line(tmp_path, "scene.json", str(tmp_path))


def test_unsupported_extension(tmp_path):
    p = tmp_path / "model.fbx"
    p.write_bytes(b"x")
    _raises_one_line(p, "'.fbx'", ".glb", ".gltf", ".obj", ".ply", ".json")


@pytest.mark.parametrize("name,data", [
    ("junk.glb", b"this is not a glb at all, just bytes"),
    ("trunc.glb", b"glTF" + struct.pack("<II", 2, 1000) + struct.pack("<I4s", 50, b"JSON") + b"{"),
    ("junk.gltf", b"{not json"),
    ("junk.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\nzz\n"),
    ("junk.json", b"{\"mesh\": "),
])
def test_corrupt_files(tmp_path, name, data):
    p = tmp_path / name
    p.write_bytes(data)
    _raises_one_line(p, name)
    assert p.read_bytes() == data


def test_gltf_bad_index_and_missing_buffer(tmp_path):
    p = _write_gltf(tmp_path / "badidx.gltf", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 1, 7])
    _raises_one_line(p, "badidx.gltf", "7")
    j = json.loads(p.read_text())
    j["buffers"][0]["uri"] = "missing.bin"
    p.write_text(json.dumps(j))
    _raises_one_line(p, "missing.bin")


def test_empty_mesh(tmp_path):
    p = tmp_path / "empty.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    _raises_one_line(p, "0 triangles", "empty.obj")
    p = _write_gltf(tmp_path / "empty.gltf", [[0, 0, 0]], [], nodes=[])
    _raises_one_line(p, "0 triangles", "empty.gltf")


def test_nan_vertices(tmp_path):
    p = _write_gltf(tmp_path / "nan.gltf", [[0, 0, 0], [np.nan, 0, 0], [0, np.inf, 0]], [0, 1, 2])
    _raises_one_line(p, "nan.gltf", "NaN/inf", "vertex 1", "finite")


def _json_scene(tmp_path, obj) -> Path:
    _write_gltf(tmp_path / "m.gltf", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 1, 2])
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(obj))
    return p


@pytest.mark.parametrize("obj,needles", [
    ({"camera": None}, ["'mesh'"]),
    ({"mesh": 5}, ["'mesh'", "5"]),
    ({"mesh": "m.fbx"}, ["'m.fbx'", ".glb"]),
    ({"mesh": "m.gltf", "lights": [{"type": "spot", "position": [0, 0, 0], "intensity": [1, 1, 1]}]}, ["'spot'", "point", "directional"]),
    ({"mesh": "m.gltf", "lights": {"type": "point"}}, ["'lights'", "list"]),
    ({"mesh": "m.gltf", "lights": [{"type": "point", "position": [1, 2], "intensity": [1, 1, 1]}]}, ["lights[0].position", "[1, 2]", "3"]),
    ({"mesh": "m.gltf", "lights": [{"type": "directional", "direction": [0, 0, 0], "intensity": [1, 1, 1]}]}, ["lights[0].direction", "[0, 0, 0]"]),
    ({"mesh": "m.gltf", "lights": [{"type": "point", "position": [0, 0, 0], "intensity": ["a", 1, 1]}]}, ["intensity", "'a'"]),
    ({"mesh": "m.gltf", "camera": {"position": [0, 0, 1], "target": [0, 0, 0], "vfov_deg": "wide"}}, ["vfov_deg", "'wide'", "(0, 180)"]),
    ({"mesh": "m.gltf", "camera": {"position": [0, 0, 1], "target": [0, 0, 0], "vfov_deg": 200}}, ["vfov_deg", "200"]),
    ({"mesh": "m.gltf", "camera": {"position": [0, 0, 1]}}, ["'target'"]),
    ({"mesh": "m.gltf", "camera": {"position": [0, 0, "x"], "target": [0, 0, 0]}}, ["camera.position", "'x'", "3 finite numbers"]),
    ({"mesh": "m.gltf", "camera": {"position": [0, 0, 1], "target": [0, 0, 0], "aspect": -1}}, ["aspect", "-1"]),
    ({"mesh": "m.gltf", "camera": [0, 0, 1]}, ["'camera'", "[0, 0, 1]"]),
    ({"mesh": "m.gltf", "gaze_targets": [{"name": "a", "position": [0, True, 0]}]}, ["gaze_targets[0].position", "True"]),
    ({"mesh": "m.gltf", "gaze_targets": [{"position": [0, 0, 0]}]}, ["gaze_targets[0].name", "None"]),
    ({"mesh": "m.gltf", "up": [0, 0]}, ["'up'", "[0, 0]"]),
    ({"mesh": "m.gltf", "name": 3}, ["'name'", "3"]),
    ({"mesh": "gone.glb"}, ["mesh file not found", "gone.glb"]),
])
def test_bad_scene_json(tmp_path, obj, needles):
    p = _json_scene(tmp_path, obj)
    _raises_one_line(p, str(p), *needles)


def test_scene_json_top_level_not_object(tmp_path):
    p = tmp_path / "list.json"
    p.write_text("[1, 2, 3]")
    _raises_one_line(p, "list.json", "object", "list")
