"""glTF 2.0 checks made before anything is decoded: the JSON's types, indices and ranges, and
every buffer, bufferView and accessor against the bytes really there.

The loader (gltf.py) decodes accessors and images as the JSON says, so a hostile file could make
it allocate without bound, read past a buffer, or loop. After `check_gltf` none of that can happen,
and each problem is reported as one line naming the file and the bad value.
"""

from __future__ import annotations

import base64
import binascii
import struct
from pathlib import Path

from ..errors import FovrayError
from .files import MAX_IMAGE_BYTES, MAX_MESH_BYTES, SceneFiles
from .soup import MAX_TEXTURE_PIXELS
from .values import MAX_INTENSITY, MAX_VFOV_DEG, MIN_VFOV_DEG, is_index, is_number, parse_json, short

COMPONENT_SIZE = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
TYPE_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
FLOAT, INDEX_TYPES = 5126, (5121, 5123, 5125)
MAX_COUNT = 1 << 31  # elements of one accessor


def read_gltf(p: Path, data: bytes) -> tuple[dict, bytes | None]:
    """(the glTF JSON, the GLB binary chunk or None) from a .glb or .gltf file's bytes."""
    where = f"glTF file {p}"
    if data[:4] != b"glTF" and p.suffix.lower() != ".glb":
        return parse_json(data, where), None
    if len(data) < 20:
        raise FovrayError(f"cannot parse scene file {p}: file is {len(data)} bytes, too short for a GLB header")
    magic, version, length, jlen, jtype = struct.unpack_from("<4sIII4s", data)
    if magic != b"glTF":
        raise FovrayError(f"cannot parse scene file {p}: bad GLB magic {magic!r} (expected b'glTF')")
    if version != 2:
        raise FovrayError(f"cannot parse scene file {p}: GLB version {version}: only glTF 2.0 is supported")
    if jtype != b"JSON":
        raise FovrayError(f"cannot parse scene file {p}: GLB first chunk is {jtype!r}, expected b'JSON'")
    if length > len(data) or 20 + jlen > len(data):
        raise FovrayError(f"cannot parse scene file {p}: GLB header says {length} bytes, file has {len(data)} (truncated)")
    j = parse_json(data[20 : 20 + jlen], where)
    off = 20 + jlen + (-jlen % 4)
    binary = None
    if off + 8 <= min(length, len(data)):
        blen, btype = struct.unpack_from("<I4s", data, off)
        if btype == b"BIN\0":
            if off + 8 + blen > len(data):
                raise FovrayError(f"cannot parse scene file {p}: GLB BIN chunk of {blen} bytes runs past the file end")
            binary = data[off + 8 : off + 8 + blen]
    return j, binary


def _list(j: dict, key: str, where: str) -> list:
    v = j.get(key, [])
    if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
        raise FovrayError(f"{where}: {key!r} must be a list of objects, got {short(v)}")
    return v


def _dict(d: dict, key: str, what: str) -> dict:
    v = d.get(key, {})
    if not isinstance(v, dict):
        raise FovrayError(f"{what}.{key} must be an object, got {short(v)}")
    return v


def _int(d: dict, key: str, what: str, lo: int, hi: int, default=None) -> int:
    v = d.get(key, default)
    if not (isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi):
        raise FovrayError(f"{what}.{key} {short(v)} is not usable: allowed an integer {lo}..{hi}")
    return v


def _ref(d: dict, key: str, what: str, n: int, required: bool = False):
    """d[key] as an index into a list of n, or None when absent and not required."""
    if key not in d and not required:
        return None
    v = d.get(key)
    if not is_index(v, n):
        raise FovrayError(f"{what}.{key} {short(v)} is not usable: allowed an index 0..{n - 1}" if n else
                          f"{what}.{key} {short(v)} is not usable: the file has none to refer to")
    return v


def _nums(d: dict, key: str, what: str, n: int, lo=None, hi=None):
    v = d[key]
    if not (isinstance(v, list) and len(v) == n and all(is_number(x) for x in v)):
        raise FovrayError(f"{what}.{key} {short(v)} is not usable: allowed {n} finite numbers")
    if (lo is not None and min(v) < lo) or (hi is not None and max(v) > hi):
        raise FovrayError(f"{what}.{key} {short(v)} is not usable: allowed {n} numbers in {lo}..{hi}")
    return v


def buffer_bytes(p: Path, j: dict, binary: bytes | None, files: SceneFiles) -> list[bytes]:
    """The bytes of each buffer (files via SceneFiles, so recorded)."""
    where = f"glTF file {p}"
    out = []
    for i, b in enumerate(_list(j, "buffers", where)):
        what = f"{where}: buffers[{i}]"
        n = _int(b, "byteLength", what, 1, MAX_MESH_BYTES)
        uri = b.get("uri")
        if uri is None:
            if i != 0 or binary is None:
                raise FovrayError(f"{what} has no uri: allowed only for buffer 0 of a .glb with a BIN chunk")
            data = binary
        else:
            data = uri_bytes(p, uri, what, files, MAX_MESH_BYTES)
        if len(data) < n:
            raise FovrayError(f"{what}.byteLength {n} is not usable: the buffer holds {len(data)} bytes")
        out.append(data)
    return out


def uri_bytes(p: Path, uri, what: str, files: SceneFiles, limit: int) -> bytes:
    """A buffer or image URI: base64 data, else a (percent-encoded) file name beside the glTF."""
    if not isinstance(uri, str) or not uri or "\0" in uri:
        raise FovrayError(f"{what}.uri {short(uri)} is not usable: allowed a file name or a base64 data URI")
    k = uri.find("base64,")
    if k >= 0:
        try:
            return base64.b64decode(uri[k + 7 :])
        except (binascii.Error, ValueError) as e:
            raise FovrayError(f"{what}.uri is not usable: bad base64 data ({e})") from None
    if uri.startswith("data:"):
        raise FovrayError(f"{what}.uri {short(uri)} is not usable: allowed base64 data URIs only")
    from urllib.parse import unquote

    name = unquote(uri)  # glTF URIs are percent-encoded: "Box%20With%20Spaces.bin"
    return files.read(p.parent / name, f"file {name!r} referenced by {p}", limit)


def check_gltf(p: Path, j: dict, buffers: list[bytes], files: SceneFiles) -> None:
    """Everything the loader reads from the JSON, checked (see the module doc)."""
    where = f"glTF file {p}"
    if not isinstance(j, dict):
        raise FovrayError(f"cannot parse scene file {p}: glTF JSON is not an object")
    asset = _dict(j, "asset", where)
    ext_req = j.get("extensionsRequired", [])
    if not isinstance(ext_req, list) or not all(isinstance(e, str) for e in ext_req):
        raise FovrayError(f"{where}: extensionsRequired {short(ext_req)} is not usable: allowed a list of names")
    if not isinstance(asset.get("version", "2.0"), str):
        raise FovrayError(f"{where}: asset.version {short(asset.get('version'))} is not usable: allowed a string such as '2.0'")
    views = _list(j, "bufferViews", where)
    for i, v in enumerate(views):
        what = f"{where}: bufferViews[{i}]"
        b = _ref(v, "buffer", what, len(buffers), required=True)
        blen = j["buffers"][b]["byteLength"]
        off = _int(v, "byteOffset", what, 0, MAX_MESH_BYTES, 0)
        n = _int(v, "byteLength", what, 0, MAX_MESH_BYTES)  # 0 breaks the spec's letter only: an empty mesh is reported as such
        if off + n > blen:
            raise FovrayError(f"{what} (bytes {off}..{off + n}) is not usable: it runs past the end of buffer {b} ({blen} bytes)")
        if "byteStride" in v:
            _int(v, "byteStride", what, 4, 252)
    accessors = _list(j, "accessors", where)
    for i, a in enumerate(accessors):
        what = f"{where}: accessors[{i}]"
        ct = a.get("componentType")
        if not isinstance(ct, int) or ct not in COMPONENT_SIZE:
            raise FovrayError(f"{what}.componentType {short(ct)} is not usable: allowed {', '.join(map(str, COMPONENT_SIZE))}")
        if not isinstance(a.get("type"), str) or a["type"] not in TYPE_WIDTH:
            raise FovrayError(f"{what}.type {short(a.get('type'))} is not usable: allowed {', '.join(TYPE_WIDTH)}")
        count = _int(a, "count", what, 0, MAX_COUNT)
        elem = COMPONENT_SIZE[ct] * TYPE_WIDTH[a["type"]]
        off = _int(a, "byteOffset", what, 0, MAX_MESH_BYTES, 0)
        if not isinstance(a.get("normalized", False), bool):
            raise FovrayError(f"{what}.normalized {short(a.get('normalized'))} is not usable: allowed true or false")
        vi = _ref(a, "bufferView", what, len(views))
        if vi is None:
            if count * elem > MAX_MESH_BYTES:
                raise FovrayError(f"{what}: {count} elements without a bufferView are not usable: allowed at most {MAX_MESH_BYTES} bytes")
            continue
        stride = views[vi].get("byteStride", elem)
        if stride < elem:
            raise FovrayError(f"{what}: byteStride {stride} of bufferViews[{vi}] is smaller than one {a['type']} element ({elem} bytes)")
        end = off + stride * (count - 1) + elem if count else off
        if end > views[vi]["byteLength"]:
            raise FovrayError(
                f"{what} ({count} x {a['type']}, bytes {off}..{end}) is not usable: "
                f"it runs past the end of bufferViews[{vi}] ({views[vi]['byteLength']} bytes)"
            )
    textures = _list(j, "textures", where)
    images = _list(j, "images", where)
    for i, im in enumerate(images):
        what = f"{where}: images[{i}]"
        vi = _ref(im, "bufferView", what, len(views))
        if vi is not None:
            v = views[vi]
            off = v.get("byteOffset", 0)
            _check_image_size(buffers[v["buffer"]][off : off + v["byteLength"]], what)
        elif "uri" in im:  # a file that cannot be read is reported (or warned about) where a material uses it
            try:
                data = uri_bytes(p, im["uri"], what, files, MAX_IMAGE_BYTES)
            except FovrayError:
                continue
            _check_image_size(data, what)
    for i, t in enumerate(textures):
        _ref(t, "source", f"{where}: textures[{i}]", len(images))
    materials = _list(j, "materials", where)
    for k, m in enumerate(materials):
        what = f"{where}: materials[{k}]"
        if not isinstance(m.get("name", ""), str):
            raise FovrayError(f"{what}.name {short(m.get('name'))} is not usable: allowed a string")
        pbr = _dict(m, "pbrMetallicRoughness", what)
        if "baseColorFactor" in pbr:
            _nums(pbr, "baseColorFactor", f"{what}.pbrMetallicRoughness", 4, 0.0, 1.0)
        for holder, key in ((pbr, "baseColorTexture"), (pbr, "metallicRoughnessTexture"), (m, "normalTexture"),
                            (m, "occlusionTexture"), (m, "emissiveTexture")):
            if key in holder:
                ti = _dict(holder, key, what)
                _ref(ti, "index", f"{what}.{key}", len(textures), required=True)
                _int(ti, "texCoord", f"{what}.{key}", 0, 1 << 16, 0)
        for key in ("metallicFactor", "roughnessFactor", "alphaCutoff"):
            d = pbr if key != "alphaCutoff" else m
            if key in d and not (is_number(d[key]) and d[key] >= 0 and (key == "alphaCutoff" or d[key] <= 1)):
                raise FovrayError(f"{what}.{key} {short(d[key])} is not usable: allowed a number in 0..1" if key != "alphaCutoff"
                                  else f"{what}.alphaCutoff {short(d[key])} is not usable: allowed a number >= 0")
        if "emissiveFactor" in m:
            _nums(m, "emissiveFactor", what, 3, 0.0, 1.0)
        es = _dict(_dict(m, "extensions", what), "KHR_materials_emissive_strength", f"{what}.extensions")
        if "emissiveStrength" in es and not (is_number(es["emissiveStrength"]) and 0 <= es["emissiveStrength"] <= MAX_INTENSITY):
            raise FovrayError(f"{what}.extensions.KHR_materials_emissive_strength.emissiveStrength {short(es['emissiveStrength'])} "
                              f"is not usable: allowed 0 .. {MAX_INTENSITY:g}")
    meshes = _list(j, "meshes", where)
    for mi, mesh in enumerate(meshes):
        prims = mesh.get("primitives")
        if not isinstance(prims, list) or not all(isinstance(x, dict) for x in prims):
            raise FovrayError(f"{where}: meshes[{mi}].primitives {short(prims)} is not usable: allowed a list of objects")
        for pi, prim in enumerate(prims):
            _check_targets(j, f"{where}: meshes[{mi}].primitives[{pi}]", prim)
            _check_primitive(j, f"{where}: meshes[{mi}].primitives[{pi}]", prim, len(materials))
    _check_nodes(j, where, len(meshes))


def _check_image_size(data: bytes, what: str) -> None:
    """Refuse an image too large to decode from its header alone (images are decoded whole)."""
    import io
    import warnings

    from PIL import Image

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            w, h = Image.open(io.BytesIO(data)).size
    except Image.DecompressionBombError:
        raise FovrayError(f"{what} of more than {2 * Image.MAX_IMAGE_PIXELS} texels is not usable: "
                          f"allowed at most {MAX_TEXTURE_PIXELS} texels") from None
    except Exception:  # not an image PIL knows: reported where a material uses it
        return
    if w * h > MAX_TEXTURE_PIXELS:
        raise FovrayError(f"{what} of {w}x{h} texels is not usable: allowed at most {MAX_TEXTURE_PIXELS} texels")


_ANY_INT = (5120, 5121, 5122, 5123)
_ATTRIBUTE_RULES = {  # attribute: (types, component types allowed); integers: KHR_mesh_quantization
    "POSITION": (("VEC3",), (FLOAT,) + _ANY_INT),
    "NORMAL": (("VEC3",), (FLOAT, 5120, 5122)),
    "TANGENT": (("VEC4",), (FLOAT, 5120, 5122)),
    "TEXCOORD_0": (("VEC2",), (FLOAT,) + _ANY_INT),
    "COLOR_0": (("VEC3", "VEC4"), (FLOAT, 5121, 5123)),
    "JOINTS_0": (("VEC4",), (5121, 5123)),
    "WEIGHTS_0": (("VEC4",), (FLOAT, 5121, 5123)),
}


def _check_primitive(j: dict, what: str, prim: dict, n_materials: int) -> None:
    accessors = j.get("accessors", [])
    mode = _int(prim, "mode", what, 0, 6, 4)
    attrs = prim.get("attributes")
    if not isinstance(attrs, dict):
        raise FovrayError(f"{what}.attributes {short(attrs)} is not usable: allowed an object of accessor indices")
    for name in attrs:
        _ref(attrs, name, f"{what}.attributes", len(accessors))
    _ref(prim, "material", what, n_materials)
    _ref(prim, "indices", what, len(accessors))
    if mode not in (4, 5, 6):  # points and lines: no surface (the loader warns)
        return
    if "POSITION" not in attrs:
        raise FovrayError(f"{what} has no POSITION attribute: allowed primitives with positions")
    count = accessors[attrs["POSITION"]]["count"]
    for name, (typ, comps) in _ATTRIBUTE_RULES.items():
        if name not in attrs:
            continue
        a = accessors[attrs[name]]
        if a["type"] not in typ or a["componentType"] not in comps:
            raise FovrayError(
                f"{what}: {name} accessor {attrs[name]} ({a['type']}, componentType {a['componentType']}) is not usable: "
                f"allowed {' or '.join(typ)} of componentType {' or '.join(map(str, comps))}"
            )
        if a["count"] != count:
            raise FovrayError(f"{what}: {name} has {a['count']} elements, POSITION {count}: they must match")
    idx = _ref(prim, "indices", what, len(accessors))
    if idx is not None:
        a = accessors[idx]
        if a["type"] != "SCALAR" or a["componentType"] not in INDEX_TYPES or a.get("normalized"):
            raise FovrayError(
                f"{what}: indices accessor {idx} ({a['type']}, componentType {a['componentType']}) is not usable: "
                f"allowed SCALAR of componentType 5121, 5123 or 5125 (unsigned integers)"
            )
        n = a["count"]
    else:
        n = count
    if mode == 4 and n % 3:
        raise FovrayError(f"{what}: {n} triangle vertices is not usable: allowed a multiple of 3")


def _check_targets(j: dict, what: str, prim: dict) -> None:
    """Morph targets: objects of POSITION/NORMAL/TANGENT float VEC3 accessors of POSITION's count."""
    targets = prim.get("targets", [])
    if not isinstance(targets, list) or not all(isinstance(t, dict) for t in targets):
        raise FovrayError(f"{what}.targets {short(targets)} is not usable: allowed a list of objects")
    acc = j.get("accessors", [])
    pos = prim.get("attributes", {}).get("POSITION") if isinstance(prim.get("attributes"), dict) else None
    for ti, t in enumerate(targets):
        for name, ai in t.items():
            _ref(t, name, f"{what}.targets[{ti}]", len(acc))
            a = acc[ai]
            if a["type"] != "VEC3" or (is_index(pos, len(acc)) and a["count"] != acc[pos]["count"]):
                raise FovrayError(f"{what}.targets[{ti}].{name} accessor {ai} is not usable: allowed VEC3 with POSITION's count")


def _check_nodes(j: dict, where: str, n_meshes: int) -> None:
    nodes = _list(j, "nodes", where)
    cameras = _list(j, "cameras", where)
    lights = _list(_dict(_dict(j, "extensions", where), "KHR_lights_punctual", f"{where}: extensions"), "lights", where)
    parent = {}
    for i, n in enumerate(nodes):
        what = f"{where}: nodes[{i}]"
        _ref(n, "mesh", what, n_meshes)
        _ref(n, "camera", what, len(cameras))
        li = _dict(_dict(n, "extensions", what), "KHR_lights_punctual", f"{what}.extensions")
        _ref(li, "light", f"{what}.extensions.KHR_lights_punctual", len(lights))
        kids = n.get("children", [])
        if not isinstance(kids, list):
            raise FovrayError(f"{what}.children {short(kids)} is not usable: allowed a list of node indices")
        for c in kids:
            if not is_index(c, len(nodes)):
                raise FovrayError(f"{what}.children entry {short(c)} is not usable: allowed an index 0..{len(nodes) - 1}")
            if c in parent or c == i:
                raise FovrayError(f"{where}: node {c} has two parents or is its own: the node graph must be a forest")
            parent[c] = i
        if "matrix" in n:
            _nums(n, "matrix", what, 16)
        for key, k in (("translation", 3), ("rotation", 4), ("scale", 3)):
            if key in n:
                _nums(n, key, what, k)
        if "rotation" in n and not any(n["rotation"]):
            raise FovrayError(f"{what}.rotation {n['rotation']} is not usable: allowed a non-zero quaternion")
    for i in range(len(nodes)):  # a cycle has no root: walk up from every node
        seen, k = set(), i
        while k in parent:
            if k in seen:
                raise FovrayError(f"{where}: node {k} is its own ancestor: the node graph must be a forest")
            seen.add(k)
            k = parent[k]
    scenes = _list(j, "scenes", where)
    if scenes:
        _int(j, "scene", where, 0, len(scenes) - 1, 0)
    for si, s in enumerate(scenes):
        roots = s.get("nodes", [])
        if not isinstance(roots, list) or not all(is_index(r, len(nodes)) for r in roots) or len(set(roots)) != len(roots):
            raise FovrayError(f"{where}: scenes[{si}].nodes {short(roots)} is not usable: allowed distinct node indices 0..{len(nodes) - 1}")
    for ci, c in enumerate(cameras):
        what = f"{where}: cameras[{ci}]"
        if c.get("type") == "perspective":
            pc = _dict(c, "perspective", what)
            y = pc.get("yfov")
            lo, hi = MIN_VFOV_DEG * 3.141592653589793 / 180, MAX_VFOV_DEG * 3.141592653589793 / 180
            if not is_number(y) or not lo <= y <= hi:
                raise FovrayError(f"{what}.perspective.yfov {short(y)} is not usable: allowed radians in (0, pi), {lo:.3g} .. {hi:.6g}")
            ar = pc.get("aspectRatio")
            if ar is not None and not (is_number(ar) and 1e-3 <= ar <= 1e3):
                raise FovrayError(f"{what}.perspective.aspectRatio {short(ar)} is not usable: allowed 0.001 .. 1000")
    for li, d in enumerate(lights):
        what = f"{where}: KHR_lights_punctual lights[{li}]"
        if "color" in d:
            _nums(d, "color", what, 3, 0.0, MAX_INTENSITY)
        inten = d.get("intensity", 1.0)
        if not is_number(inten) or not 0 <= inten <= MAX_INTENSITY:
            raise FovrayError(f"{what}.intensity {short(inten)} is not usable: allowed 0 .. {MAX_INTENSITY:g}")
        rgb = [float(x) * float(inten) for x in d.get("color", [1.0, 1.0, 1.0])]
        if max(rgb) > MAX_INTENSITY:
            raise FovrayError(f"{what}: color x intensity {short(rgb)} is not usable: allowed 0 .. {MAX_INTENSITY:g}")
