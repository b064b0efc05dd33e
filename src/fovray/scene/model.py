"""The scene data model: materials, lights, the scene's camera, gaze targets, the Scene itself, and
the defaults derived from its bounds (a framing camera, headlights). Conventions: see the package doc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import FovrayError
from .values import MAX_COORD, MAX_UV, normalize_rows, t3


@dataclass
class TextureTransform:
    """KHR_texture_transform: uv' = T(offset) R(rotation) S(scale) uv (the extension's order)."""

    offset: tuple[float, float] = (0.0, 0.0)
    rotation: float = 0.0  # radians, counter-clockwise in UV space
    scale: tuple[float, float] = (1.0, 1.0)


@dataclass
class Material:
    """glTF 2.0 metallic-roughness, as the spec defines each factor (defaults: the spec's, except
    metallic, which is 0 for formats that have no such notion; the glTF loader sets the file's
    value or the spec's default 1). Textures are indices into Scene.textures, -1 for none."""

    name: str
    base_color: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)  # linear RGBA factor
    texture: int = -1  # base colour texture (sRGB decoded to linear on load)
    metallic: float = 0.0
    roughness: float = 1.0  # perceptual roughness; GGX alpha = roughness ** 2
    specular: float = 1.0  # KHR_materials_specular specularFactor: scales the dielectric Fresnel (0: Lambertian)
    metallic_roughness_texture: int = -1  # linear: G = roughness, B = metallic (glTF)
    normal_texture: int = -1  # tangent-space, linear
    normal_scale: float = 1.0
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)  # linear, emissiveFactor x emissive_strength
    emissive_texture: int = -1  # sRGB decoded to linear on load
    alpha_mode: str = "OPAQUE"  # "OPAQUE", "MASK" or "BLEND"
    alpha_cutoff: float = 0.5
    double_sided: bool = True  # False: back faces are culled, as glTF says
    wrap: tuple[int, int] = (10497, 10497)  # glTF sampler wrapS, wrapT (REPEAT, 33071 CLAMP, 33648 MIRROR)
    uv_transform: TextureTransform | None = None
    filter: tuple[int, int] = (9729, 9987)  # glTF sampler magFilter, minFilter (LINEAR, LINEAR_MIPMAP_LINEAR)

    @property
    def emits(self) -> bool:
        return self.emissive_texture >= 0 or any(c > 0.0 for c in self.emissive)


@dataclass
class Light:
    """Point and spot intensities are in W/sr, directional ones irradiance in W/m^2 (pbrt and
    Mitsuba 3's convention; glTF's cd and lux map to them one to one). Direct shading has no 1/pi
    in its Lambert term, so it shows a light pi times brighter than the path tracer (README)."""

    kind: str  # "point" (1/d^2 falloff), "spot" (a point light with a cone) or "directional"
    intensity: tuple[float, float, float]
    position: tuple[float, float, float] | None = None  # point and spot lights
    direction: tuple[float, float, float] | None = None  # directional and spot: the way the light travels
    inner_cone: float = 0.0  # spot: radians from the axis at full intensity
    outer_cone: float = math.pi / 4  # spot: radians from the axis where it reaches 0 (glTF's smoothstep)
    range: float | None = None  # glTF range: the light reaches no farther (None: unlimited)

    def to_json(self) -> dict:
        d = {"type": self.kind, "intensity": list(map(float, self.intensity))}
        if self.position is not None:
            d["position"] = list(map(float, self.position))
        if self.direction is not None:
            d["direction"] = list(map(float, self.direction))
        if self.kind == "spot":
            d["inner_cone"], d["outer_cone"] = float(self.inner_cone), float(self.outer_cone)
        if self.range is not None:
            d["range"] = float(self.range)
        return d


@dataclass
class Environment:
    """Light from infinitely far away: a uniform radiance, or an equirectangular map (rows top to
    bottom from +up to -up, columns from -Z round through +X; linear RGB) scaled by it."""

    radiance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    map: np.ndarray | None = None  # (h, w, 3) float32 linear radiance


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
    colors: np.ndarray | None = None  # (V, 4) float32 linear RGBA vertex colours (glTF COLOR_0), or None
    tangents: np.ndarray | None = None  # (V, 4) float32 glTF TANGENT (xyz, w = bitangent sign), or None
    uvs: np.ndarray | None = None  # (V, 2) float32, glTF convention (see the package doc)
    textures: list[np.ndarray] = field(default_factory=list)  # each (h, w, 4) float32 linear RGBA
    lights: list[Light] = field(default_factory=list)
    environment: Environment | None = None  # None: the background colour lights nothing
    camera: CameraSpec | None = None
    gaze_targets: list[GazeTarget] = field(default_factory=list)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    path: str | None = None  # file it came from; None for built-in scenes
    # every file the load read (resolved absolute paths): what outputs must never overwrite
    input_files: tuple[str, ...] = ()

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    @property
    def diagonal(self) -> float:
        """Length of the bounds' diagonal: the scene's scale, which built-in head paths follow."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    def gaze_target(self, name: str) -> GazeTarget:
        """The gaze target called `name`; FovrayError listing the known names otherwise."""
        for g in self.gaze_targets:
            if g.name == name:
                return g
        names = [g.name for g in self.gaze_targets]
        known = ", ".join(names[:12]) + (f" and {len(names) - 12} more" if len(names) > 12 else "") if names else "none"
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


DEFAULT_GREY = (0.8, 0.8, 0.8, 1.0)


def check_geometry(scene: Scene, where: str):
    """Geometry the renderer can use: triangles, finite float32 bounds, indices and ids in range."""
    if scene.triangle_count == 0:
        raise FovrayError(f"scene file {where} has 0 triangles: a scene needs at least 1 triangle")
    v = scene.vertices
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise FovrayError(
            f"scene file {where} has {int(bad.sum())} vertices with NaN/inf coordinates "
            f"(first: vertex {first} = {v[first].tolist()}): all coordinates must be finite"
        )
    far = (np.abs(v) > MAX_COORD).any(axis=1)
    if far.any():
        first = int(np.flatnonzero(far)[0])
        raise FovrayError(
            f"scene file {where} has vertex {first} = {v[first].tolist()}, which is not usable: "
            f"allowed coordinates within +-{MAX_COORD:g} m (the bounds' diagonal must stay finite in float32)"
        )
    n = v.shape[0]
    if scene.indices.min() < 0 or scene.indices.max() >= n:
        k = int(scene.indices.min()) if scene.indices.min() < 0 else int(scene.indices.max())
        raise FovrayError(f"scene file {where} has vertex index {k}, which is not usable: allowed 0..{n - 1}")
    nm = len(scene.materials)
    if scene.tri_material.shape != (scene.triangle_count,) or scene.tri_material.min() < 0 or scene.tri_material.max() >= nm:
        raise FovrayError(f"scene file {where} has a triangle material id outside 0..{nm - 1}")
    for m in scene.materials:
        c = m.base_color
        if not (len(c) == 4 and all(math.isfinite(x) and 0.0 <= x <= 1.0 for x in c)):
            raise FovrayError(f"scene file {where}: material {m.name!r} colour {list(c)} is not usable: allowed 4 numbers in 0..1")
        if not -1 <= m.texture < len(scene.textures):
            raise FovrayError(f"scene file {where}: material {m.name!r} has texture {m.texture}: allowed -1..{len(scene.textures) - 1}")
    if scene.uvs is not None:
        far = ~(np.abs(scene.uvs) <= MAX_UV).all(axis=1)  # NaN counts as far
        if far.any():
            first = int(np.flatnonzero(far)[0])
            raise FovrayError(
                f"scene file {where} has texture coordinate {first} = {scene.uvs[first].tolist()}, "
                f"which is not usable: allowed finite values within +-{MAX_UV:g}"
            )


FRAMING_IPD = 0.063  # metres: camera.DEFAULT_IPD (camera imports scene, so it is not imported here)
FLAT = 0.25  # bounds seen along the view with under this fraction of their broadest side's area: edge-on


def frame_bounds(lo, hi, up=(0.0, 1.0, 0.0), vfov_deg: float = 45.0, ipd: float = FRAMING_IPD) -> CameraSpec:
    """A camera on the +Z side of the bounds' centre (-Y for a Z-up scene) that sees the whole
    bounding sphere with both eyes: each eye sits ipd/2 off the axis, so the distance is at least
    (ipd/2 + r) / tan(vfov/2), which matters for a model smaller than the baseline (a 7 mm model
    is seen from 9 cm, not 1.3 cm, where each eye looked past it). A flat model is never seen
    edge-on: when the bounds show the view under FLAT of their broadest side, the camera looks at
    that side instead, from 45 degrees above when it faces up (a floor plate)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    c = (lo + hi) / 2.0
    r = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-3)
    upv = normalize_rows(np.asarray(up, np.float64)[None])[0]
    back = np.array([0.0, 0.0, 1.0])
    if abs(float(np.dot(back, upv))) > 0.9:  # Z-up scene: look from -Y instead
        back = np.array([0.0, -1.0, 0.0])
    ext = hi - lo
    area = np.array([ext[1] * ext[2], ext[0] * ext[2], ext[0] * ext[1]])  # the bounds seen along each axis
    facing = int(np.argmax(np.abs(back)))
    if area[facing] < FLAT * float(area.max()):  # nearly edge-on from `back`: turn to the broadest side
        thin = int(np.argmax(area))
        axis = np.eye(3)[thin]
        if abs(float(np.dot(axis, upv))) > 0.9:  # lying flat: look down on it from 45 degrees
            back = normalize_rows((back + np.sign(np.dot(axis, upv)) * axis)[None])[0]
        else:
            back = axis
    half = math.radians(vfov_deg) / 2.0
    dist = max(r / math.sin(half), (0.5 * ipd + r) / math.tan(half))
    return CameraSpec(t3(c + back * dist), t3(c), t3(upv), float(vfov_deg), None)


def headlights(lo, hi, up=(0.0, 1.0, 0.0), front=(0.0, 0.0, 1.0)) -> list[Light]:
    """Default lights: a point light above-front of the bounds' centre plus a directional key."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    c = (lo + hi) / 2.0
    r = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-3)
    upv = normalize_rows(np.asarray(up, np.float64)[None])[0]
    fr = np.asarray(front, np.float64)
    fr = fr - np.dot(fr, upv) * upv
    if np.linalg.norm(fr) < 1e-6:
        fr = np.array([0.0, 0.0, 1.0]) if abs(upv[2]) < 0.9 else np.array([0.0, -1.0, 0.0])
        fr = fr - np.dot(fr, upv) * upv
    fr = fr / np.linalg.norm(fr)
    right = np.cross(fr, upv)
    pos = c + upv * (1.2 * r) + fr * (1.6 * r)
    d2 = float(np.sum((pos - c) ** 2))
    point = Light("point", t3(np.full(3, 0.4 * d2)), position=t3(pos))  # ~0.4 at the centre
    dirn = normalize_rows((-upv - 0.8 * fr + 0.5 * right)[None])[0]
    return [point, Light("directional", (0.3, 0.3, 0.3), direction=t3(dirn))]


def add_missing_camera_and_lights(scene: Scene):
    lo, hi = scene.bounds
    if scene.camera is None:
        scene.camera = frame_bounds(lo, hi, scene.up)
    if not scene.lights:
        c = (np.asarray(lo, np.float64) + hi) / 2.0
        front = np.asarray(scene.camera.position) - c
        scene.lights = headlights(lo, hi, scene.up, front)
