"""glTF primitives -> world-space triangles: attributes (KHR_mesh_quantization, Draco), strips
and fans, COLOR_0 and TANGENT, morph targets at the default weights, skins and
EXT_mesh_gpu_instancing.

Skins are posed by the joints' node transforms as the file gives them (the rest pose, which is
what a viewer shows before any animation plays): v' = sum_k w_k (J_k IBM_k) v, and the skinned
mesh's own node transform is ignored, as the spec says. Animations are not played (one warning).

EXT_mesh_gpu_instancing is expanded into copies: the device BVH is one Warp mesh, whose queries
have no second (instance) level, and copies cost memory only (SimpleInstancing: 125 cubes, 1500
triangles)."""

from __future__ import annotations

import numpy as np

from ..errors import FovrayError
from .gltf_accessors import draco_primitive, read_accessor, triangles
from .soup import MeshBuilder, apply_transform
from .values import normalize_rows


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """(N, 4) xyzw unit quaternions -> (N, 3, 3) rotations."""
    q = q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-30)
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)


class PrimitiveReader:
    """Decodes primitives and places them in world space into a MeshBuilder."""

    def __init__(self, j: dict, buffers: list[bytes], where: str, warn_once):
        self.j, self.buffers, self.where, self.warn_once = j, buffers, where, warn_once

    def acc(self, ai: int, raw=None) -> np.ndarray:
        return read_accessor(self.j, self.buffers, ai, self.where, raw)

    def local(self, mi: int, pi: int, weights) -> dict | None:
        """The primitive's attributes in mesh space ({'pos', 'idx', 'nrm', 'uv', 'col', 'tan',
        'joints', 'weights'}), morphed by `weights`; None for points and lines."""
        prim = self.j["meshes"][mi]["primitives"][pi]
        what = f"{self.where}: meshes[{mi}].primitives[{pi}]"
        mode = prim.get("mode", 4)
        if mode not in (4, 5, 6):
            self.warn_once("lines", f"{self.where} has point or line primitives (modes 0-3), which have no surface: not drawn")
            return None
        attrs = prim["attributes"]
        draco = prim.get("extensions", {}).get("KHR_draco_mesh_compression") if isinstance(prim.get("extensions"), dict) else None
        raw, faces = {}, None
        if isinstance(draco, dict):
            faces, raw = draco_primitive(self.j, self.buffers, draco, what)
        out = {}
        for key, name in (("pos", "POSITION"), ("nrm", "NORMAL"), ("uv", "TEXCOORD_0"), ("col", "COLOR_0"),
                          ("tan", "TANGENT"), ("joints", "JOINTS_0"), ("weights", "WEIGHTS_0")):
            if name in attrs:
                out[key] = self.acc(attrs[name], raw.get(name) if draco else None)
            elif draco and name in raw:
                out[key] = raw[name]
        n = out["pos"].shape[0]
        for key, a in out.items():
            if a.shape[0] != n:
                raise FovrayError(f"{what}: {key} has {a.shape[0]} elements, POSITION {n}: they must match")
        if faces is not None:
            idx = faces
            if mode != 4:
                raise FovrayError(f"{what}: a Draco primitive of mode {mode} is not usable: allowed triangles (mode 4)")
        else:
            flat = self.acc(prim["indices"])[:, 0] if "indices" in prim else np.arange(n)
            idx = triangles(mode, flat)
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            bad = int(idx.max()) if idx.max() >= n else int(idx.min())
            raise FovrayError(f"{what}: vertex index {bad} is not usable: allowed 0..{n - 1} ({n} vertices)")
        out["idx"] = idx
        targets = prim.get("targets", [])
        w = list(weights) if weights is not None else []
        if targets and any(w[:len(targets)]):
            for t, wt in zip(targets, w):
                if wt:
                    for key, name in (("pos", "POSITION"), ("nrm", "NORMAL")):
                        if name in t and key in out:
                            out[key] = out[key] + float(wt) * self.acc(t[name])
        if "col" in out:
            c = out["col"]
            out["col"] = np.concatenate([c, np.ones((n, 1))], 1) if c.shape[1] == 3 else c
        if "uv" in out and out["uv"].dtype.kind != "f":
            out["uv"] = out["uv"].astype(np.float64)
        return out

    def place(self, b: MeshBuilder, a: dict, M: np.ndarray, mat: int, skin_mats: np.ndarray | None = None) -> None:
        """Adds the primitive at world matrix M, or skinned by per-joint matrices (J IBM)."""
        pos, idx, nrm, tan = a["pos"].astype(np.float64), a["idx"], a.get("nrm"), a.get("tan")
        if skin_mats is not None and "joints" in a and "weights" in a:
            jw = a["weights"].astype(np.float64)
            ji = a["joints"].astype(np.int64)
            if ji.size and (ji.min() < 0 or ji.max() >= skin_mats.shape[0]):
                raise FovrayError(f"{self.where}: JOINTS_0 value {int(ji.max())} is not usable: allowed 0..{skin_mats.shape[0] - 1}")
            s = jw.sum(axis=1, keepdims=True)
            jw = np.where(s > 0, jw / np.where(s > 0, s, 1), np.array([1.0, 0, 0, 0]))
            V = np.einsum("vk,vkij->vij", jw, skin_mats[ji])  # per-vertex blend of J IBM
            with np.errstate(invalid="ignore", over="ignore"):
                pos = np.einsum("vij,vj->vi", V[:, :3, :3], pos) + V[:, :3, 3]
                if nrm is not None:
                    nrm = normalize_rows(np.einsum("vij,vj->vi", V[:, :3, :3], nrm.astype(np.float64)))
                if tan is not None:
                    tan = np.concatenate([np.einsum("vij,vj->vi", V[:, :3, :3], tan[:, :3]), tan[:, 3:]], 1)
            M = np.eye(4)
        p, i, n = apply_transform(M, pos, idx, nrm)
        if tan is not None and not np.array_equal(M, np.eye(4)):
            A = M[:3, :3]
            tan = np.concatenate([tan[:, :3] @ A.T, tan[:, 3:] * np.sign(np.linalg.det(A) or 1.0)], 1)
        uv = a.get("uv")
        b.add(p, i, n, None if uv is None else uv.astype(np.float32), mat,
              None if "col" not in a else a["col"].astype(np.float32),
              None if tan is None else np.concatenate([normalize_rows(tan[:, :3]), tan[:, 3:]], 1).astype(np.float32))

    def instances(self, node: dict, M: np.ndarray) -> list[np.ndarray]:
        """World matrices of a node's EXT_mesh_gpu_instancing instances, or [M]."""
        ext = node.get("extensions", {}).get("EXT_mesh_gpu_instancing") if isinstance(node.get("extensions"), dict) else None
        if not isinstance(ext, dict):
            return [M]
        at = ext.get("attributes", {})
        parts = {k: self.acc(at[k]) for k in ("TRANSLATION", "ROTATION", "SCALE") if k in at}
        counts = {v.shape[0] for v in parts.values()}
        if len(counts) != 1:
            raise FovrayError(f"{self.where}: EXT_mesh_gpu_instancing attributes of counts {sorted(counts)} are not usable: allowed one count")
        n = counts.pop()
        T = parts.get("TRANSLATION", np.zeros((n, 3)))
        R = _quat_matrix(parts["ROTATION"]) if "ROTATION" in parts else np.tile(np.eye(3), (n, 1, 1))
        S = parts.get("SCALE", np.ones((n, 3)))
        out = []
        for k in range(n):
            L = np.eye(4)
            L[:3, :3] = R[k] * S[k][None, :]
            L[:3, 3] = T[k]
            out.append(M @ L)
        return out

    def skin(self, si: int, world: dict) -> np.ndarray:
        """(joints, 4, 4): each joint's world matrix times its inverse bind matrix."""
        sk = self.j["skins"][si]
        joints = sk.get("joints", [])
        if not joints or not all(isinstance(x, int) and x in world for x in joints):
            raise FovrayError(f"{self.where}: skins[{si}].joints {joints} is not usable: allowed node indices of the scene")
        if "inverseBindMatrices" in sk:
            ibm = self.acc(sk["inverseBindMatrices"])
            if ibm.shape != (len(joints), 16):
                raise FovrayError(f"{self.where}: skins[{si}].inverseBindMatrices is not usable: allowed {len(joints)} MAT4")
            ibm = ibm.reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major in the file
        else:
            ibm = np.tile(np.eye(4), (len(joints), 1, 1))
        return np.stack([world[jn] @ ibm[k] for k, jn in enumerate(joints)])
