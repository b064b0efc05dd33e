"""scene.json: the schema and its parser.

A scene.json names a mesh file (relative to itself, any folder) and may override the mesh's own
camera, lights, up axis and gaze targets. Keys that only describe the scene (title, licence,
source, notes, ...) are allowed and not read. Any other key is refused, naming the allowed ones,
so a misspelt key never passes silently.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from .files import MAX_JSON_BYTES, SceneFiles
from .environment import parse_environment
from .model import CameraSpec, Environment, GazeTarget, Light
from .values import aspect, check_keys, intensity3, parse_json, position3, short, unit3, vec3, vfov_deg

MESH_EXTENSIONS = (".glb", ".gltf", ".obj", ".ply")
READ_KEYS = ("name", "mesh", "up", "camera", "lights", "gaze_targets", "environment")
DESCRIPTIVE_KEYS = ("title", "author", "license", "attribution", "source", "units", "triangles", "bounds", "missing", "notes")
CAMERA_KEYS = ("position", "target", "up", "vfov_deg", "aspect")
LIGHT_KEYS = ("type", "position", "direction", "intensity")
GAZE_KEYS = ("name", "position", "node")
MAX_SCENE_NAME = 100


@dataclass
class SceneDescription:
    """What a scene.json says; None where it leaves the mesh file's own value."""

    path: Path
    mesh: Path
    name: str
    up: tuple[float, float, float] | None
    camera: CameraSpec | None
    lights: list[Light] | None
    gaze_targets: list[GazeTarget] | None
    environment: Environment | None = None  # the path tracer's light from far away (scene/environment.py)


def read_scene_json(p: Path, files: SceneFiles) -> SceneDescription:
    """Parse and validate the whole description (before the slower mesh load)."""
    data = parse_json(files.read(p, "scene file", MAX_JSON_BYTES), f"scene file {p}")
    where = f"scene file {p}"
    if not isinstance(data, dict):
        raise FovrayError(f"{where}: top level must be a JSON object, got {type(data).__name__}")
    check_keys(data, READ_KEYS + DESCRIPTIVE_KEYS, where)
    if "mesh" not in data:
        raise FovrayError(f"{where}: missing key 'mesh' (path of a {'/'.join(MESH_EXTENSIONS)} file relative to the json)")
    mesh_rel = data["mesh"]
    if not isinstance(mesh_rel, str) or not mesh_rel or "\0" in mesh_rel:
        raise FovrayError(f"{where}: 'mesh' must be a non-empty string path, got {short(mesh_rel)}")
    mesh_path = p.parent / mesh_rel
    if mesh_path.suffix.lower() not in MESH_EXTENSIONS:
        raise FovrayError(f"{where}: 'mesh' {mesh_rel!r} has an unsupported extension: allowed {', '.join(MESH_EXTENSIONS)}")
    # the folder's name (resolved: `scene.json` given from inside its folder has a parent of '')
    name = data.get("name", p.resolve().parent.name if p.name == "scene.json" else p.stem)
    # printed in summary lines, sidecars and the sweep's tables: one line, of a readable length
    if "name" in data and not (isinstance(name, str) and 1 <= len(name) <= MAX_SCENE_NAME and name.isprintable()):
        raise FovrayError(f"{where}: 'name' {short(name)} is not usable: allowed a string of 1..{MAX_SCENE_NAME} "
                          "printable characters")
    up = vec3(data["up"], f"{where}: 'up'", nonzero=True) if "up" in data else None
    camera = _parse_camera(data["camera"], where, up) if data.get("camera") is not None else None
    lights = _parse_lights(data["lights"], where) if "lights" in data else None
    gaze = _parse_gaze(data["gaze_targets"], where) if "gaze_targets" in data else None
    env = parse_environment(data["environment"], where, p.parent, files) if data.get("environment") is not None else None
    return SceneDescription(p, mesh_path, name, up, camera, lights, gaze, env)


def _parse_camera(c, where: str, up) -> CameraSpec:
    if not isinstance(c, dict):
        raise FovrayError(f"{where}: 'camera' must be an object with position, target, up, vfov_deg, aspect; got {short(c)}")
    check_keys(c, CAMERA_KEYS, f"{where}: camera")
    for k in ("position", "target"):
        if k not in c:
            raise FovrayError(f"{where}: camera is missing key {k!r} (needs position and target)")
    pos = position3(c["position"], f"{where}: camera.position")
    tgt = position3(c["target"], f"{where}: camera.target")
    if pos == tgt or np.array_equal(np.float32(pos), np.float32(tgt)):  # the renderer works in float32
        raise FovrayError(f"{where}: camera.target {list(tgt)} equals camera.position (in float32): they must differ")
    unit3([t - p for t, p in zip(tgt, pos)], f"{where}: camera view direction (target - position)")
    cup = vec3(c["up"], f"{where}: camera.up", nonzero=True) if c.get("up") is not None else (up or (0.0, 1.0, 0.0))
    vfov = vfov_deg(c.get("vfov_deg", 45.0), f"{where}: camera.vfov_deg")
    asp = c.get("aspect")
    asp = None if asp is None else aspect(asp, f"{where}: camera.aspect")
    return CameraSpec(pos, tgt, cup, vfov, asp)


def _objects(items, where: str, key: str, shape: str, keys):
    """(label, object) for each entry of a scene.json list of objects, checked."""
    if not isinstance(items, list):
        raise FovrayError(f"{where}: '{key}' must be a list of {shape}, got {short(items)}")
    for i, d in enumerate(items):
        w = f"{where}: {key}[{i}]"
        if not isinstance(d, dict):
            raise FovrayError(f"{w} must be an object {shape}, got {short(d)}")
        check_keys(d, keys, w)
        yield w, d


def _parse_lights(ls, where: str) -> list[Light]:
    out = []
    for w, d in _objects(ls, where, "lights", "{type, position|direction, intensity}", LIGHT_KEYS):
        kind = d.get("type")
        if kind not in ("point", "directional"):
            raise FovrayError(f"{w}.type must be 'point' or 'directional', got {short(kind)}")
        if "intensity" not in d:
            raise FovrayError(f"{w} is missing 'intensity' (3 numbers, linear RGB)")
        inten = intensity3(d["intensity"], f"{w}.intensity")
        if kind == "point":
            if "position" not in d:
                raise FovrayError(f"{w} (point) is missing 'position' (3 numbers)")
            out.append(Light("point", inten, position=position3(d["position"], f"{w}.position")))
        else:
            if "direction" not in d:
                raise FovrayError(f"{w} (directional) is missing 'direction' (3 numbers, the way the light travels)")
            dv = vec3(d["direction"], f"{w}.direction", nonzero=True)
            out.append(Light("directional", inten, direction=unit3(dv, f"{w}.direction")))
    return out


MAX_TARGET_NAME = 64


def _looks_like_point(name: str) -> bool:
    """'1,2,3' would be read by --fixate as a world point, not as this target."""
    parts = name.split(",")
    if len(parts) != 3:
        return False
    try:
        [float(v) for v in parts]
    except ValueError:
        return False
    return True


def _parse_gaze(gs, where: str) -> list[GazeTarget]:
    out = []
    for w, g in _objects(gs, where, "gaze_targets", "{name, position}", GAZE_KEYS):
        name = g.get("name")
        if not isinstance(name, str) or not name:
            raise FovrayError(f"{w}.name must be a non-empty string, got {short(name)}")
        # a name is given back on the command line (--fixate NAME) and printed in one-line errors
        if len(name) > MAX_TARGET_NAME or not name.isprintable() or _looks_like_point(name):
            raise FovrayError(f"{w}.name {short(name)} is not usable: allowed 1..{MAX_TARGET_NAME} printable "
                              "characters that do not read as a point x,y,z")
        if any(t.name == name for t in out):
            raise FovrayError(f"{w}.name {short(name)} is not usable: another gaze target has it (names are unique)")
        if "position" not in g:
            raise FovrayError(f"{w} is missing 'position' (3 numbers)")
        out.append(GazeTarget(name, position3(g["position"], f"{w}.position")))
    return out
