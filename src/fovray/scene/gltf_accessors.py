"""glTF accessors decoded in numpy: strides, normalized (quantized) integers, sparse values, and
Draco-compressed primitives (DracoPy); triangle strips and fans turned into triangle lists.

Read only after gltf_checks.check_gltf: bufferView ranges and element sizes are known good there,
so what is checked here is what only decoding reveals (sparse ranges, Draco payloads)."""

from __future__ import annotations

import numpy as np

from ..errors import FovrayError
from .gltf_checks import TYPE_WIDTH
from .values import one_line

DTYPE = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
NORM = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0, 5125: 4294967295.0}


def _view(j: dict, buffers: list[bytes], vi: int, off: int, count: int, width: int, ct: int, stride=None):
    v = j["bufferViews"][vi]
    dt = np.dtype(DTYPE[ct]).newbyteorder("<")
    elem = dt.itemsize * width
    stride = stride or v.get("byteStride", elem)
    start = v.get("byteOffset", 0) + off
    raw = buffers[v["buffer"]]
    if count == 0:
        return np.zeros((0, width), dt)
    if start + stride * (count - 1) + elem > len(raw):
        raise FovrayError(f"bufferViews[{vi}] read of {count} elements runs past the end of buffer {v['buffer']}")
    return np.array(np.ndarray((count, width), dt, buffer=raw, offset=start, strides=(stride, dt.itemsize)))


def normalize(a: np.ndarray, ct: int) -> np.ndarray:
    """glTF normalized integers -> floats (signed: max(c / (2^(b-1) - 1), -1))."""
    return np.maximum(a.astype(np.float64) / NORM[ct], -1.0)


def read_accessor(j: dict, buffers: list[bytes], ai: int, where: str, raw: np.ndarray | None = None) -> np.ndarray:
    """Accessor ai as (count, width): float64 for floats and normalized integers, else int64.
    `raw`: already-decoded values (a Draco attribute) to use instead of the bufferView."""
    a = j["accessors"][ai]
    ct, width, count = a["componentType"], TYPE_WIDTH[a["type"]], a["count"]
    what = f"{where}: accessors[{ai}]"
    if raw is not None:
        out = np.asarray(raw).reshape(-1, width)
    elif "bufferView" in a:
        out = _view(j, buffers, a["bufferView"], a.get("byteOffset", 0), count, width, ct)
    else:
        out = np.zeros((count, width), DTYPE[ct])
    out = out.astype(np.float64 if ct == 5126 else np.int64)
    sp = a.get("sparse")
    if isinstance(sp, dict):
        try:
            n = int(sp["count"])
            ii, vv = sp["indices"], sp["values"]
            idx = _view(j, buffers, ii["bufferView"], ii.get("byteOffset", 0), n, 1, ii["componentType"])[:, 0]
            val = _view(j, buffers, vv["bufferView"], vv.get("byteOffset", 0), n, width, ct)
        except FovrayError as e:
            raise FovrayError(f"{what}.sparse is not usable: {e}") from None
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise FovrayError(f"{what}.sparse is not usable: {one_line(e)}") from None
        if n and (idx.min() < 0 or idx.max() >= count):
            raise FovrayError(f"{what}.sparse index {int(idx.max())} is not usable: allowed 0..{count - 1}")
        out[idx.astype(np.int64)] = val
    if a.get("normalized") and ct != 5126:
        return normalize(out, ct)
    return out


def triangles(mode: int, idx: np.ndarray) -> np.ndarray:
    """(T, 3) triangle list from mode 4 (list), 5 (strip) or 6 (fan), counter-clockwise as the spec's
    strip rule says (every odd triangle's first two vertices swapped); degenerate ones dropped."""
    idx = np.asarray(idx, np.int64).reshape(-1)
    if mode == 4:
        tri = idx[: idx.size // 3 * 3].reshape(-1, 3)
    elif mode == 5:
        k = np.arange(max(idx.size - 2, 0))
        odd = (k % 2).astype(bool)
        a, b, c = idx[k], idx[k + 1], idx[k + 2]
        tri = np.stack([np.where(odd, b, a), np.where(odd, a, b), c], axis=1)
    else:  # fan
        k = np.arange(1, max(idx.size - 1, 1))
        tri = np.stack([np.full(k.size, idx[0] if idx.size else 0), idx[k], idx[k + 1]], axis=1) if idx.size >= 3 else np.zeros((0, 3), np.int64)
    if mode != 4 and tri.size:
        keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
        tri = tri[keep]
    return tri.reshape(-1, 3)


def draco_primitive(j: dict, buffers: list[bytes], ext: dict, where: str) -> tuple[np.ndarray, dict]:
    """(faces (T, 3), {attribute name: decoded values}) of a KHR_draco_mesh_compression primitive."""
    import DracoPy

    try:
        v = j["bufferViews"][ext["bufferView"]]
        off = v.get("byteOffset", 0)
        mesh = DracoPy.decode(bytes(buffers[v["buffer"]][off : off + v["byteLength"]]))
        faces = np.asarray(mesh.faces, np.int64).reshape(-1, 3)
        attrs = {}
        for name, uid in ext.get("attributes", {}).items():
            att = mesh.get_attribute_by_unique_id(int(uid))
            if att is None:
                raise ValueError(f"no Draco attribute with id {uid} for {name}")
            attrs[name] = np.asarray(att["data"])
    except FovrayError:
        raise
    except Exception as e:  # DracoPy raises its own types for corrupt payloads
        raise FovrayError(f"{where}: its KHR_draco_mesh_compression data cannot be decoded: {one_line(e)}") from None
    return faces, attrs
