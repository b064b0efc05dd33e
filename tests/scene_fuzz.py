"""Hypothesis strategies for scene files (glTF as .gltf/.glb/.bin, OBJ + MTL + texture, PLY,
scene.json), valid and corrupted, and the property every load must satisfy.

The property (`check_load`): load_scene returns a valid Scene (finite float32 bounds, indices,
materials and textures in range, finite lights and camera) or raises FovrayError with one
non-empty line; never another exception, never longer than a per-case time limit, and every file
in the case's folder byte-for-byte unchanged. Used by tests/scene/test_scene_fuzz.py (a small fixed
budget) and benchmarks/fuzz_loaders.py (long runs).
"""

from __future__ import annotations

import hashlib
import json
import math
import signal
import struct
from pathlib import Path

import numpy as np
from hypothesis import strategies as st

from fovray.errors import FovrayError
from fovray.scene import Scene, load_scene
from scene_files import gltf_doc, png_bytes, write_gltf

CASE_SECONDS = 20.0  # per load; a hang shows up as LoadHung


class LoadHung(Exception):
    pass


# ---------------------------------------------------------------------------------------------
# values

EXTREME_FLOATS = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-320, -1e-310, 1e-45, 3e38, -3e38, 1e39, 1e308, 1e13,
                  float("nan"), float("inf"), float("-inf"), math.pi]
EXTREME_INTS = [0, 1, -1, 2, 3, 4, 5, 7, 255, 5120, 5121, 5122, 5123, 5125, 5126, 2**31, 2**32, 10**12, 10**40, -(2**31)]

floats = st.one_of(st.sampled_from(EXTREME_FLOATS), st.floats(-10, 10, allow_nan=False), st.floats(allow_nan=True))
ints = st.one_of(st.sampled_from(EXTREME_INTS), st.integers(-10, 50))
mild = st.one_of(st.floats(-10, 10, allow_nan=False), st.sampled_from([0.0, 1.0, -1.0]))
json_scalars = st.one_of(st.none(), st.booleans(), ints, floats, st.text(max_size=8),
                         st.sampled_from(["VEC2", "VEC3", "SCALAR", "MAT4", "point", "directional", "spot", "perspective"]))
json_values = st.recursive(json_scalars, lambda c: st.one_of(st.lists(c, max_size=5), st.dictionaries(st.text(max_size=6), c, max_size=4)),
                           max_leaves=12)


def _paths(obj, prefix=()):
    """Every (path) into a JSON object, containers included."""
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


@st.composite
def mutated_json(draw, doc: dict, max_edits: int = 3):
    """doc with a few random edits: a value replaced, a key deleted or added, a list entry appended."""
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.sampled_from([0, 0] + list(range(max_edits + 1))))):  # unedited a third of the time or more
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        op = draw(st.sampled_from(["set", "set", "set", "delete", "add", "append"]))
        if op == "set":
            parent[path[-1]] = draw(json_values)
        elif op == "delete":
            del parent[path[-1]]
        elif op == "add" and isinstance(parent[path[-1]], dict):
            parent[path[-1]][draw(st.sampled_from(["count", "type", "byteOffset", "byteStride", "mode", "children",
                                                   "scale", "matrix", "material", "sparse", "normalized", "uri", "x"]))] = draw(json_values)
        elif op == "append" and isinstance(parent[path[-1]], list):
            parent[path[-1]].append(draw(json_values))
    return doc


byte_edits = st.lists(st.tuples(st.sampled_from(["flip", "truncate", "insert", "float"]), st.floats(0, 1),
                                 st.integers(1, 255), st.binary(min_size=1, max_size=8),
                                 st.sampled_from([float("nan"), float("inf"), 3e38, 1e-45, -0.0])), max_size=4)


def apply_edits(data: bytes, edits) -> bytes:
    """Byte-level corruption: flip a byte, cut the file, insert bytes, overwrite a float."""
    b = bytearray(data)
    for op, frac, x, ins, f in edits:
        if not b:
            break
        i = min(int(frac * len(b)), len(b) - 1)
        if op == "flip":
            b[i] ^= x
        elif op == "truncate":
            del b[i:]
        elif op == "insert":
            b[i:i] = ins
        elif len(b) >= 4:
            i = min(i - i % 4, len(b) - 4)
            b[i:i + 4] = struct.pack("<f", f)
    return bytes(b)


@st.composite
def mutated_bytes(draw, data: bytes, max_edits: int = 3) -> bytes:
    return apply_edits(data, draw(byte_edits)[:max_edits])


# ---------------------------------------------------------------------------------------------
# files: each strategy returns a function that writes the case into a folder and names the path to load

@st.composite
def geometry(draw):
    n = draw(st.integers(1, 8))
    pos = draw(st.lists(st.tuples(floats, floats, floats), min_size=n, max_size=n)) if draw(st.integers(0, 3)) == 0 \
        else [(float(i % 3), float(i // 3), float(i % 2)) for i in range(n)]
    t = draw(st.integers(0, 4))
    hi = n + 2 if draw(st.integers(0, 4)) == 0 else n - 1
    idx = draw(st.lists(st.integers(0, max(hi, 0)), min_size=3 * t, max_size=3 * t))
    return np.array(pos, np.float64), idx


@st.composite
def gltf_case(draw):
    pos, idx = draw(geometry())
    n = len(pos)
    with np.errstate(over="ignore", invalid="ignore"):
        pos32 = pos.astype(np.float32)
    normals = np.tile([0.0, 0.0, 1.0], (n, 1)) if draw(st.booleans()) else None
    uvs = np.zeros((n, 2)) if draw(st.booleans()) else None
    j, data = gltf_doc(pos32, idx or [0, 0, 0], normals, uvs)
    extras = draw(st.sets(st.sampled_from(["camera", "point", "directional", "texture", "child"])))
    if "camera" in extras:
        j["cameras"] = [{"type": "perspective", "perspective": {"yfov": draw(floats), "znear": 0.1}}]
        j["nodes"].append({"camera": 0, "translation": [0, 0, 5]})
    for kind in ("point", "directional"):
        if kind in extras:
            lights = j.setdefault("extensions", {}).setdefault("KHR_lights_punctual", {"lights": []})["lights"]
            lights.append({"type": kind, "intensity": draw(floats), "color": [1, 1, 1]})
            j["nodes"].append({"extensions": {"KHR_lights_punctual": {"light": len(lights) - 1}},
                               "rotation": [draw(floats), 0, 0, 1]})
    texture = None
    if "texture" in extras and uvs is not None:
        texture = draw(st.sampled_from([png_bytes(), png_bytes()[:30], b"junk"]))
        j["images"] = [{"uri": "tex.png"}]
        j["textures"] = [{"source": 0}]
        j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    if "child" in extras:
        j["nodes"][0]["children"] = [len(j["nodes"])]
        j["nodes"].append({"mesh": 0, "scale": [draw(floats), 1, 1]})
    j["scenes"][0]["nodes"] = [k for k in range(len(j["nodes"])) if not any(k in m.get("children", []) for m in j["nodes"])]
    j = draw(mutated_json(j))
    data = draw(mutated_bytes(data, 2)) if draw(st.booleans()) else data
    how = draw(st.sampled_from(["data", "bin", "glb"]))
    whole = draw(byte_edits) if draw(st.integers(0, 4)) == 0 else []  # corrupt the written file too

    def write(root: Path) -> Path:
        if texture is not None:
            (root / "tex.png").write_bytes(texture)
        p = write_gltf(root / ("m.glb" if how == "glb" else "m.gltf"), j, data, how)
        if whole:
            p.write_bytes(apply_edits(p.read_bytes(), whole))
        return p

    return write


OBJ_LINES = st.one_of(
    st.builds(lambda k, xs: "v " + " ".join(map(repr, xs[:k])), st.integers(1, 8), st.lists(floats, min_size=8, max_size=8)),
    st.builds(lambda xs: "vt " + " ".join(map(repr, xs)), st.lists(floats, min_size=1, max_size=3)),
    st.builds(lambda xs: "vn " + " ".join(map(repr, xs)), st.lists(floats, min_size=2, max_size=4)),
    st.builds(lambda refs: "f " + " ".join(refs),
              st.lists(st.one_of(st.integers(-6, 8).map(str),
                                 st.builds(lambda a, b: f"{a}/{b}", st.integers(-3, 6), st.integers(-3, 6)),
                                 st.builds(lambda a, c: f"{a}//{c}", st.integers(-3, 6), st.integers(-3, 6)),
                                 st.text(alphabet="0123456789/-x", max_size=6)), min_size=0, max_size=5)),
    st.sampled_from(["usemtl a", "usemtl b", "o thing", "g grp", "s 1", "mtllib m.mtl", "mtllib gone.mtl", "",
                     "# caf\xe9", "#\xff\xfe", "\\", "l 1 2", "p 1", "v\t1\t2\t3"]),
    st.text(max_size=12),
)
MTL_LINES = st.sampled_from(["newmtl a", "newmtl b", "Kd 1 0 0", "Kd 0.5", "Kd 2 0 0", "Kd nan 0 0", "d 0.5", "d -1",
                             "map_Kd t.png", "map_Kd bad.png", "map_Kd gone.png", "map_Kd /dev/null", "Ks 1 1 1",
                             "# \xe9", "Ns 10", "illum 2", ""])


@st.composite
def obj_lines(draw) -> list[str]:
    """OBJ statements: a valid file (vertices, optional vt/vn, faces) with a few lines replaced by
    random statements; or, one time in four, random statements only."""
    n = draw(st.integers(3, 8))
    lines = [f"v {draw(mild)!r} {draw(mild)!r} {draw(mild)!r}" for _ in range(n)]
    lines += [f"vt {draw(mild)!r} {draw(mild)!r}" for _ in range(n)] if (uv := draw(st.booleans())) else []
    lines += ["vn 0 0 1"] if (vn := draw(st.booleans())) else []
    if draw(st.booleans()):
        lines = ["mtllib m.mtl"] + lines + [f"usemtl {draw(st.sampled_from(['a', 'b', 'c']))}"]
    for _ in range(draw(st.integers(1, 4))):
        refs = []
        for _ in range(draw(st.integers(3, 5))):
            k = draw(st.integers(1, n))
            k = k - n - 1 if draw(st.integers(0, 3)) == 0 else k  # relative, after all vertices
            refs.append(f"{k}/{k}/1" if uv and vn else f"{k}/{k}" if uv else f"{k}//1" if vn else str(k))
        lines.append("f " + " ".join(refs))
    if draw(st.integers(0, 3)) == 0:
        lines = draw(st.lists(OBJ_LINES, max_size=14))
    for _ in range(draw(st.integers(0, 2)) if lines else 0):
        lines[draw(st.integers(0, len(lines) - 1))] = draw(OBJ_LINES)
    return lines


@st.composite
def obj_case(draw):
    """An OBJ from obj_lines, an MTL with a texture (a few lines replaced at random), UTF-8 or Latin-1."""
    lines = draw(obj_lines())
    mtl = ["newmtl a", "Kd 0.5 0.2 0.1", "newmtl b", "map_Kd t.png", "newmtl c", "d 0.5"]
    for _ in range(draw(st.integers(0, 2))):
        mtl[draw(st.integers(0, len(mtl) - 1))] = draw(MTL_LINES)
    enc = draw(st.sampled_from(["utf-8", "latin-1"]))

    def write(root: Path) -> Path:
        (root / "m.mtl").write_bytes("\n".join(mtl).encode("latin-1"))
        (root / "t.png").write_bytes(png_bytes())
        (root / "bad.png").write_bytes(b"not an image")
        p = root / "m.obj"
        p.write_bytes("\n".join(lines).encode(enc, errors="replace"))
        return p

    return write


PLY_TYPES = ["float", "double", "int", "uchar", "char", "short", "uint", "float32", "int32", "quad"]


_PACK = {"float": "f", "double": "d", "int": "i", "uint": "I", "uchar": "B", "char": "b", "short": "h", "float32": "f", "int32": "i"}


@st.composite
def ply_case(draw):
    """A PLY whose body matches its header (ASCII or binary) with a few bytes corrupted, or one with
    random counts, types and body."""
    valid = draw(st.integers(0, 3)) > 0
    fmt = draw(st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian"] + ([] if valid else ["weird"])))
    nv = draw(st.integers(3, 6)) if valid else draw(st.sampled_from([0, 1, 3, 4, 10**9, 2**40]) | st.integers(0, 6))
    nf = draw(st.integers(1, 3)) if valid else draw(st.sampled_from([0, 1, 2, 10**9]) | st.integers(0, 3))
    vprops = ["x", "y", "z"] + (["nx", "ny", "nz"] if draw(st.booleans()) else [])
    if not valid:
        vprops = draw(st.sampled_from([vprops, ["x", "y"], ["x", "y", "z", "red"]]))
    vtype = draw(st.sampled_from(["float", "double"] if valid else PLY_TYPES))
    itype = draw(st.sampled_from(["int", "uint"] if valid else ["int", "uint", "uchar", "float"]))
    head = f"ply\nformat {fmt} 1.0\ncomment {draw(st.sampled_from(['hi', 'caf' + chr(233)]))}\nelement vertex {nv}\n"
    head += "".join(f"property {vtype} {p}\n" for p in vprops)
    head += f"element face {nf}\nproperty list uchar {itype} vertex_indices\nend_header\n"
    verts = [[draw(mild) if valid else draw(floats) for _ in vprops] for _ in range(min(nv, 6))]
    faces = [draw(st.lists(st.integers(0, nv - 1) if valid else st.integers(-2, 6), min_size=3, max_size=3)) for _ in range(min(nf, 3))]
    if fmt == "ascii":
        rows = [" ".join(repr(x) for x in v) for v in verts] + [" ".join(map(str, [3] + f)) for f in faces]
        body = ("\n".join(rows) + "\n").encode()
    elif fmt == "weird" or vtype not in _PACK or itype not in _PACK:
        body = draw(st.binary(max_size=200))
    else:
        e = "<" if fmt == "binary_little_endian" else ">"
        try:
            body = b"".join(struct.pack(e + _PACK[vtype] * len(v), *v) for v in verts)
            body += b"".join(struct.pack(e + "B" + _PACK[itype] * 3, 3, *f) for f in faces)
        except (struct.error, OverflowError):
            body = draw(st.binary(max_size=200))
    data = draw(mutated_bytes(head.encode("latin-1") + body, 2 if draw(st.booleans()) else 0))

    def write(root: Path) -> Path:
        p = root / "m.ply"
        p.write_bytes(data)
        return p

    return write


@st.composite
def scene_json_case(draw):
    j, data = gltf_doc()
    obj = {
        "name": "fuzz", "mesh": draw(st.sampled_from(["m.gltf", "m.gltf", "sub/../m.gltf", "gone.glb", "m.fbx", "/dev/null.obj"])),
        "up": [0, 1, 0],
        "camera": {"position": [0, 0, 3], "target": [0, 0, 0], "up": [0, 1, 0], "vfov_deg": 45, "aspect": 1.5},
        "lights": [{"type": "point", "position": [0, 2, 2], "intensity": [1, 1, 1]},
                   {"type": "directional", "direction": [0, -1, 0], "intensity": [1, 1, 1]}],
        "gaze_targets": [{"name": "a", "position": [0, 0, 0]}],
        "notes": {"x": 1},
    }
    obj = draw(mutated_json(obj, 4))
    text = json.dumps(obj)
    if draw(st.integers(0, 6)) == 0:
        depth = draw(st.sampled_from([10, 1000, 50000]))
        text = '{"mesh": "m.gltf", "notes": ' + "[" * depth + "]" * depth + "}"
    elif draw(st.integers(0, 6)) == 0:
        text = text.replace("45", "9" * draw(st.sampled_from([10, 400, 5000])), 1)
    raw = draw(mutated_bytes(text.encode(), 1)) if draw(st.integers(0, 4)) == 0 else text.encode()
    as_dir = draw(st.booleans())

    def write(root: Path) -> Path:
        write_gltf(root / "m.gltf", j, data)
        (root / "sub").mkdir(exist_ok=True)
        (root / "scene.json").write_bytes(raw)
        return root if as_dir else root / "scene.json"

    return write


any_case = st.one_of(gltf_case(), obj_case(), ply_case(), scene_json_case())


# ---------------------------------------------------------------------------------------------
# the property


def _hashes(root: Path) -> dict[str, str]:
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(root.rglob("*")) if p.is_file() and not p.is_symlink()}


def check_scene(s: Scene) -> None:
    """Assert what the renderer relies on."""
    v, i = s.vertices, s.indices
    assert v.dtype == np.float32 and v.ndim == 2 and v.shape[1] == 3 and v.shape[0] >= 1
    assert i.dtype == np.int32 and i.ndim == 2 and i.shape[1] == 3 and i.shape[0] >= 1
    assert np.isfinite(v).all()
    assert 0 <= i.min() and i.max() < v.shape[0]
    lo, hi = s.bounds
    diag = np.float32(np.linalg.norm((hi.astype(np.float64) - lo)))
    assert np.isfinite(diag) and np.isfinite(np.float32(diag) * np.float32(diag) * np.float32(1e6))
    assert s.tri_material.shape == (i.shape[0],) and 0 <= s.tri_material.min() and s.tri_material.max() < len(s.materials)
    for m in s.materials:
        assert -1 <= m.texture < len(s.textures)
        assert len(m.base_color) == 4 and all(math.isfinite(c) for c in m.base_color)
    for t in s.textures:
        assert t.ndim == 3 and t.shape[2] == 4 and t.dtype == np.float32 and np.isfinite(t).all()
    if s.normals is not None:
        assert s.normals.shape == v.shape and np.isfinite(s.normals).all()
    if s.uvs is not None:
        assert s.uvs.shape == (v.shape[0], 2) and np.isfinite(s.uvs).all()
    assert s.lights
    for lt in s.lights:
        assert lt.kind in ("point", "directional")
        assert all(math.isfinite(x) and 0 <= x for x in lt.intensity)
        vec = lt.position if lt.kind == "point" else lt.direction
        assert len(vec) == 3 and all(math.isfinite(x) for x in vec)
        assert np.isfinite(np.float32(lt.intensity)).all() and np.isfinite(np.float32(vec)).all()
        if lt.kind == "directional":
            assert abs(np.linalg.norm(vec) - 1) < 1e-6
    c = s.camera
    assert c is not None and 0 < c.vfov_deg < 180
    for vec in (c.position, c.target, c.up):
        assert all(math.isfinite(x) for x in vec) and np.isfinite(np.float32(vec)).all()
    assert np.linalg.norm(np.subtract(c.target, c.position)) > 0 and np.linalg.norm(c.up) > 0
    json.dumps(s.summary(), allow_nan=False)
    assert all(Path(f).is_absolute() for f in s.input_files)


def check_load(path: Path, root: Path, seconds: float = CASE_SECONDS, messages: list | None = None) -> str:
    """Load `path` (a case written under `root`) and check the property; return 'ok' or 'error'
    (the FovrayError's message is appended to `messages` when given)."""
    before = _hashes(root)

    def on_alarm(signum, frame):
        raise LoadHung(f"load_scene({path}) took more than {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        try:
            s = load_scene(path)
            outcome = "ok"
        except FovrayError as e:
            msg = str(e)
            assert msg and "\n" not in msg and "\r" not in msg and "Traceback" not in msg, repr(msg)
            outcome = "error"
            if messages is not None:
                messages.append(msg)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    if outcome == "ok":
        check_scene(s)
        assert set(s.input_files) <= {str(Path(p).resolve()) for p in before} | {"/dev/null"}
    assert _hashes(root) == before, "an input file changed"
    return outcome
