"""`load_scene`: from a path (scene.json, a directory holding one, or a mesh file) to a Scene."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import FovrayError
from .files import MAX_MESH_BYTES, SceneFiles, regular_file
from .gltf import load_gltf
from .model import Scene, add_missing_camera_and_lights, check_geometry
from .room import default_scene
from .scene_json import MESH_EXTENSIONS, read_scene_json
from .trimesh_formats import load_trimesh_file
from .values import one_line, short

SCENE_EXTENSIONS = (".json",) + MESH_EXTENSIONS


def load_scene(path: str | os.PathLike | None, *, decode_srgb: bool = True) -> Scene:
    """Load a scene.

    `path` is None or "default" (the built-in room), a directory holding scene.json, a scene.json
    file, or a mesh file (.glb, .gltf, .obj, .ply). A scene.json's camera, lights and gaze targets
    win over the mesh file's own. Without lights a headlight pair is added; without a camera one
    frames the bounds. `decode_srgb=False` keeps colour textures as stored (no sRGB -> linear).
    Every file read is listed in `Scene.input_files`.
    """
    if path is None or (isinstance(path, str) and path == "default"):
        return default_scene()
    if not isinstance(path, (str, os.PathLike)) or isinstance(os.fspath(path), bytes):
        raise FovrayError(f"scene {short(path)} is not usable: allowed a path (str or os.PathLike), 'default' or None")
    if not isinstance(decode_srgb, bool):
        raise FovrayError(f"decode_srgb {short(decode_srgb)} is not usable: allowed True or False")
    p = Path(os.fspath(path))
    files = SceneFiles()
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise FovrayError(f"scene file not found: {p}") from None
    except (OSError, ValueError) as e:
        raise FovrayError(f"scene file {p} cannot be read: {one_line(e)}") from None
    if stat.S_ISDIR(st.st_mode):
        j = p / "scene.json"
        if not os.path.lexists(j):
            raise FovrayError(f"scene directory has no scene.json: {p} (pass a scene.json, a mesh file or 'default')")
        return _from_json(j, decode_srgb, files)
    regular_file(p, "scene file")
    ext = p.suffix.lower()
    if ext not in SCENE_EXTENSIONS:
        raise FovrayError(
            f"unsupported scene file extension {p.suffix or '(none)'!r} for {p}: "
            f"allowed {', '.join(SCENE_EXTENSIONS)}, a directory with scene.json, or 'default'"
        )
    if ext == ".json":
        return _from_json(p, decode_srgb, files)
    scene = load_mesh_file(p, decode_srgb, files)
    scene.name = p.stem
    scene.path = str(p)
    add_missing_camera_and_lights(scene)
    scene.input_files = files.paths
    return scene


def _from_json(p: Path, decode_srgb: bool, files: SceneFiles) -> Scene:
    desc = read_scene_json(p, files)
    try:
        regular_file(desc.mesh, "mesh file")
    except FovrayError as e:
        raise FovrayError(f"{e} (referenced by {p})") from None
    scene = load_mesh_file(desc.mesh, decode_srgb, files)
    scene.name = desc.name
    scene.path = str(p)
    if desc.up is not None:
        scene.up = desc.up
    if desc.camera is not None:
        scene.camera = desc.camera
    if desc.lights:  # an empty list means "none given": the defaults below apply
        scene.lights = desc.lights
    if desc.gaze_targets is not None:
        scene.gaze_targets = desc.gaze_targets
    if desc.environment is not None:
        scene.environment = desc.environment
    add_missing_camera_and_lights(scene)
    scene.input_files = files.paths
    return scene


def load_mesh_file(p: Path, decode_srgb: bool, files: SceneFiles) -> Scene:
    """A .glb/.gltf/.obj/.ply file as a Scene (no defaults added); FovrayError naming the file."""
    ext = p.suffix.lower()
    data = files.read(p, "scene file", MAX_MESH_BYTES)
    try:
        if ext in (".glb", ".gltf"):
            scene = load_gltf(p, data, decode_srgb, files)
        else:
            scene = load_trimesh_file(p, data, ext, decode_srgb, files)
    except FovrayError:
        raise
    except RecursionError:
        raise FovrayError(f"cannot parse scene file {p}: nested too deeply") from None
    except MemoryError:
        raise FovrayError(f"cannot parse scene file {p}: it needs more memory than there is") from None
    except Exception as e:  # any parser failure: one line naming the file
        raise FovrayError(f"cannot parse scene file {p}: {one_line(e)}") from None
    check_geometry(scene, str(p))
    return scene
