"""Scene.input_files lists every file a load read, from any folder; same_file / is_input compare
outputs against them by resolved path and by inode; non-regular files are refused unopened."""

from __future__ import annotations

import json
import os
import signal
import socket
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fovray.errors import FovrayError
from fovray.scene import is_input, load_scene, same_file
from scene_files import gltf_doc, png_bytes, write_gltf


@pytest.fixture
def no_hang():
    """Fail instead of hanging: a blocking open of a FIFO would never return."""
    def on_alarm(signum, frame):
        raise TimeoutError("load_scene hung")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(30)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _one_line_error(path, *needles) -> str:
    with pytest.raises(FovrayError) as ei:
        load_scene(path)
    msg = str(ei.value)
    assert "\n" not in msg, msg
    for n in needles:
        assert str(n) in msg, (n, msg)
    return msg


def _obj_tree(root: Path) -> tuple[Path, set[str]]:
    """scenes/room/scene.json -> ../../assets/meshes/quad.obj -> mtl/quad.mtl -> ../../textures/t.png"""
    room = root / "scenes" / "room"
    meshes = root / "assets" / "meshes"
    (meshes / "mtl").mkdir(parents=True)
    (root / "assets" / "textures").mkdir()
    room.mkdir(parents=True)
    Image.fromarray(np.full((2, 2, 3), 200, np.uint8), "RGB").save(root / "assets" / "textures" / "t.png")
    (meshes / "mtl" / "quad.mtl").write_text("newmtl tex\nKd 0.5 0.5 0.5\nmap_Kd ../textures/t.png\n")
    (meshes / "quad.obj").write_text(
        "mtllib mtl/quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "usemtl tex\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n"
    )
    (room / "scene.json").write_text(json.dumps({"mesh": "../../assets/meshes/quad.obj", "name": "room"}))
    expected = {str(p.resolve()) for p in (room / "scene.json", meshes / "quad.obj", meshes / "mtl" / "quad.mtl",
                                          root / "assets" / "textures" / "t.png")}
    return room, expected


def test_input_files_obj_mesh_and_texture_in_other_folders(tmp_path):
    room, expected = _obj_tree(tmp_path)
    s = load_scene(room)
    assert s.textures and s.materials[0].texture == 0  # the texture really was used
    assert set(s.input_files) == expected and len(s.input_files) == len(expected)
    assert all(os.path.isabs(f) for f in s.input_files)
    # every one of them is recognised as an input, also through another spelling or a hard link
    tex = tmp_path / "assets" / "textures" / "t.png"
    assert is_input(room / ".." / ".." / "assets" / "textures" / "t.png", s.input_files) == str(tex.resolve())
    os.link(tex, tmp_path / "hardlink.png")
    assert is_input(tmp_path / "hardlink.png", s.input_files) == str(tex.resolve())
    os.symlink(room / "scene.json", tmp_path / "link.json")
    assert is_input(tmp_path / "link.json", s.input_files) == str((room / "scene.json").resolve())
    assert is_input(tmp_path / "new_output.png", s.input_files) is None
    assert not same_file(tmp_path / "new_output.png", tex)
    assert s.path == str(room / "scene.json")


def test_input_files_gltf_bin_and_images(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "tex.png").write_bytes(png_bytes())
    (tmp_path / "unused.png").write_bytes(png_bytes((0, 255, 0)))
    j, data = gltf_doc(uvs=[[0, 0], [1, 0], [0, 1]])
    j["images"] = [{"uri": "sub/tex.png"}, {"uri": "unused.png"}]  # trimesh reads both: both are inputs
    j["textures"] = [{"source": 0}]
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    p = write_gltf(tmp_path / "m.gltf", j, data, "bin")
    s = load_scene(p)
    assert len(s.textures) == 1
    want = {str(x.resolve()) for x in (p, tmp_path / "m.bin", sub / "tex.png", tmp_path / "unused.png")}
    assert set(s.input_files) == want
    glb = write_gltf(tmp_path / "m.glb", *gltf_doc(), "glb")
    assert load_scene(glb).input_files == (str(glb.resolve()),)
    assert load_scene("default").input_files == ()


def test_referenced_file_is_read_by_its_own_name_only(tmp_path):
    # trimesh's own resolver falls back to a file of the same base name elsewhere; ours does not
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 1 0 0\n")
    (tmp_path / "m.obj").write_text("mtllib sub/m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n")
    _one_line_error(tmp_path / "m.obj", "sub/m.mtl", "not found")


def test_input_files_unchanged_by_a_load(tmp_path):
    room, expected = _obj_tree(tmp_path)
    before = {f: (Path(f).read_bytes(), os.stat(f).st_mtime_ns) for f in expected}
    load_scene(room)
    assert {f: (Path(f).read_bytes(), os.stat(f).st_mtime_ns) for f in expected} == before


@pytest.mark.skipif(sys.platform == "win32", reason="FIFOs and sockets are POSIX")
def test_non_regular_files_are_refused_unopened(tmp_path, no_hang):
    os.mkfifo(tmp_path / "fifo.glb")
    _one_line_error(tmp_path / "fifo.glb", "fifo.glb", "FIFO", "regular file")
    for dev in ("/dev/zero", "/dev/null"):
        if os.path.exists(dev):
            _one_line_error(dev, dev, "character device", "regular file")
    os.symlink("/dev/zero", tmp_path / "zero.obj")
    _one_line_error(tmp_path / "zero.obj", "zero.obj", "character device")
    sock = socket.socket(socket.AF_UNIX)
    try:
        sock.bind(str(tmp_path / "s.ply"))
        _one_line_error(tmp_path / "s.ply", "s.ply", "socket")
    finally:
        sock.close()
    (tmp_path / "empty_dir").mkdir()
    _one_line_error(tmp_path / "empty_dir", "no scene.json", "empty_dir")
    (tmp_path / "fifo_dir").mkdir()
    os.mkfifo(tmp_path / "fifo_dir" / "scene.json")
    _one_line_error(tmp_path / "fifo_dir", "scene.json", "FIFO")
    # referenced by scene.json, by an OBJ (mtllib, map_Kd) and by a glTF (buffer, image)
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "scene.json").write_text(json.dumps({"mesh": "../fifo.glb"}))
    _one_line_error(tmp_path / "a", "fifo.glb", "FIFO", "referenced by")
    os.mkfifo(tmp_path / "f.mtl")
    (tmp_path / "m.obj").write_text("mtllib f.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    _one_line_error(tmp_path / "m.obj", "f.mtl", "FIFO")
    (tmp_path / "ok.mtl").write_text("newmtl a\nmap_Kd /dev/zero\n")
    (tmp_path / "n.obj").write_text("mtllib ok.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n")
    _one_line_error(tmp_path / "n.obj", "/dev/zero", "character device")
    j, data = gltf_doc()
    p = write_gltf(tmp_path / "g.gltf", j, data, "bin")
    (tmp_path / "g.bin").unlink()
    os.mkfifo(tmp_path / "g.bin")
    _one_line_error(p, "g.bin", "FIFO")
    j, data = gltf_doc()
    j["images"] = [{"uri": "fifo.glb"}]  # read where a material's texture uses it (an unused image is not read)
    j["textures"] = [{"source": 0}]
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    _one_line_error(write_gltf(tmp_path / "h.gltf", j, data), "fifo.glb", "FIFO")


def test_wrong_argument_types():
    for bad in (3, b"scene.glb", ["a"]):
        with pytest.raises(FovrayError, match="not usable"):
            load_scene(bad)
    with pytest.raises(FovrayError, match="decode_srgb"):
        load_scene(Path("x.glb"), decode_srgb="no")
