"""Scenes: triangles, materials, textures, lights, a camera and gaze targets, as plain numpy data.

Everything is flattened to world space at load time (node transforms applied), so the renderer
sees one triangle soup with a material id per triangle. GPU upload happens in the pipeline.

Conventions
- vertices in metres, +Y up unless the scene says otherwise (`Scene.up`);
- UVs follow glTF: (0, 0) is the top-left of the image, v grows downwards; texel (row, col) =
  (v * h, u * w); textures repeat;
- colours are linear RGB(A); sRGB-encoded textures (glTF baseColorTexture) are decoded on load.
- triangles wind counter-clockwise seen from the front: the face normal is
  normalize(cross(v1 - v0, v2 - v0)) (mirroring node transforms are compensated on load);
  `Scene.normals`, when set, are unit per-vertex shading normals on that same side.

Entry points: `load_scene(path)` for files (scene.json / directory, .glb/.gltf, .obj, .ply) and
`default_scene()` for the built-in room that needs no files. Bad input raises `FovrayError` with
one line that names the bad value and what is allowed.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .color import srgb_to_linear
from .errors import FovrayError


@dataclass
class Material:
    name: str
    base_color: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)  # linear RGBA factor
    texture: int = -1  # index into Scene.textures, -1 for none


@dataclass
class Light:
    kind: str  # "point" (1/d^2 falloff) or "directional"
    intensity: tuple[float, float, float]
    position: tuple[float, float, float] | None = None  # point lights
    direction: tuple[float, float, float] | None = None  # directional: direction the light travels

    def to_json(self) -> dict:
        d = {"type": self.kind, "intensity": list(map(float, self.intensity))}
        if self.kind == "point":
            d["position"] = list(map(float, self.position))
        else:
            d["direction"] = list(map(float, self.direction))
        return d


@dataclass
class CameraSpec:
    """A scene's own camera: a head pose plus a desktop field of view."""

    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    vfov_deg: float = 45.0
    aspect: float | None = None  # width / height, if the scene states one


@dataclass
class GazeTarget:
    name: str
    position: tuple[float, float, float]


@dataclass
class Scene:
    name: str
    vertices: np.ndarray  # (V, 3) float32, world space
    indices: np.ndarray  # (T, 3) int32
    tri_material: np.ndarray  # (T,) int32 into materials
    materials: list[Material]
    normals: np.ndarray | None = None  # (V, 3) float32 unit vertex normals, or None: face normals
    uvs: np.ndarray | None = None  # (V, 2) float32, glTF convention (see module doc)
    textures: list[np.ndarray] = field(default_factory=list)  # each (h, w, 4) float32 linear RGBA
    lights: list[Light] = field(default_factory=list)
    camera: CameraSpec | None = None
    gaze_targets: list[GazeTarget] = field(default_factory=list)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    path: str | None = None  # file it came from; None for built-in scenes

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def gaze_target(self, name: str) -> GazeTarget:
        """The gaze target called `name`; FovrayError listing the known names otherwise."""
        for g in self.gaze_targets:
            if g.name == name:
                return g
        known = ", ".join(g.name for g in self.gaze_targets) or "none"
        raise FovrayError(f"unknown gaze target {name!r} in scene {self.name!r}: known targets: {known}")

    def summary(self) -> dict:
        """What a JSON sidecar records about the scene."""
        lo, hi = self.bounds
        return {
            "path": self.path,
            "name": self.name,
            "triangles": self.triangle_count,
            "bounds": [[float(x) for x in lo], [float(x) for x in hi]],
        }


MESH_EXTENSIONS = (".glb", ".gltf", ".obj", ".ply")
SCENE_EXTENSIONS = (".json",) + MESH_EXTENSIONS
DEFAULT_GREY = (0.8, 0.8, 0.8, 1.0)


# --------------------------------------------------------------------------------------------
# Public entry point


def load_scene(path: str | os.PathLike | None, *, decode_srgb: bool = True) -> Scene:
    """Load a scene.

    `path` is None or "default" (the built-in room), a directory holding scene.json, a scene.json
    file, or a mesh file (.glb, .gltf, .obj, .ply). A scene.json's camera, lights and gaze targets
    win over the mesh file's own. Without lights a headlight pair is added; without a camera one
    frames the bounds. `decode_srgb=False` keeps colour textures as stored (no sRGB -> linear).
    """
    if path is None or (isinstance(path, str) and path == "default"):
        return default_scene()
    p = Path(os.fspath(path))
    if p.is_dir():
        j = p / "scene.json"
        if not j.is_file():
            raise FovrayError(f"scene directory has no scene.json: {p} (pass a scene.json, a mesh file or 'default')")
        return _load_scene_json(j, decode_srgb)
    if not p.exists():
        raise FovrayError(f"scene file not found: {p}")
    ext = p.suffix.lower()
    if ext not in SCENE_EXTENSIONS:
        raise FovrayError(
            f"unsupported scene file extension {p.suffix or '(none)'!r} for {p}: "
            f"allowed {', '.join(SCENE_EXTENSIONS)}, a directory with scene.json, or 'default'"
        )
    if ext == ".json":
        return _load_scene_json(p, decode_srgb)
    scene = _load_mesh_file(p, decode_srgb)
    scene.name = p.stem
    scene.path = str(p)
    _add_missing_camera_and_lights(scene)
    return scene


# --------------------------------------------------------------------------------------------
# scene.json


def _load_scene_json(p: Path, decode_srgb: bool) -> Scene:
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise FovrayError(f"cannot parse scene file {p}: {_one_line(e)}") from None
    where = f"scene file {p}"
    if not isinstance(data, dict):
        raise FovrayError(f"{where}: top level must be a JSON object, got {type(data).__name__}")
    if "mesh" not in data:
        raise FovrayError(f"{where}: missing key 'mesh' (path of a {'/'.join(MESH_EXTENSIONS)} file relative to the json)")
    mesh_rel = data["mesh"]
    if not isinstance(mesh_rel, str) or not mesh_rel:
        raise FovrayError(f"{where}: 'mesh' must be a non-empty string path, got {mesh_rel!r}")
    mesh_path = p.parent / mesh_rel
    if mesh_path.suffix.lower() not in MESH_EXTENSIONS:
        raise FovrayError(f"{where}: 'mesh' {mesh_rel!r} has an unsupported extension: allowed {', '.join(MESH_EXTENSIONS)}")
    # Validate the whole description before the (slower) mesh load.
    name = data.get("name", p.parent.name if p.name == "scene.json" else p.stem)
    if not isinstance(name, str):
        raise FovrayError(f"{where}: 'name' must be a string, got {name!r}")
    up = _vec3(data["up"], f"{where}: 'up'", nonzero=True) if "up" in data else None
    camera = _parse_camera(data["camera"], where, up) if data.get("camera") is not None else None
    lights = _parse_lights(data["lights"], where) if "lights" in data else None
    gaze = _parse_gaze(data["gaze_targets"], where) if "gaze_targets" in data else None
    if not mesh_path.is_file():
        raise FovrayError(f"mesh file not found: {mesh_path} (referenced by {p})")

    scene = _load_mesh_file(mesh_path, decode_srgb)
    scene.name = name
    scene.path = str(p)
    if up is not None:
        scene.up = up
    if camera is not None:
        scene.camera = camera
    if lights:  # an empty list means "none given": the defaults below apply
        scene.lights = lights
    if gaze is not None:
        scene.gaze_targets = gaze
    _add_missing_camera_and_lights(scene)
    return scene


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _vec3(v, what: str, nonzero: bool = False) -> tuple[float, float, float]:
    if not (isinstance(v, (list, tuple)) and len(v) == 3 and all(_is_number(x) for x in v)):
        raise FovrayError(f"{what} must be 3 finite numbers, got {_short(v)}")
    t = (float(v[0]), float(v[1]), float(v[2]))
    if nonzero and not any(t):
        raise FovrayError(f"{what} must be a non-zero vector, got {_short(v)}")
    return t


def _parse_camera(c, where: str, up) -> CameraSpec:
    if not isinstance(c, dict):
        raise FovrayError(f"{where}: 'camera' must be an object with position, target, up, vfov_deg, aspect; got {_short(c)}")
    for k in ("position", "target"):
        if k not in c:
            raise FovrayError(f"{where}: camera is missing key {k!r} (needs position and target)")
    pos = _vec3(c["position"], f"{where}: camera.position")
    tgt = _vec3(c["target"], f"{where}: camera.target")
    if pos == tgt:
        raise FovrayError(f"{where}: camera.target {list(tgt)} equals camera.position: they must differ")
    cup = _vec3(c["up"], f"{where}: camera.up", nonzero=True) if c.get("up") is not None else (up or (0.0, 1.0, 0.0))
    vfov = c.get("vfov_deg", 45.0)
    if not _is_number(vfov) or not 0.0 < vfov < 180.0:
        raise FovrayError(f"{where}: camera.vfov_deg must be a number in (0, 180) degrees, got {_short(vfov)}")
    aspect = c.get("aspect")
    if aspect is not None and (not _is_number(aspect) or aspect <= 0):
        raise FovrayError(f"{where}: camera.aspect must be a positive number (width / height) or null, got {_short(aspect)}")
    return CameraSpec(pos, tgt, cup, float(vfov), None if aspect is None else float(aspect))


def _parse_lights(ls, where: str) -> list[Light]:
    if not isinstance(ls, list):
        raise FovrayError(f"{where}: 'lights' must be a list of {{type, position|direction, intensity}}, got {_short(ls)}")
    out = []
    for i, d in enumerate(ls):
        w = f"{where}: lights[{i}]"
        if not isinstance(d, dict):
            raise FovrayError(f"{w} must be an object {{type, position|direction, intensity}}, got {_short(d)}")
        kind = d.get("type")
        if kind not in ("point", "directional"):
            raise FovrayError(f"{w}.type must be 'point' or 'directional', got {_short(kind)}")
        if "intensity" not in d:
            raise FovrayError(f"{w} is missing 'intensity' (3 numbers, linear RGB)")
        inten = _vec3(d["intensity"], f"{w}.intensity")
        if min(inten) < 0:
            raise FovrayError(f"{w}.intensity must be non-negative, got {list(inten)}")
        if kind == "point":
            if "position" not in d:
                raise FovrayError(f"{w} (point) is missing 'position' (3 numbers)")
            out.append(Light("point", inten, position=_vec3(d["position"], f"{w}.position")))
        else:
            if "direction" not in d:
                raise FovrayError(f"{w} (directional) is missing 'direction' (3 numbers, the way the light travels)")
            dv = np.array(_vec3(d["direction"], f"{w}.direction", nonzero=True))
            dv = dv / np.linalg.norm(dv)
            out.append(Light("directional", inten, direction=tuple(float(x) for x in dv)))
    return out


def _parse_gaze(gs, where: str) -> list[GazeTarget]:
    if not isinstance(gs, list):
        raise FovrayError(f"{where}: 'gaze_targets' must be a list of {{name, position}}, got {_short(gs)}")
    out = []
    for i, g in enumerate(gs):
        w = f"{where}: gaze_targets[{i}]"
        if not isinstance(g, dict):
            raise FovrayError(f"{w} must be an object {{name, position}}, got {_short(g)}")
        name = g.get("name")
        if not isinstance(name, str) or not name:
            raise FovrayError(f"{w}.name must be a non-empty string, got {_short(name)}")
        if "position" not in g:
            raise FovrayError(f"{w} is missing 'position' (3 numbers)")
        out.append(GazeTarget(name, _vec3(g["position"], f"{w}.position")))
    return out


# --------------------------------------------------------------------------------------------
# Mesh files


def _load_mesh_file(p: Path, decode_srgb: bool) -> Scene:
    ext = p.suffix.lower()
    try:
        if ext in (".glb", ".gltf"):
            scene = _load_gltf(p, decode_srgb)
        else:
            scene = _load_trimesh_file(p, ext, decode_srgb)
    except FovrayError:
        raise
    except Exception as e:  # any parser failure: one line naming the file
        raise FovrayError(f"cannot parse scene file {p}: {_one_line(e)}") from None
    _check_geometry(scene, str(p))
    return scene


class _Builder:
    """Accumulates world-space primitives into one triangle soup."""

    def __init__(self):
        self.parts = []  # (positions, indices, normals|None, uvs|None, material id)

    def add(self, pos, idx, nrm, uv, mat):
        if idx.shape[0] == 0:
            return
        bad = idx[(idx < 0) | (idx >= pos.shape[0])]  # checked per part: offsets would hide it
        if bad.size:
            raise ValueError(f"vertex index {int(bad[0])} out of range for {pos.shape[0]} vertices")
        self.parts.append((pos, idx, nrm, uv, mat))

    def build(self, name, materials, textures) -> Scene:
        if not self.parts:
            return Scene(name, np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros(0, np.int32), materials)
        any_nrm = any(pt[2] is not None for pt in self.parts)
        all_nrm = all(pt[2] is not None for pt in self.parts)
        any_uv = any(pt[3] is not None for pt in self.parts)
        verts, inds, nrms, uvs, mats = [], [], [], [], []
        off = 0
        for pos, idx, nrm, uv, mat in self.parts:
            if any_nrm and not all_nrm and nrm is None:
                # Mixed file: some primitives smooth, this one faceted. Unweld it so each triangle
                # carries its own face normal as vertex normals (exactly what face shading gives).
                pos, idx, uv = _unweld(pos, idx, uv)
                nrm = np.repeat(_face_normals(pos, idx), 3, axis=0)
            verts.append(pos)
            inds.append(idx + off)
            if any_nrm:
                nrms.append(nrm)
            if any_uv:
                uvs.append(uv if uv is not None else np.zeros((pos.shape[0], 2), np.float32))
            mats.append(np.full(idx.shape[0], mat, np.int32))
            off += pos.shape[0]
        return Scene(
            name=name,
            vertices=np.ascontiguousarray(np.concatenate(verts), dtype=np.float32),
            indices=np.ascontiguousarray(np.concatenate(inds), dtype=np.int32),
            tri_material=np.concatenate(mats).astype(np.int32),
            materials=materials,
            normals=_normalize_rows(np.concatenate(nrms)).astype(np.float32) if any_nrm else None,
            uvs=np.ascontiguousarray(np.concatenate(uvs), dtype=np.float32) if any_uv else None,
            textures=textures,
        )


def _unweld(pos, idx, uv):
    flat = idx.reshape(-1)
    return pos[flat], np.arange(flat.size, dtype=np.int64).reshape(-1, 3), (uv[flat] if uv is not None else None)


def _face_normals(pos, idx) -> np.ndarray:
    p = pos.astype(np.float64)
    n = np.cross(p[idx[:, 1]] - p[idx[:, 0]], p[idx[:, 2]] - p[idx[:, 0]])
    return _normalize_rows(n)


def _normalize_rows(n: np.ndarray, fallback=(0.0, 1.0, 0.0)) -> np.ndarray:
    n = np.asarray(n, np.float64)
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    ok = np.isfinite(ln) & (ln > 1e-20)
    out = np.where(ok, n / np.where(ok, ln, 1.0), np.asarray(fallback))
    return out


def _apply_transform(M: np.ndarray, pos, idx, nrm):
    """World-space positions/normals; flips the winding when M mirrors (det < 0)."""
    if np.array_equal(M, np.eye(4)):
        return pos.astype(np.float64), idx, (None if nrm is None else _normalize_rows(nrm))
    A = M[:3, :3]
    with np.errstate(invalid="ignore", over="ignore"):  # NaN/inf input is reported by _check_geometry
        pos = pos.astype(np.float64) @ A.T + M[:3, 3]
    if nrm is not None:
        try:
            N = np.linalg.inv(A).T  # normals transform with the inverse transpose
        except np.linalg.LinAlgError:
            N = np.linalg.pinv(A).T
        nrm = _normalize_rows(nrm.astype(np.float64) @ N.T)
    if np.linalg.det(A) < 0:
        idx = idx[:, [0, 2, 1]]
    return pos, idx, nrm


# sRGB -> linear lookup for 8-bit channels (glTF baseColorTexture is sRGB-encoded).
_SRGB_TO_LINEAR = srgb_to_linear(np.arange(256, dtype=np.uint8)).astype(np.float32)


def _decode_image(img, decode_srgb: bool) -> np.ndarray:
    """PIL image -> (h, w, 4) float32 RGBA; RGB sRGB-decoded to linear, alpha kept linear."""
    from PIL import Image

    img.load()
    if img.mode in ("I;16", "I;16B", "I;16L", "I"):  # 16-bit grey: reduce to 8 bit
        a = np.asarray(img, dtype=np.float64)
        img = Image.fromarray(np.clip(a / 257.0, 0, 255).astype(np.uint8), "L")
    rgba = np.asarray(img.convert("RGBA"), dtype=np.uint8)
    out = np.empty(rgba.shape, np.float32)
    if decode_srgb:
        out[..., :3] = _SRGB_TO_LINEAR[rgba[..., :3]]
    else:
        out[..., :3] = rgba[..., :3] / np.float32(255.0)
    out[..., 3] = rgba[..., 3] / np.float32(255.0)
    return out


# --------------------------------------------------------------------------------------------
# glTF 2.0 (.glb / .gltf). trimesh 4.5.3 decodes the primitives: buffers (GLB chunk, data URIs,
# files), accessors, strides, strips, images. Its loader gives one geometry per point/line/
# triangle/strip primitive, in file order (trimesh/exchange/gltf.py `_read_buffers`), so each one
# is paired with its primitive in the file's JSON, read here. The JSON supplies what trimesh does
# not: cameras, KHR_lights_punctual, node world transforms, which primitives declared NORMAL,
# exact base colour factors. It also rejects what trimesh would get silently wrong.

_UNSUPPORTED_REQUIRED = ("KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_texture_basisu")


def _gltf_json(p: Path) -> tuple[dict, bool]:
    """(the glTF JSON, whether the file is binary): the GLB header + JSON chunk, or the .gltf text."""
    with open(p, "rb") as f:
        head = f.read(20)
        if head[:4] != b"glTF" and p.suffix.lower() != ".glb":
            return json.loads((head + f.read()).decode("utf-8")), False
        if len(head) < 20:
            raise ValueError(f"file is {len(head)} bytes, too short for a GLB header")
        magic, version, length, jlen, jtype = struct.unpack("<4sIII4s", head)
        if magic != b"glTF":
            raise ValueError(f"bad GLB magic {magic!r} (expected b'glTF')")
        if version != 2:
            raise ValueError(f"GLB version {version}: only glTF 2.0 is supported")
        if jtype != b"JSON":
            raise ValueError(f"GLB first chunk is {jtype!r}, expected b'JSON'")
        data = f.read(jlen)
    size = p.stat().st_size
    if len(data) != jlen or length > size:
        raise ValueError(f"GLB header says {length} bytes, file has {size} (truncated)")
    return json.loads(data.decode("utf-8")), True


def _gltf_world_nodes(j: dict):
    """(node dict, world matrix) for every node of the active scene, parents first, in file order.

    Walked here, not through trimesh's graph. trimesh 4.5.3 leaves the first camera node out of
    its graph, which cuts off anything parented under it.
    """
    from trimesh import transformations as tf

    nodes = j.get("nodes", [])
    if j.get("scenes"):
        roots = j["scenes"][j.get("scene", 0)].get("nodes", [])
    else:
        children = {c for n in nodes for c in n.get("children", [])}
        roots = [i for i in range(len(nodes)) if i not in children]
    seen, stack = set(), [(r, np.eye(4)) for r in reversed(roots)]
    while stack:
        i, parent = stack.pop()
        if i in seen:
            raise ValueError(f"node {i} appears twice in the scene graph (cycle or shared child)")
        seen.add(i)
        n = nodes[i]
        if "matrix" in n:
            local = np.array(n["matrix"], np.float64).reshape(4, 4).T  # column-major in the file
        else:  # T @ R @ S; glTF quaternions are xyzw, trimesh's wxyz
            local = tf.translation_matrix(n.get("translation", [0.0, 0.0, 0.0]))
            local = local @ tf.quaternion_matrix(np.roll(n.get("rotation", [0.0, 0.0, 0.0, 1.0]), 1))
            local = local @ np.diag([*n.get("scale", [1.0, 1.0, 1.0]), 1.0])
        M = parent @ local
        yield n, M
        stack.extend((c, M) for c in reversed(n.get("children", [])))


def _check_gltf_primitive(j: dict, mi: int, prim: dict) -> str | None:
    """Why trimesh cannot read this triangle primitive correctly, or None."""
    acc = j.get("accessors", [])
    for key in ("indices", "POSITION", "NORMAL", "TEXCOORD_0"):
        ai = prim.get("indices") if key == "indices" else prim.get("attributes", {}).get(key)
        if ai is None:
            continue
        if "sparse" in acc[ai]:  # trimesh ignores the sparse values
            return f"mesh {mi} {key} is a sparse accessor, which is not supported"
        if acc[ai].get("normalized") and key != "NORMAL":  # trimesh keeps the raw integers
            return f"mesh {mi} {key} is a normalized integer (quantized) accessor, which is not supported"
    return None


def _load_gltf(p: Path, decode_srgb: bool) -> Scene:
    import trimesh

    j, binary = _gltf_json(p)
    if not isinstance(j, dict):
        raise ValueError("glTF JSON is not an object")
    ver = str(j.get("asset", {}).get("version", "2.0"))
    if not ver.startswith("2"):
        raise FovrayError(f"glTF file {p} is version {ver}: only glTF 2.0 is supported")
    bad = [e for e in j.get("extensionsRequired", []) if e in _UNSUPPORTED_REQUIRED]
    if bad:
        raise FovrayError(f"glTF file {p} requires extension {bad[0]}: compressed meshes/textures are not supported")
    mats_json = j.get("materials", [])
    for k, m in enumerate(mats_json):
        tc = m.get("pbrMetallicRoughness", {}).get("baseColorTexture", {}).get("texCoord", 0)
        if tc != 0:
            raise FovrayError(f"glTF file {p}: material {k} takes its baseColorTexture from TEXCOORD_{tc}: only TEXCOORD_0 is supported")
    flat = []  # (mesh index, primitive), in trimesh's geometry order
    for mi, m in enumerate(j.get("meshes", [])):
        for prim in m.get("primitives", []):
            mode = prim.get("mode", 4)
            if mode == 6:
                raise FovrayError(f"glTF file {p}: mesh {mi} uses TRIANGLE_FAN (mode 6), which is not supported")
            if mode in (4, 5) and (why := _check_gltf_primitive(j, mi, prim)):
                raise FovrayError(f"glTF file {p}: {why}")
            if mode in (0, 1, 4, 5):
                flat.append((mi, prim))

    log = logging.getLogger("trimesh")  # it logs a traceback per image it drops (reported below)
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        loaded = trimesh.load(str(p), file_type="glb" if binary else "gltf", force="scene")
    finally:
        log.setLevel(level)
    geoms = list(loaded.geometry.values())
    acc = j.get("accessors", [])
    if len(geoms) != len(flat) or any(
        isinstance(g, trimesh.Trimesh) and len(g.vertices) != acc[pr["attributes"]["POSITION"]]["count"]
        for g, (_, pr) in zip(geoms, flat)
    ):
        raise FovrayError(f"glTF file {p}: trimesh {trimesh.__version__} gave geometries that do not match the file's primitives")
    by_mesh: dict[int, list] = {}
    for g, (mi, prim) in zip(geoms, flat):
        if isinstance(g, trimesh.Trimesh):  # points and lines carry no surface
            by_mesh.setdefault(mi, []).append((prim, g))

    materials = [
        Material(
            m.get("name", f"material_{k}"),
            # from the JSON: trimesh's PBRMaterial.baseColorFactor is quantised to 8 bits
            tuple(float(x) for x in m.get("pbrMetallicRoughness", {}).get("baseColorFactor", [1.0, 1.0, 1.0, 1.0])),
        )
        for k, m in enumerate(mats_json)
    ]
    textures: list[np.ndarray] = []
    tex_of_image: dict[int, int] = {}
    textured = set()  # materials whose texture was looked up
    default_mat = None
    b = _Builder()
    camera, lights = None, []
    light_defs = j.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    for node, M in _gltf_world_nodes(j):
        for prim, g in by_mesh.get(node.get("mesh"), []):
            mat = prim.get("material")
            if mat is None:
                if default_mat is None:
                    materials.append(Material("default", DEFAULT_GREY, -1))
                    default_mat = len(materials) - 1
                mat = default_mat
            elif mat not in textured:
                textured.add(mat)
                materials[mat].texture = _gltf_texture(j, p, mat, g, textures, tex_of_image, decode_srgb)
            # Normals only where the primitive declares NORMAL. trimesh keeps file normals in its
            # cache, and lazily computed ones land in the same cache (any `vertex_normals` read
            # fills it). So "in mesh._cache" only means "not read yet"; the JSON is ground truth.
            nrm = np.asarray(g.vertex_normals, np.float64) if "NORMAL" in prim["attributes"] else None
            uv = getattr(g.visual, "uv", None)
            if uv is not None:
                uv = np.asarray(uv, np.float32)
                uv = np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1)  # trimesh flips v: back to glTF
            pos, idx, nrm = _apply_transform(M, np.asarray(g.vertices, np.float64), np.asarray(g.faces, np.int64), nrm)
            b.add(pos, idx, nrm, uv, mat)
        if "camera" in node and camera is None and j["cameras"][node["camera"]].get("type") == "perspective":
            camera = (j["cameras"][node["camera"]]["perspective"], M)
        li = node.get("extensions", {}).get("KHR_lights_punctual", {}).get("light")
        if li is not None and (light := _punctual_light(light_defs[li], M)) is not None:
            lights.append(light)

    scene = b.build(p.stem, materials, textures)
    scene.lights = lights
    if camera is not None:  # the first perspective camera; glTF cameras look down -Z, +Y up
        persp, M = camera
        cam_pos, fwd, up = M[:3, 3], _normalize_rows(-M[:3, 2][None])[0], _normalize_rows(M[:3, 1][None])[0]
        if scene.triangle_count:
            lo, hi = scene.bounds
            dist = float(np.dot((lo + hi) / 2.0 - cam_pos, fwd))
            dist = max(dist, 1e-3 * float(np.linalg.norm(hi - lo)), 1e-3)
        else:
            dist = 1.0
        aspect = float(persp["aspectRatio"]) if persp.get("aspectRatio") else None
        scene.camera = CameraSpec(_t3(cam_pos), _t3(cam_pos + dist * fwd), _t3(up), math.degrees(float(persp["yfov"])), aspect)
    return scene


def _gltf_texture(j, p, mat: int, g, textures, tex_of_image, decode_srgb) -> int:
    """Index into `textures` of material `mat`'s baseColorTexture (decoded once per image), or -1."""
    if "baseColorTexture" not in j["materials"][mat].get("pbrMetallicRoughness", {}):
        return -1
    img = getattr(getattr(g.visual, "material", None), "baseColorTexture", None)
    what = f"cannot decode the baseColorTexture image of material {mat} in {p}"
    if img is None:  # trimesh drops images that PIL cannot open
        raise FovrayError(f"{what}: not an image file PIL can open")
    if id(img) not in tex_of_image:
        try:
            textures.append(_decode_image(img, decode_srgb))
        except Exception as e:
            raise FovrayError(f"{what}: {_one_line(e)}") from None
        tex_of_image[id(img)] = len(textures) - 1
    return tex_of_image[id(img)]


def _punctual_light(d: dict, M: np.ndarray) -> Light | None:
    """KHR_lights_punctual -> Light; intensity = colour * intensity (cd for point, lux for directional)."""
    kind = d.get("type")
    rgb = np.array(d.get("color", [1.0, 1.0, 1.0]), np.float64) * float(d.get("intensity", 1.0))
    if kind == "directional":
        dirn = _normalize_rows((-M[:3, 2])[None])[0]  # lights shine down their local -Z
        return Light("directional", _t3(rgb), direction=_t3(dirn))
    if kind in ("point", "spot"):  # a spot is approximated by a point light (no cone)
        return Light("point", _t3(rgb), position=_t3(M[:3, 3]))
    return None


# --------------------------------------------------------------------------------------------
# OBJ (+ MTL) and PLY through trimesh


def _declares_normals(p: Path, ext: str) -> bool:
    """Whether the file itself stores vertex normals (trimesh would otherwise compute them lazily)."""
    if ext == ".obj":
        with open(p, "rb") as f:
            return re.search(rb"^\s*vn\s", f.read(), re.M) is not None
    with open(p, "rb") as f:  # PLY: look for an nx property in the header
        head = f.read(65536)
    head = head.split(b"end_header", 1)[0]
    return re.search(rb"^property\s+\w+\s+nx\s*$", head, re.M) is not None


def _load_trimesh_file(p: Path, ext: str, decode_srgb: bool) -> Scene:
    import trimesh

    loaded = trimesh.load(str(p), process=False, file_type=ext[1:])
    has_normals = _declares_normals(p, ext)
    if isinstance(loaded, trimesh.Scene):
        items = []
        for node in loaded.graph.nodes_geometry:
            T, gname = loaded.graph[node]
            items.append((loaded.geometry[gname], np.asarray(T, np.float64), str(gname)))
    else:
        items = [(loaded, np.eye(4), p.stem)]
    b = _Builder()
    materials: list[Material] = []
    textures: list[np.ndarray] = []
    tex_cache: dict[int, int] = {}
    grey = None
    for geom, T, gname in items:
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        pos = np.asarray(geom.vertices, np.float64)
        idx = np.asarray(geom.faces, np.int64)
        nrm = np.asarray(geom.vertex_normals, np.float64) if has_normals else None
        uv = None
        mat_id = None
        vis = geom.visual
        mat = getattr(vis, "material", None) if getattr(vis, "kind", None) == "texture" else None
        if ext == ".obj" and mat is not None:
            color, image = _trimesh_material_color(mat)
            tex = -1
            if image is not None:
                key = id(image)
                if key not in tex_cache:
                    textures.append(_decode_image(image, decode_srgb))
                    tex_cache[key] = len(textures) - 1
                tex = tex_cache[key]
                # OBJ map_Kd replaces Kd (as Blender and Mitsuba read it): keep only the alpha.
                color = (1.0, 1.0, 1.0, color[3])
            # trimesh names OBJ materials generically ("material_0") and names each per-material
            # geometry after its usemtl name, so prefer that.
            mname = getattr(mat, "name", None)
            if not mname or re.fullmatch(r"material_\d+", mname):
                mname = gname
            materials.append(Material(mname, color, tex))
            mat_id = len(materials) - 1
            if vis.uv is not None and len(vis.uv) == len(pos):
                uvt = np.asarray(vis.uv, np.float32)
                uv = np.stack([uvt[:, 0], 1.0 - uvt[:, 1]], axis=1)  # trimesh/OBJ v-up -> glTF v-down
        if mat_id is None:
            if grey is None:
                materials.append(Material("default", DEFAULT_GREY, -1))
                grey = len(materials) - 1
            mat_id = grey
        pos, idx, nrm = _apply_transform(T, pos, idx, nrm)
        b.add(pos, idx, nrm, uv, mat_id)
    return b.build(p.stem, materials, textures)


def _trimesh_material_color(mat):
    """(linear RGBA factor, PIL image or None) from a trimesh Simple/PBR material."""
    kw = getattr(mat, "kwargs", None) or {}
    if hasattr(mat, "baseColorFactor") and not hasattr(mat, "diffuse"):
        f = mat.baseColorFactor
        col = tuple(float(x) / 255.0 for x in f) if f is not None else (1.0, 1.0, 1.0, 1.0)
        return col, getattr(mat, "baseColorTexture", None)
    kd = kw.get("kd")
    if kd is not None and len(np.ravel(kd)) >= 3:
        rgb = tuple(float(x) for x in np.ravel(kd)[:3])
    else:
        d = getattr(mat, "diffuse", None)
        rgb = tuple(float(x) / 255.0 for x in d[:3]) if d is not None else DEFAULT_GREY[:3]
    alpha = kw.get("d")
    a = float(np.ravel(alpha)[0]) if alpha is not None else 1.0
    return (rgb[0], rgb[1], rgb[2], a), getattr(mat, "image", None)


# --------------------------------------------------------------------------------------------
# Checks and defaults


def _check_geometry(scene: Scene, where: str):
    if scene.triangle_count == 0:
        raise FovrayError(f"scene file {where} has 0 triangles: a scene needs at least 1 triangle")
    bad = ~np.isfinite(scene.vertices).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise FovrayError(
            f"scene file {where} has {int(bad.sum())} vertices with NaN/inf coordinates "
            f"(first: vertex {first} = {scene.vertices[first].tolist()}): all coordinates must be finite"
        )
    if scene.indices.min() < 0 or scene.indices.max() >= scene.vertices.shape[0]:
        raise FovrayError(f"scene file {where} has a vertex index out of range 0..{scene.vertices.shape[0] - 1}")


def frame_bounds(lo, hi, up=(0.0, 1.0, 0.0), vfov_deg: float = 45.0) -> CameraSpec:
    """A camera on the +Z side of the bounds' centre that sees the whole bounding sphere."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    c = (lo + hi) / 2.0
    r = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-3)
    upv = _normalize_rows(np.asarray(up, np.float64)[None])[0]
    back = np.array([0.0, 0.0, 1.0])
    if abs(float(np.dot(back, upv))) > 0.9:  # Z-up scene: look from -Y instead
        back = np.array([0.0, -1.0, 0.0])
    dist = r / math.sin(math.radians(vfov_deg) / 2.0)
    return CameraSpec(_t3(c + back * dist), _t3(c), _t3(upv), float(vfov_deg), None)


def headlights(lo, hi, up=(0.0, 1.0, 0.0), front=(0.0, 0.0, 1.0)) -> list[Light]:
    """Default lights: a point light above-front of the bounds' centre plus a directional key."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    c = (lo + hi) / 2.0
    r = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-3)
    upv = _normalize_rows(np.asarray(up, np.float64)[None])[0]
    fr = np.asarray(front, np.float64)
    fr = fr - np.dot(fr, upv) * upv
    if np.linalg.norm(fr) < 1e-6:
        fr = np.array([0.0, 0.0, 1.0]) if abs(upv[2]) < 0.9 else np.array([0.0, -1.0, 0.0])
        fr = fr - np.dot(fr, upv) * upv
    fr = fr / np.linalg.norm(fr)
    right = np.cross(fr, upv)
    pos = c + upv * (1.2 * r) + fr * (1.6 * r)
    d2 = float(np.sum((pos - c) ** 2))
    point = Light("point", _t3(np.full(3, 0.4 * d2)), position=_t3(pos))  # ~0.4 at the centre
    dirn = _normalize_rows((-upv - 0.8 * fr + 0.5 * right)[None])[0]
    return [point, Light("directional", (0.3, 0.3, 0.3), direction=_t3(dirn))]


def _add_missing_camera_and_lights(scene: Scene):
    lo, hi = scene.bounds
    if scene.camera is None:
        scene.camera = frame_bounds(lo, hi, scene.up)
    if not scene.lights:
        c = (np.asarray(lo, np.float64) + hi) / 2.0
        front = np.asarray(scene.camera.position) - c
        scene.lights = headlights(lo, hi, scene.up, front)


def _t3(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _short(v, n: int = 60) -> str:
    s = repr(v)
    s = " ".join(s.split())
    return s if len(s) <= n else s[: n - 3] + "..."


def _one_line(e: BaseException) -> str:
    msg = " ".join(str(e).split()) or type(e).__name__
    if len(msg) > 200:
        msg = msg[:197] + "..."
    return f"{type(e).__name__}: {msg}" if not msg.startswith(type(e).__name__) else msg


# --------------------------------------------------------------------------------------------
# Built-in default scene


def _box(lo, hi):
    """An axis-aligned box as unwelded triangles (flat shading through vertex normals)."""
    import trimesh

    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    m = trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))
    pos, idx, _ = _unweld(np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64), None)
    return pos, idx, np.repeat(_face_normals(pos, idx), 3, axis=0)


def _vase(base, height: float = 0.32, rings: int = 48, segments: int = 64):
    """A lathe (surface of revolution) about +Y with analytic smooth normals, open at the top."""
    t = np.linspace(0.0, 1.0, rings + 1)
    # radius profile: foot, round belly, narrow neck, flared lip (metres)
    r = 0.05 + 0.055 * np.sin(np.pi * np.clip(t / 0.8, 0, 1)) ** 1.2 - 0.02 * t + 0.03 * np.clip((t - 0.8) / 0.2, 0, 1) ** 2
    h = t * height
    dr = np.gradient(r, h)
    phi = np.arange(segments) * (2 * np.pi / segments)
    cp, sp = np.cos(phi)[None, :], np.sin(phi)[None, :]
    x = base[0] + r[:, None] * cp
    z = base[2] + r[:, None] * sp
    y = base[1] + np.repeat(h[:, None], segments, axis=1)
    pos = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    nrm = np.stack([np.broadcast_to(cp, x.shape), np.broadcast_to(-dr[:, None], x.shape), np.broadcast_to(sp, x.shape)], -1)
    nrm = _normalize_rows(nrm.reshape(-1, 3))
    i, jj = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    j1 = (jj + 1) % segments
    a, bb, c, d = i * segments + jj, (i + 1) * segments + jj, i * segments + j1, (i + 1) * segments + j1
    side = np.concatenate([np.stack([a, bb, c], -1).reshape(-1, 3), np.stack([bb, d, c], -1).reshape(-1, 3)])
    # flat bottom disc facing -Y
    centre = np.array([[base[0], base[1], base[2]]])
    ring0 = pos[:segments]
    bpos = np.concatenate([centre, ring0])
    k = np.arange(segments)
    bidx = np.stack([np.zeros(segments, np.int64), 1 + k, 1 + (k + 1) % segments], -1)
    bnrm = np.tile([[0.0, -1.0, 0.0]], (segments + 1, 1))
    top = (float(base[0]), float(base[1] + height), float(base[2]))
    return (pos, side, nrm), (bpos, bidx, bnrm), top


def _sphere(centre, radius: float, subdivisions: int = 3):
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    v = np.asarray(m.vertices, np.float64)
    return v + np.asarray(centre, np.float64), np.asarray(m.faces, np.int64), _normalize_rows(v)


def default_scene() -> Scene:
    """A small room (4 x 2.5 x 4 m, open towards +Z) with a table, a red vase, a box and a ball.

    Deterministic and file-free. Lights are set so a Lambert render with 0.05 * albedo ambient has
    its median lit pixel near 0.5 from the built-in camera.
    """
    materials = [
        Material("floor_wood", (0.50, 0.33, 0.20, 1.0)),
        Material("wall_pink", (0.85, 0.56, 0.55, 1.0)),
        Material("ceiling_white", (0.85, 0.85, 0.82, 1.0)),
        Material("table_oak", (0.42, 0.27, 0.15, 1.0)),
        Material("vase_red", (0.80, 0.08, 0.07, 1.0)),
        Material("book_blue", (0.12, 0.25, 0.65, 1.0)),
        Material("ball_green", (0.20, 0.55, 0.25, 1.0)),
    ]
    FLOOR, WALL, CEIL, TABLE, VASE, BOOK, BALL = range(7)
    b = _Builder()

    def box(lo, hi, mat):
        pos, idx, nrm = _box(lo, hi)
        b.add(pos, idx, nrm, None, mat)

    W, H, T = 2.0, 2.5, 0.05  # half width/depth, height, wall thickness
    box((-W, -T, -W), (W, 0.0, W), FLOOR)
    box((-W, 0.0, -W - T), (W, H, -W), WALL)  # back wall
    box((-W - T, 0.0, -W), (-W, H, W), WALL)  # left wall
    box((W, 0.0, -W), (W + T, H, W), WALL)  # right wall
    box((-W - T, H, -W - T), (W + T, H + T, W), CEIL)  # camera side (+Z) left open

    # table: 1.4 x 0.8 m top at 0.75 m, four legs
    tc = np.array([0.0, 0.0, -0.5])
    top_y, thick, hx, hz, leg = 0.75, 0.05, 0.7, 0.4, 0.06
    box(tc + (-hx, top_y - thick, -hz), tc + (hx, top_y, hz), TABLE)
    for sx in (-1, 1):
        for sz in (-1, 1):
            cx, cz = tc[0] + sx * (hx - 0.08), tc[2] + sz * (hz - 0.08)
            box((cx - leg / 2, 0.0, cz - leg / 2), (cx + leg / 2, top_y - thick, cz + leg / 2), TABLE)

    side, bottom, vase_top = _vase((-0.1, top_y, -0.45))
    b.add(side[0], side[1], side[2], None, VASE)
    b.add(bottom[0], bottom[1], bottom[2], None, VASE)
    box((0.25, top_y, -0.65), (0.5, top_y + 0.12, -0.45), BOOK)  # a stack of books
    pos, idx, nrm = _sphere((-1.1, 0.25, -1.2), 0.25)
    b.add(pos, idx, nrm, None, BALL)

    scene = b.build("default", materials, [])
    scene.lights = [
        Light("point", (5.9, 5.7, 5.35), position=(0.2, 2.3, 0.0)),  # ceiling lamp, warm
        Light("directional", (1.1, 1.14, 1.24), direction=_t3(_normalize_rows(np.array([[0.35, -0.5, -1.0]]))[0])),
    ]
    scene.camera = CameraSpec(
        position=(0.3, 1.4, 0.6),
        target=(vase_top[0], vase_top[1] - 0.12, vase_top[2]),
        up=(0.0, 1.0, 0.0),
        vfov_deg=50.0,
        aspect=None,
    )
    scene.gaze_targets = [
        GazeTarget("red_vase_top", vase_top),
        GazeTarget("books", (0.375, top_y + 0.12, -0.55)),
        GazeTarget("green_ball", (-1.1, 0.5, -1.2)),
    ]
    scene.path = None
    _check_geometry(scene, "default")
    return scene
