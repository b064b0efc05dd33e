"""glTF materials -> Material: metallic-roughness factors and textures, normal and emissive maps
(KHR_materials_emissive_strength), alpha modes, double-sidedness, the base colour's sampler
(wrap modes, filters) and KHR_texture_transform. Images are decoded here with PIL, once per
(image, colour space)."""

from __future__ import annotations

import io
import math
import warnings
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from .gltf_checks import uri_bytes
from .files import MAX_IMAGE_BYTES, SceneFiles
from .model import Material, TextureTransform
from .soup import decode_image
from .values import one_line, scene_warning

KTX2_MAGIC = b"\xabKTX 20\xbb\r\n\x1a\n"
WRAPS = (10497, 33071, 33648)  # REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT
FILTERS = (9728, 9729, 9984, 9985, 9986, 9987)  # NEAREST, LINEAR, then the four mipmap minifications
DEFAULT_FILTER = (9729, 9987)  # magFilter, minFilter when the sampler says nothing: trilinear


def texture_transform_of(info: dict) -> dict | None:
    """A textureInfo's KHR_texture_transform object, or None."""
    ext = info.get("extensions")
    tt = ext.get("KHR_texture_transform") if isinstance(ext, dict) else None
    return tt if isinstance(tt, dict) else None


def tex_coord(info: dict):
    """The TEXCOORD set a textureInfo samples: KHR_texture_transform's texCoord overrides its own."""
    tt = texture_transform_of(info)
    return (tt or {}).get("texCoord", info.get("texCoord", 0))


class MaterialReader:
    """Decodes the materials of one glTF file into Scene.textures (shared, deduplicated)."""

    def __init__(self, p: Path, j: dict, buffers: list[bytes], files: SceneFiles, decode_srgb: bool):
        self.p, self.j, self.buffers, self.files, self.decode_srgb = p, j, buffers, files, decode_srgb
        self.textures: list[np.ndarray] = []
        self._of_image: dict[tuple[int, bool], int] = {}
        self._warned: set[str] = set()

    def warn_once(self, key: str, msg: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            scene_warning(msg)

    def material(self, k: int) -> Material:
        m = self.j["materials"][k]
        pbr = m.get("pbrMetallicRoughness", {})
        ext = m.get("extensions", {}) if isinstance(m.get("extensions"), dict) else {}
        out = Material(m.get("name", f"material_{k}"),
                       # from the JSON: exact factors, not 8-bit
                       tuple(float(x) for x in pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0])),
                       metallic=float(pbr.get("metallicFactor", 1.0)),  # glTF's default is 1
                       roughness=float(pbr.get("roughnessFactor", 1.0)))
        strength = float(ext.get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0))
        out.emissive = tuple(float(x) * strength for x in m.get("emissiveFactor", [0.0, 0.0, 0.0]))
        mode = m.get("alphaMode", "OPAQUE")
        out.alpha_mode = mode if mode in ("OPAQUE", "MASK", "BLEND") else "OPAQUE"
        if mode != out.alpha_mode:
            self.warn_once(f"alpha{mode}", f"glTF file {self.p}: material {k} alphaMode {mode!r} is unknown: drawn OPAQUE (allowed OPAQUE, MASK, BLEND)")
        out.alpha_cutoff = float(m.get("alphaCutoff", 0.5))
        out.double_sided = bool(m.get("doubleSided", False))
        what = f"material {k}"
        if "baseColorTexture" in pbr:
            info = pbr["baseColorTexture"]
            out.texture = self.texture(info, True, f"the baseColorTexture image of {what}", required=True)
            out.wrap, out.filter = self.sampler(info["index"])
            out.uv_transform = self.transform(info, f"{what} baseColorTexture")
        for key, attr, srgb in (("metallicRoughnessTexture", "metallic_roughness_texture", False),):
            if key in pbr:
                setattr(out, attr, self.other_map(out, pbr[key], srgb, what, key))
        if "normalTexture" in m:
            out.normal_texture = self.other_map(out, m["normalTexture"], False, what, "normalTexture")
            out.normal_scale = float(m["normalTexture"].get("scale", 1.0))
        if "emissiveTexture" in m:
            out.emissive_texture = self.other_map(out, m["emissiveTexture"], True, what, "emissiveTexture")
            if out.emissive_texture >= 0 and any(out.emissive):
                self.warn_once("emissiveTexture", f"glTF file {self.p} has emissive textures: direct shading draws each as its "
                                                  f"mean colour (the path tracer samples them)")
        for name in ext:
            if name not in ("KHR_materials_emissive_strength", "KHR_texture_transform"):
                self.warn_once(name, f"glTF file {self.p} uses {name}, which fovray does not honour: materials are drawn without it")
        return out

    def sampler(self, ti: int) -> tuple[tuple[int, int], tuple[int, int]]:
        """((wrapS, wrapT), (magFilter, minFilter)) of texture ti."""
        t = self.j["textures"][ti]
        s = self.j.get("samplers", [])[t["sampler"]] if isinstance(t.get("sampler"), int) and 0 <= t["sampler"] < len(self.j.get("samplers", [])) else {}
        wrap = tuple(s.get(k, 10497) if s.get(k, 10497) in WRAPS else 10497 for k in ("wrapS", "wrapT"))
        mag = s.get("magFilter", DEFAULT_FILTER[0])
        mn = s.get("minFilter", DEFAULT_FILTER[1])
        filt = (mag if mag in (9728, 9729) else DEFAULT_FILTER[0], mn if mn in FILTERS else DEFAULT_FILTER[1])
        return wrap, filt

    def other_map(self, out: Material, info: dict, srgb: bool, what: str, key: str) -> int:
        """A map besides the base colour: the renderer samples every map of a material at one uv and
        with one sampler (the base colour's TEXCOORD_0, transform and sampler, else the first map's),
        so a map asking for another set or transform is drawn without, with one warning, rather than
        at the wrong texels; one with another wrap mode is drawn with the material's, with one warning."""
        tc = tex_coord(info)
        own = self.transform(info, f"{what} {key}") if tc == 0 else None
        if tc == 0 and out.texture < 0 and out.uv_transform is None and not self._uv_taken(out):
            out.uv_transform = own  # no base colour map: the first map sets the material's uv and sampler
            out.wrap, out.filter = self.sampler(info["index"])
        elif tc != 0 or own != out.uv_transform:
            why = f"TEXCOORD_{tc}" if tc != 0 else "a KHR_texture_transform unlike the material's other maps"
            self.warn_once(f"{what} {key}", f"glTF file {self.p}: {what} {key} takes {why}, which fovray does not honour (one uv per "
                                 "material: TEXCOORD_0 and the baseColorTexture's transform): drawn without it")
            return -1
        elif (wrap := self.sampler(info["index"])[0]) != out.wrap:
            self.warn_once(f"{what} {key} wrap", f"glTF file {self.p}: {what} {key} has wrap modes {wrap}, unlike "
                                                 f"the material's {out.wrap}: drawn with the material's (one sampler each)")
        return self.texture(info, srgb, f"the {key} image of {what}")

    @staticmethod
    def _uv_taken(out: Material) -> bool:
        return max(out.metallic_roughness_texture, out.normal_texture, out.emissive_texture) >= 0

    def transform(self, info: dict, what: str) -> TextureTransform | None:
        tt = texture_transform_of(info)
        if tt is None:
            return None
        if (tc := tex_coord(info)) != 0:
            raise FovrayError(f"glTF file {self.p}: {what} KHR_texture_transform takes TEXCOORD_{tc}: only TEXCOORD_0 is supported")
        off, rot, sc = tt.get("offset", [0.0, 0.0]), tt.get("rotation", 0.0), tt.get("scale", [1.0, 1.0])
        vals = [*off, rot, *sc]
        if len(off) != 2 or len(sc) != 2 or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in vals):
            raise FovrayError(f"glTF file {self.p}: {what} KHR_texture_transform {tt} is not usable: allowed finite offset[2], rotation, scale[2]")
        return TextureTransform((float(off[0]), float(off[1])), float(rot), (float(sc[0]), float(sc[1])))

    def texture(self, info: dict, srgb: bool, what: str, required: bool = False) -> int:
        """Index into self.textures, or -1 (with one warning) for a map direct shading never reads
        that cannot be decoded; `required` maps fail the file instead."""
        try:
            return self._texture(info["index"], srgb and self.decode_srgb)
        except FovrayError as e:
            if required:
                raise FovrayError(f"cannot decode {what} in {self.p}: {e}") from None
            self.warn_once(what, f"glTF file {self.p}: cannot decode {what}: {e}; drawn without it")
            return -1

    def _texture(self, ti: int, srgb: bool) -> int:
        t = self.j["textures"][ti]
        ext = t.get("extensions", {}) if isinstance(t.get("extensions"), dict) else {}
        src = t.get("source")
        if src is None and isinstance(ext.get("EXT_texture_webp"), dict):
            src = ext["EXT_texture_webp"].get("source")  # PIL decodes WebP
        if src is None:
            if "KHR_texture_basisu" in ext:
                raise FovrayError("it is a KTX2/BasisU image (KHR_texture_basisu), which fovray cannot decode: allowed PNG, JPEG or WebP")
            raise FovrayError(f"textures[{ti}] has no source image: allowed a PNG, JPEG or WebP source")
        key = (src, srgb)
        if key not in self._of_image:
            self.textures.append(self._decode(src, srgb))
            self._of_image[key] = len(self.textures) - 1
        return self._of_image[key]

    def _decode(self, ii: int, srgb: bool) -> np.ndarray:
        from PIL import Image

        im = self.j["images"][ii]
        if "bufferView" in im:
            v = self.j["bufferViews"][im["bufferView"]]
            off = v.get("byteOffset", 0)
            data = self.buffers[v["buffer"]][off : off + v["byteLength"]]
        elif "uri" in im:
            data = uri_bytes(self.p, im["uri"], f"glTF file {self.p}: images[{ii}]", self.files, MAX_IMAGE_BYTES)
        else:
            raise FovrayError(f"images[{ii}] has neither a uri nor a bufferView")
        if data[:12] == KTX2_MAGIC or im.get("mimeType") == "image/ktx2":
            raise FovrayError(f"images[{ii}] is a KTX2/BasisU image, which fovray cannot decode: allowed PNG, JPEG or WebP")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # huge images are refused on decode
                img = Image.open(io.BytesIO(bytes(data)))
                return decode_image(img, srgb)
        except FovrayError:
            raise
        except Exception as e:
            raise FovrayError(f"images[{ii}] is not an image file PIL can open ({one_line(e)})") from None
