"""Scene loading: OBJ (+ MTL, map_Kd) and PLY through trimesh, and the built-in room."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from PIL import Image

from fovray.scene import default_scene, load_scene

TEXELS = np.array(
    [[[255, 0, 0, 255], [0, 255, 0, 255]],  # top row: red, green
     [[0, 0, 255, 255], [128, 128, 128, 255]]],  # bottom row: blue, grey
    np.uint8,
)


def _face_normals(scene):
    v = scene.vertices.astype(np.float64)
    i = scene.indices
    n = np.cross(v[i[:, 1]] - v[i[:, 0]], v[i[:, 2]] - v[i[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


# ---------------------------------------------------------------------------------------------
# OBJ and PLY


def test_obj_with_mtl_and_texture(tmp_path):
    Image.fromarray(TEXELS[..., :3], "RGB").save(tmp_path / "t.png")
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 0.8 0.1 0.1\n\nnewmtl tex\nKd 0.5 0.5 0.5\nmap_Kd t.png\n")
    (tmp_path / "m.obj").write_text(
        "mtllib m.mtl\n"
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "usemtl red\nf 1/1 2/2 3/3\n"
        "usemtl tex\nf 1/1 3/3 4/4\n"
    )
    s = load_scene(tmp_path / "m.obj")
    assert s.triangle_count == 2 and s.normals is None
    by_name = {m.name: m for m in s.materials}
    assert by_name["red"].base_color == pytest.approx((0.8, 0.1, 0.1, 1.0)) and by_name["red"].texture == -1
    assert by_name["tex"].texture == 0
    np.testing.assert_allclose(s.textures[0][0, 0], [1, 0, 0, 1])  # top-left red
    # OBJ vt is v-up: vertex (0, 1, 0) with vt (0, 1) is the image's top-left -> glTF uv (0, 0)
    tex_tri = int(np.flatnonzero(s.tri_material == s.materials.index(by_name["tex"]))[0])
    for k in s.indices[tex_tri]:
        x, y, _ = s.vertices[k]
        np.testing.assert_allclose(s.uvs[k], [x, 1 - y], atol=1e-6)


def test_obj_with_normals(tmp_path):
    (tmp_path / "n.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n")
    s = load_scene(tmp_path / "n.obj")
    assert s.normals is not None
    np.testing.assert_allclose(s.normals, np.tile([0, 0, 1], (3, 1)), atol=1e-6)
    assert len(s.materials) == 1 and s.materials[0].texture == -1


PLY_HEADER = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"


def test_ply_loads_with_default_grey(tmp_path):
    (tmp_path / "q.ply").write_text(
        PLY_HEADER + "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0 255 0 0\n1 0 0 255 0 0\n1 1 0 255 0 0\n0 1 0 255 0 0\n3 0 1 2\n3 0 2 3\n"
    )
    s = load_scene(tmp_path / "q.ply")
    assert s.triangle_count == 2 and s.normals is None and s.uvs is None
    assert len(s.materials) == 1 and s.materials[0].base_color == pytest.approx((0.8, 0.8, 0.8, 1.0))
    np.testing.assert_allclose(s.bounds[1], [1, 1, 0])


def test_binary_ply_with_normals(tmp_path):
    head = (
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()
    v = np.array([[0, 0, 0, 0, 0, 1], [1, 0, 0, 0, 0, 1], [0, 1, 0, 0, 0, 1]], "<f4").tobytes()
    f = struct.pack("<B3i", 3, 0, 1, 2)
    (tmp_path / "b.ply").write_bytes(head + v + f)
    s = load_scene(tmp_path / "b.ply")
    assert s.triangle_count == 1
    np.testing.assert_allclose(s.normals, np.tile([0, 0, 1], (3, 1)), atol=1e-6)


# ---------------------------------------------------------------------------------------------
# the built-in scene


def test_default_scene():
    s = default_scene()
    assert load_scene(None).triangle_count == s.triangle_count == load_scene("default").triangle_count
    assert s.path is None and s.name == "default"
    reds = [m for m in s.materials if m.base_color[0] > 0.5 and max(m.base_color[1:3]) < 0.2]
    assert reds, "a red-ish material"
    assert sorted(l.kind for l in s.lights) == ["directional", "point"]
    assert s.camera is not None and 40 <= s.camera.vfov_deg <= 60
    lo, hi = s.bounds
    assert 3.9 <= hi[0] - lo[0] <= 4.3 and 2.4 <= hi[1] - lo[1] <= 2.7 and 3.9 <= hi[2] - lo[2] <= 4.3
    # the camera looks at the vase from a desk-sized distance, the vase top is in view
    g = s.gaze_target("red_vase_top").position
    pos, tgt = np.array(s.camera.position), np.array(s.camera.target)
    to_g = np.subtract(g, pos)
    assert 0.5 < np.linalg.norm(to_g) < 2.0
    cosang = np.dot(to_g, tgt - pos) / np.linalg.norm(to_g) / np.linalg.norm(tgt - pos)
    assert math.degrees(math.acos(min(1.0, cosang))) < s.camera.vfov_deg / 2
    # the vase top is the red material's highest point
    red_ids = [k for k, m in enumerate(s.materials) if m in reds]
    vase_verts = s.vertices[np.unique(s.indices[np.isin(s.tri_material, red_ids)])]
    assert vase_verts[:, 1].max() == pytest.approx(g[1], abs=1e-5)
    # smooth vertex normals, unit length, on the same side as the winding
    assert s.normals is not None
    np.testing.assert_allclose(np.linalg.norm(s.normals, axis=1), 1.0, atol=1e-5)
    fn = _face_normals(s)
    vn = s.normals[s.indices].mean(axis=1)
    assert (np.einsum("ij,ij->i", fn, vn) > 0.5).all()
    # deterministic
    t = default_scene()
    np.testing.assert_array_equal(s.vertices, t.vertices)
    np.testing.assert_array_equal(s.normals, t.normals)
    assert s.summary() == {"path": None, "name": "default", "triangles": s.triangle_count,
                           "bounds": [lo.tolist(), hi.tolist()]}
