"""A small glTF document builder for the conformance tests: accessors of any component type
(normalized or not), meshes, nodes, materials, textures and samplers, written as .gltf with a
data URI, a .gltf beside a named .bin, or a .glb (scene_files.write_gltf)."""

from __future__ import annotations

import numpy as np

from scene_files import png_bytes, write_gltf

CT = {np.dtype(np.int8): 5120, np.dtype(np.uint8): 5121, np.dtype(np.int16): 5122, np.dtype(np.uint16): 5123,
      np.dtype(np.uint32): 5125, np.dtype(np.float32): 5126}
TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


class Gltf:
    def __init__(self):
        self.j = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 0}], "bufferViews": [], "accessors": [],
                  "meshes": [], "nodes": [], "materials": [], "scenes": [{"nodes": []}], "scene": 0}
        self.data = b""

    def view(self, b: bytes) -> int:
        self.j["bufferViews"].append({"buffer": 0, "byteOffset": len(self.data), "byteLength": len(b)})
        self.data += b + b"\0" * (-len(b) % 4)
        self.j["buffers"][0]["byteLength"] = len(self.data)
        return len(self.j["bufferViews"]) - 1

    def acc(self, a, normalized: bool = False, minmax: bool = False) -> int:
        a = np.ascontiguousarray(a)
        a2 = a.reshape(a.shape[0], -1)
        d = {"bufferView": self.view(a2.tobytes()), "componentType": CT[a.dtype], "count": int(a2.shape[0]),
             "type": TYPES[a2.shape[1]]}
        if normalized:
            d["normalized"] = True
        if minmax or d["type"] == "VEC3" and a.dtype == np.float32:
            d["min"], d["max"] = a2.min(0).tolist(), a2.max(0).tolist()
        self.j["accessors"].append(d)
        return len(self.j["accessors"]) - 1

    def material(self, **m) -> int:
        m.setdefault("pbrMetallicRoughness", {"baseColorFactor": [0.8, 0.8, 0.8, 1.0]})
        self.j["materials"].append(m)
        return len(self.j["materials"]) - 1

    def texture(self, rgba: np.ndarray, sampler: dict | None = None) -> int:
        """A PNG texture from (h, w, 4) uint8, with its own sampler."""
        import io

        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(np.asarray(rgba, np.uint8), "RGBA").save(buf, format="PNG")
        self.j.setdefault("images", []).append({"bufferView": self.view(buf.getvalue()), "mimeType": "image/png"})
        self.j.setdefault("samplers", []).append(sampler or {})
        self.j.setdefault("textures", []).append({"source": len(self.j["images"]) - 1, "sampler": len(self.j["samplers"]) - 1})
        return len(self.j["textures"]) - 1

    def mesh(self, positions, indices=None, mode: int | None = None, material: int | None = None, **attrs) -> int:
        """A one-primitive mesh; attrs: NAME=accessor index or a float32 array."""
        at = {"POSITION": positions if isinstance(positions, int) else self.acc(np.asarray(positions, np.float32))}
        for k, v in attrs.items():
            at[k] = v if isinstance(v, int) else self.acc(np.asarray(v, np.float32))
        prim = {"attributes": at}
        if indices is not None:
            prim["indices"] = self.acc(np.asarray(indices, np.uint32).reshape(-1))
        if mode is not None:
            prim["mode"] = mode
        if material is not None:
            prim["material"] = material
        self.j["meshes"].append({"primitives": [prim]})
        return len(self.j["meshes"]) - 1

    def node(self, root: bool = True, **n) -> int:
        self.j["nodes"].append(n)
        k = len(self.j["nodes"]) - 1
        if root:
            self.j["scenes"][0]["nodes"].append(k)
        return k

    def write(self, path, how: str = "data"):
        return write_gltf(path, self.j, self.data, how)


def quad_xy(z: float = 0.0, half: float = 0.5, cx: float = 0.0, cy: float = 0.0, uv_max: float = 1.0):
    """A square in the plane z facing +Z (counter-clockwise seen from +Z): positions, indices, glTF
    UVs ((0, 0) at the top-left corner, v down), scaled by uv_max (a tiled quad)."""
    p = np.array([[cx - half, cy - half, z], [cx + half, cy - half, z], [cx + half, cy + half, z], [cx - half, cy + half, z]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32) * uv_max
    return p, np.array([0, 1, 2, 0, 2, 3], np.uint32), uv


def cube(c=(0.0, 0.0, 0.0), h: float = 0.5):
    """24 vertices (4 per face, so each face can carry its own colour), 12 triangles, outward."""
    faces = []
    for axis in range(3):
        for s in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = s
            u = np.abs(np.roll(n, 1))
            v = np.cross(n, u)
            faces.append([n + (-u - v), n + (u - v), n + (u + v), n + (-u + v)])
    p = np.asarray(faces, np.float64).reshape(-1, 3) * h + np.asarray(c)
    idx = np.concatenate([[4 * f, 4 * f + 1, 4 * f + 2, 4 * f, 4 * f + 2, 4 * f + 3] for f in range(6)])
    return p.astype(np.float32), idx.astype(np.uint32)


__all__ = ["Gltf", "cube", "png_bytes", "quad_xy"]
