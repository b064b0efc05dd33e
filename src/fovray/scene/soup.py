"""One world-space triangle soup from many primitives, and the geometry and image helpers that
every loader shares (unwelding, face normals, node transforms, texture decoding)."""

from __future__ import annotations

import numpy as np

from ..color import srgb_to_linear
from ..errors import FovrayError
from .model import Scene
from .values import normalize_rows

MAX_TEXTURE_PIXELS = 8192 * 8192  # decoded to float32 RGBA: 16 bytes a texel


class MeshBuilder:
    """Accumulates world-space primitives into one triangle soup."""

    def __init__(self, where: str = "scene"):
        self.where = where  # names the file in messages
        self.parts = []  # (positions, indices, normals|None, uvs|None, material id, colours|None, tangents|None)

    def add(self, pos, idx, nrm, uv, mat, col=None, tan=None):
        if idx.shape[0] == 0:
            return
        n = pos.shape[0]
        bad = idx[(idx < 0) | (idx >= n)]  # checked per part: offsets would hide it
        if bad.size:
            raise FovrayError(f"{self.where}: vertex index {int(bad[0])} is not usable: allowed 0..{n - 1} ({n} vertices)")
        self.parts.append((pos, idx, nrm, uv, mat, col, tan))

    def build(self, name, materials, textures) -> Scene:
        if not self.parts:
            return Scene(name, np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros(0, np.int32), materials)
        any_nrm = any(pt[2] is not None for pt in self.parts)
        all_nrm = all(pt[2] is not None for pt in self.parts)
        any_uv = any(pt[3] is not None for pt in self.parts)
        any_col = any(pt[5] is not None for pt in self.parts)
        any_tan = any(pt[6] is not None for pt in self.parts)
        verts, inds, nrms, uvs, mats, cols, tans = [], [], [], [], [], [], []
        off = 0
        for pos, idx, nrm, uv, mat, col, tan in self.parts:
            if any_nrm and not all_nrm and nrm is None:
                # Mixed file: some primitives smooth, this one faceted. Unweld it so each triangle
                # carries its own face normal as vertex normals (exactly what face shading gives).
                flat = idx.reshape(-1)
                pos, idx, uv = unweld(pos, idx, uv)
                col = col[flat] if col is not None else None
                tan = tan[flat] if tan is not None else None
                nrm = np.repeat(face_normals(pos, idx), 3, axis=0)
            verts.append(pos)
            inds.append(idx + off)
            if any_nrm:
                nrms.append(nrm)
            if any_uv:
                uvs.append(uv if uv is not None else np.zeros((pos.shape[0], 2), np.float32))
            if any_col:  # white where a primitive has no COLOR_0: the base colour alone
                cols.append(col if col is not None else np.ones((pos.shape[0], 4), np.float32))
            if any_tan:  # 0: "no tangent" for that primitive's vertices
                tans.append(tan if tan is not None else np.zeros((pos.shape[0], 4), np.float32))
            mats.append(np.full(idx.shape[0], mat, np.int32))
            off += pos.shape[0]
        if off > np.iinfo(np.int32).max:
            raise FovrayError(f"{self.where} has {off} vertices, which is not usable: allowed at most {np.iinfo(np.int32).max}")
        with np.errstate(over="ignore", invalid="ignore"):  # out-of-range values are reported by check_geometry
            vertices = np.ascontiguousarray(np.concatenate(verts), dtype=np.float32)
        return Scene(
            name=name,
            vertices=vertices,
            indices=np.ascontiguousarray(np.concatenate(inds), dtype=np.int32),
            tri_material=np.concatenate(mats).astype(np.int32),
            materials=materials,
            normals=normalize_rows(np.concatenate(nrms)).astype(np.float32) if any_nrm else None,
            uvs=np.ascontiguousarray(np.concatenate(uvs), dtype=np.float32) if any_uv else None,
            textures=textures,
            colors=np.ascontiguousarray(np.concatenate(cols), dtype=np.float32) if any_col else None,
            tangents=np.ascontiguousarray(np.concatenate(tans), dtype=np.float32) if any_tan else None,
        )


def unweld(pos, idx, uv):
    flat = idx.reshape(-1)
    return pos[flat], np.arange(flat.size, dtype=np.int64).reshape(-1, 3), (uv[flat] if uv is not None else None)


def face_normals(pos, idx) -> np.ndarray:
    p = pos.astype(np.float64)
    with np.errstate(over="ignore", invalid="ignore"):  # huge or NaN input is reported by check_geometry
        n = np.cross(p[idx[:, 1]] - p[idx[:, 0]], p[idx[:, 2]] - p[idx[:, 0]])
    return normalize_rows(n)


def apply_transform(M: np.ndarray, pos, idx, nrm):
    """World-space positions/normals; flips the winding when M mirrors (det < 0)."""
    if np.array_equal(M, np.eye(4)):
        return pos.astype(np.float64), idx, (None if nrm is None else normalize_rows(nrm))
    A = M[:3, :3]
    with np.errstate(invalid="ignore", over="ignore"):  # NaN/inf input is reported by check_geometry
        pos = pos.astype(np.float64) @ A.T + M[:3, 3]
    if nrm is not None:
        try:
            N = np.linalg.inv(A).T  # normals transform with the inverse transpose
        except np.linalg.LinAlgError:
            N = np.linalg.pinv(A).T
        with np.errstate(invalid="ignore", over="ignore"):
            nrm = normalize_rows(nrm.astype(np.float64) @ N.T)
    if np.linalg.det(A) < 0:
        idx = idx[:, [0, 2, 1]]
    return pos, idx, nrm


# sRGB -> linear lookup for 8-bit channels (glTF baseColorTexture is sRGB-encoded).
SRGB_TO_LINEAR = srgb_to_linear(np.arange(256, dtype=np.uint8)).astype(np.float32)


def decode_image(img, decode_srgb: bool) -> np.ndarray:
    """PIL image -> (h, w, 4) float32 RGBA; RGB sRGB-decoded to linear, alpha kept linear.

    The size is checked before the pixels are decoded (PIL opens lazily)."""
    from PIL import Image

    w, h = img.size
    if w * h > MAX_TEXTURE_PIXELS or w < 1 or h < 1:
        raise FovrayError(f"image of {w}x{h} texels is not usable: allowed 1 .. {MAX_TEXTURE_PIXELS} texels")
    img.load()
    if img.mode in ("I;16", "I;16B", "I;16L", "I"):  # 16-bit grey: reduce to 8 bit
        a = np.asarray(img, dtype=np.float64)
        img = Image.fromarray(np.clip(a / 257.0, 0, 255).astype(np.uint8), "L")
    rgba = np.asarray(img.convert("RGBA"), dtype=np.uint8)
    out = np.empty(rgba.shape, np.float32)
    if decode_srgb:
        out[..., :3] = SRGB_TO_LINEAR[rgba[..., :3]]
    else:
        out[..., :3] = rgba[..., :3] / np.float32(255.0)
    out[..., 3] = rgba[..., 3] / np.float32(255.0)
    return out
