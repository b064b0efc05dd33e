"""glTF 2.0 (.glb / .gltf), decoded here in numpy (gltf_accessors, gltf_meshes, gltf_materials):
buffers, accessors, primitives of every triangle mode, morph targets, skins, instancing, Draco,
quantized attributes, materials and their samplers, cameras and KHR_lights_punctual. The file is
checked first (gltf_checks.py). A feature that changes the image and is not honoured is refused
when required and warned about (one line naming it and the file) when only used.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from .files import SceneFiles
from .gltf_checks import buffer_bytes, check_gltf, read_gltf
from .gltf_materials import MaterialReader
from .gltf_meshes import PrimitiveReader
from .model import DEFAULT_GREY, CameraSpec, Light, Material, Scene
from .soup import MeshBuilder
from .values import MAX_COORD, short, t3, unit3

# honoured, so a file may require them
_SUPPORTED = ("KHR_lights_punctual", "KHR_draco_mesh_compression", "KHR_mesh_quantization", "KHR_texture_transform",
              "KHR_materials_emissive_strength", "EXT_mesh_gpu_instancing", "EXT_texture_webp")
# what they mean does not change the image fovray draws (or, for basisu, a PNG fallback is used)
_HARMLESS = ("KHR_materials_variants", "KHR_xmp_json_ld", "KHR_texture_basisu", "FB_ngon_encoding")


def gltf_world_nodes(j: dict, every_root: bool = False):
    """(node dict, world matrix) for every node of the active scene (every_root: of the whole
    forest, as skins' joints may lie outside it), parents first, in file order (trimesh's
    graph is not used: 4.5.3 leaves the first camera node out, cutting off its children).
    """
    from trimesh import transformations as tf

    nodes = j.get("nodes", [])
    if j.get("scenes") and not every_root:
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
        with np.errstate(over="ignore", invalid="ignore"):  # huge values are reported as vertices
            if "matrix" in n:
                local = np.array(n["matrix"], np.float64).reshape(4, 4).T  # column-major in the file
            else:  # T @ R @ S; glTF quaternions are xyzw, trimesh's wxyz
                local = tf.translation_matrix(n.get("translation", [0.0, 0.0, 0.0]))
                local = local @ tf.quaternion_matrix(np.roll(n.get("rotation", [0.0, 0.0, 0.0, 1.0]), 1))
                local = local @ np.diag([*n.get("scale", [1.0, 1.0, 1.0]), 1.0])
            M = parent @ local
        yield i, n, M
        stack.extend((c, M) for c in reversed(n.get("children", [])))


def load_gltf(p: Path, data: bytes, decode_srgb: bool, files: SceneFiles) -> Scene:
    j, binary = read_gltf(p, data)
    if not isinstance(j, dict):
        raise FovrayError(f"cannot parse scene file {p}: glTF JSON is not an object")
    asset = j.get("asset", {})
    if not isinstance(asset, dict):
        raise FovrayError(f"glTF file {p}: asset {short(asset)} is not usable: allowed an object such as {{\"version\": \"2.0\"}}")
    ver = short(asset.get("version", "2.0"), 20).strip("'")
    if not ver.startswith("2"):
        raise FovrayError(f"glTF file {p} is version {ver}: only glTF 2.0 is supported")
    ext_req = j.get("extensionsRequired", [])
    ext_req = [e for e in ext_req if isinstance(e, str)] if isinstance(ext_req, list) else []
    if "KHR_texture_basisu" in ext_req:
        raise FovrayError(f"glTF file {p} requires extension KHR_texture_basisu (KTX2/BasisU images), which is not supported: "
                          f"allowed PNG, JPEG and WebP images")
    # a required extension changes what the file means: loading it without would render something else
    bad = [e for e in ext_req if e not in _SUPPORTED]
    if bad:
        raise FovrayError(f"glTF file {p} requires extension {short(bad[0])}, which is not supported: allowed {', '.join(_SUPPORTED)}")
    mats_json = j.get("materials", [])
    for k, m in enumerate(mats_json if isinstance(mats_json, list) else []):
        bt = m.get("pbrMetallicRoughness", {}).get("baseColorTexture", {}) if isinstance(m, dict) else {}
        tc = bt.get("texCoord", 0) if isinstance(bt, dict) else 0
        if isinstance(tc, int) and tc != 0:
            raise FovrayError(f"glTF file {p}: material {k} takes its baseColorTexture from TEXCOORD_{tc}: only TEXCOORD_0 is supported")
    buffers = buffer_bytes(p, j, binary, files)
    check_gltf(p, j, buffers, files)
    where = f"glTF file {p}"
    mr = MaterialReader(p, j, buffers, files, decode_srgb)
    used = j.get("extensionsUsed", [])
    for name in used if isinstance(used, list) else []:
        if isinstance(name, str) and name not in _SUPPORTED and name not in _HARMLESS:
            mr.warn_once(name, f"{where} uses extension {short(name)}, which fovray does not honour: drawn without it")
    if j.get("animations"):
        mr.warn_once("anim", f"{where} has animations, which fovray does not play: drawn in the nodes' default pose")
    materials = [mr.material(k) for k in range(len(mats_json))]
    default_mat = None
    b = MeshBuilder(where)
    pr = PrimitiveReader(j, buffers, where, mr.warn_once)
    world = {i: M for i, _, M in gltf_world_nodes(j, every_root=True)} if j.get("skins") else {}
    camera, lights = None, []
    light_defs = j.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    for _, node, M in gltf_world_nodes(j):
        mi = node.get("mesh")
        if mi is not None:
            mesh = j["meshes"][mi]
            weights = node.get("weights", mesh.get("weights"))
            skin = None
            if isinstance(node.get("skin"), int) and 0 <= node["skin"] < len(j.get("skins", [])):
                skin = pr.skin(node["skin"], world)
                mr.warn_once("skin", f"{where} has skins: posed by its joints' node transforms (the rest pose), not animated")
            for pi, prim in enumerate(mesh["primitives"]):
                a = pr.local(mi, pi, weights)
                if a is None:
                    continue
                mat = prim.get("material")
                if mat is None:
                    if default_mat is None:
                        materials.append(Material("default", DEFAULT_GREY, -1, metallic=1.0, double_sided=False))  # glTF's default material
                        default_mat = len(materials) - 1
                    mat = default_mat
                for Mi in pr.instances(node, M):
                    pr.place(b, a, Mi, mat, skin)
        if "camera" in node and camera is None and j["cameras"][node["camera"]].get("type") == "perspective":
            camera = (j["cameras"][node["camera"]]["perspective"], M, node["camera"])
        li = node.get("extensions", {}).get("KHR_lights_punctual", {}).get("light")
        if li is not None and (light := _punctual_light(light_defs[li], M, f"{where}: light {li}")) is not None:
            lights.append(light)

    scene = b.build(p.stem, materials, mr.textures)
    scene.lights = lights
    if camera is not None:  # the first perspective camera; glTF cameras look down -Z, +Y up
        persp, M, ci = camera
        what = f"{where}: camera {ci}"
        cam_pos = _node_position(M, what)
        fwd = np.array(unit3(-M[:3, 2], f"{what} view direction (its node's -Z axis)", rows=True))
        up = np.array(unit3(M[:3, 1], f"{what} up (its node's +Y axis)", rows=True))
        if np.linalg.norm(np.cross(fwd, up)) < 1e-6:
            raise FovrayError(f"{what}: its node's transform is not usable: the view and up directions are parallel")
        dist = 1.0
        if scene.triangle_count and (np.abs(scene.vertices) <= MAX_COORD).all():  # else refused by check_geometry
            lo, hi = scene.bounds
            dist = float(np.dot((lo + hi) / 2.0 - cam_pos, fwd))
            dist = max(dist, 1e-3 * float(np.linalg.norm(hi - lo)), 1e-3)
        aspect = float(persp["aspectRatio"]) if persp.get("aspectRatio") else None
        scene.camera = CameraSpec(t3(cam_pos), t3(cam_pos + dist * fwd), t3(up), math.degrees(float(persp["yfov"])), aspect)
    return scene


def _node_position(M: np.ndarray, what: str) -> np.ndarray:
    pos = M[:3, 3]
    if not (np.isfinite(pos).all() and np.abs(pos).max() <= MAX_COORD):
        raise FovrayError(f"{what} position {pos.tolist()} is not usable: allowed finite coordinates within +-{MAX_COORD:g} m")
    return pos


def _punctual_light(d: dict, M: np.ndarray, what: str) -> Light | None:
    """KHR_lights_punctual -> Light; intensity = colour * intensity (cd for point, lux for directional)."""
    kind = d.get("type")
    rgb = np.array(d.get("color", [1.0, 1.0, 1.0]), np.float64) * float(d.get("intensity", 1.0))
    if kind == "directional":  # lights shine down their local -Z
        return Light("directional", t3(rgb), direction=unit3(-M[:3, 2], f"{what} direction (its node's -Z axis)", rows=True))
    rng = d.get("range")
    rng = float(rng) if isinstance(rng, (int, float)) and not isinstance(rng, bool) and rng > 0 else None
    if kind == "point":
        return Light("point", t3(rgb), position=t3(_node_position(M, what)), range=rng)
    if kind == "spot":
        sp = d.get("spot", {}) if isinstance(d.get("spot"), dict) else {}
        inner, outer = sp.get("innerConeAngle", 0.0), sp.get("outerConeAngle", math.pi / 4)
        if not (isinstance(inner, (int, float)) and isinstance(outer, (int, float)) and 0 <= inner < outer <= math.pi / 2):
            raise FovrayError(f"{what}: spot cone inner {short(inner)}, outer {short(outer)} is not usable: "
                              f"allowed 0 <= innerConeAngle < outerConeAngle <= pi/2")
        return Light("spot", t3(rgb), position=t3(_node_position(M, what)),
                     direction=unit3(-M[:3, 2], f"{what} direction (its node's -Z axis)", rows=True),
                     inner_cone=float(inner), outer_cone=float(outer), range=rng)
    return None
