"""Headsets as runtimes report them: per-eye asymmetric frusta, eye-to-head poses, hidden area.

A `Headset` holds two `EyeView`s (left, right), each what an OpenXR runtime gives per view: an
`XrFovf` (radians), the recommended render-target size, the eye's `XrPosef` in head coordinates
(metres, x right, y up, z back; unit quaternion (x, y, z, w) rotating eye-frame vectors into the
head frame) and the hidden area: triangles of target pixels the lens never shows (docs/headsets.md).

Target pixels (DESIGN.md "Stereo"): continuous (x, y) in [0, W] x [0, H], y down, centres at +0.5;
(x, y) looks along the eye-frame direction (tan_x, tan_y, -1), tan_x = tan L + (x / W)(tan R - tan L),
tan_y = tan U - (y / H)(tan U - tan D). As pinhole intrinsics: fx = W / (tan R - tan L), cx = -tan L fx,
fy = H / (tan U - tan D), cy = tan U fy. The optical axis lands on (cx, cy): the default gaze unless a
lens centre is given.

JSON schema ("fovray.headset/1"; one headset per file; docs/headsets.md has an example):
    {"schema": "fovray.headset/1", "name": str, "title": str (optional),
     "refresh_hz": [Hz, ...] (1..1000), "nominal_hz": one of them (the frame budget's rate),
     "ipd": metres (0..0.5; must match the eyes' distance to 1 mm),
     "eyes": {"left": EYE, "right": EYE}, "sources": {key: text} (optional), "notes": [text] (optional)}
    EYE = {"angles": {"angleLeft", "angleRight", "angleUp", "angleDown": radians},
           "width", "height": pixels (8..16384),
           "pose": {"position": [x, y, z] (metres, each -1..1), "orientation": [x, y, z, w] (unit)},
           "hidden_area": HIDDEN, "lens_centre": null or [u, v] (0..1, y down), "k1", "k2": (-10..10)}
    HIDDEN = {"convention": C, "triangles": [[[p, q], [p, q], [p, q]], ...], "source": text (optional)},
      C "target_y_down" (0..1, y down: fovray's own, OpenVR's GetHiddenAreaMesh UV), "target_y_up", or
      "tangent" (OpenXR XR_KHR_visibility_mask: (tan_x, tan_y) on the z = -1 plane, y up); or, where
      only the mesh's area is published, {"approximate": "outline", "fraction": f (0..0.9),
      "extents": ANGLES (optional), "source": text} (`outline_hidden_area`).
Unknown keys, non-finite numbers and values out of range are refused with one line naming the file,
the key and the allowed range (FovrayError).
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from .hidden_area import hidden_area_mask, hidden_fraction, mesh_area, outline_hidden_area, triangle_mask  # noqa: F401

SCHEMA = "fovray.headset/1"
MIN_SIZE, MAX_SIZE = 8, 16384
MAX_FILE_BYTES = 16 * 1024 * 1024
HALF_PI = math.pi / 2 - 1e-6  # pinhole.Intrinsics.from_fov's margin: tan stays finite


# --------------------------------------------------------------------------------------- model

@dataclass(frozen=True)
class Fov:
    """An XrFovf: the angles of the frustum's four edges from the view axis, radians (left, down < 0)."""

    angle_left: float
    angle_right: float
    angle_up: float
    angle_down: float

    def tangents(self) -> tuple[float, float, float, float]:
        """(tan left, tan right, tan up, tan down)."""
        return (math.tan(self.angle_left), math.tan(self.angle_right),
                math.tan(self.angle_up), math.tan(self.angle_down))

    def mirrored(self) -> "Fov":
        """The other eye's frustum of a left/right-symmetric headset."""
        return Fov(-self.angle_right, -self.angle_left, self.angle_up, self.angle_down)


@dataclass(frozen=True)
class Pose:
    """Eye-to-head pose: position (metres; x right, y up, z back) and unit quaternion (x, y, z, w)."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    def rotation(self) -> np.ndarray:
        """3x3 matrix taking eye-frame vectors to head-frame vectors."""
        x, y, z, w = self.orientation
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@dataclass(frozen=True, eq=False)
class EyeView:
    """One eye's view as a runtime reports it (see the module docstring for every convention)."""

    name: str
    angles: Fov
    width: int
    height: int
    pose: Pose = field(default_factory=Pose)
    hidden_area: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 2)))  # (N, 3, 2), 0..1, y down
    lens_centre: tuple[float, float] | None = None  # normalised, y down; None = the optical axis
    k1: float = 0.0
    k2: float = 0.0

    def __post_init__(self):  # the Python API is held to the file's rules
        a = self.angles
        _angles(f"eye view {self.name}", "angles", {"angleLeft": a.angle_left, "angleRight": a.angle_right,
                                                   "angleUp": a.angle_up, "angleDown": a.angle_down})
        for key in ("width", "height"):
            _size(f"eye view {self.name}", key, getattr(self, key))
        try:
            t = np.asarray(self.hidden_area, dtype=np.float64)
        except (TypeError, ValueError):
            t = np.full((1, 1), np.nan)
        if t.size == 0:
            t = t.reshape(0, 3, 2)
        if t.ndim != 3 or t.shape[1:] != (3, 2) or not np.all(np.isfinite(t)):
            raise _bad(f"eye view {self.name}", "hidden_area", f"shape {t.shape}", "a finite (N, 3, 2) array")
        _check_hidden_work(f"eye view {self.name}", t)
        object.__setattr__(self, "hidden_area", t)

    def intrinsics_params(self) -> dict:
        """Pinhole intrinsics in pixels: {width, height, fx, fy, cx, cy} (module docstring)."""
        tl, tr, tu, td = self.angles.tangents()
        fx, fy = self.width / (tr - tl), self.height / (tu - td)
        return {"width": self.width, "height": self.height, "fx": fx, "fy": fy, "cx": -tl * fx, "cy": tu * fy}

    def intrinsics(self):
        """`fovray.pinhole.Intrinsics` of this view (equal to `intrinsics_params()`)."""
        from .pinhole import Intrinsics  # lazy: pinhole imports Warp; loading a headset needs none

        a = self.angles
        return Intrinsics.from_fov(a.angle_left, a.angle_right, a.angle_up, a.angle_down, self.width, self.height)

    def optical_axis_px(self) -> tuple[float, float]:
        p = self.intrinsics_params()
        return p["cx"], p["cy"]

    def lens_centre_px(self) -> tuple[float, float]:
        """The lens centre in target pixels: the given one, else the optical axis."""
        if self.lens_centre is None:
            return self.optical_axis_px()
        return self.lens_centre[0] * self.width, self.lens_centre[1] * self.height

    default_gaze_px = lens_centre_px  # an eye looking straight through its lens

    def tangents_at(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(tan_x, tan_y) of continuous target coordinates, in the eye's frame (y up)."""
        tl, tr, tu, td = self.angles.tangents()
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        return tl + x / self.width * (tr - tl), tu - y / self.height * (tu - td)

    def directions(self, x, y) -> np.ndarray:
        """Unit eye-frame directions (..., 3) through target coordinates (`@ pose.rotation().T`: head)."""
        tx, ty = self.tangents_at(x, y)
        d = np.stack(np.broadcast_arrays(tx, ty, -np.ones_like(tx)), axis=-1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def with_size(self, width: int, height: int) -> "EyeView":
        """The same view on a target of another size (the hidden area is normalised: it follows)."""
        return replace(self, width=_size("eye view", "width", width), height=_size("eye view", "height", height))

    def project(self, directions) -> tuple[np.ndarray, np.ndarray]:
        """Eye-frame directions (..., 3) -> target coordinates (x, y); NaN behind the eye."""
        d = np.asarray(directions, dtype=np.float64)
        z = np.where(-d[..., 2] > 1e-12, -d[..., 2], np.nan)
        tx, ty = d[..., 0] / z, d[..., 1] / z
        tl, tr, tu, td = self.angles.tangents()
        return (tx - tl) / (tr - tl) * self.width, (tu - ty) / (tu - td) * self.height

    def axes_in_head(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, up, right) of this eye in head coordinates (cant included)."""
        r = self.pose.rotation()
        return -r[:, 2], r[:, 1], r[:, 0]

    def world_frame(self, head_position, head_forward, head_up, head_right):
        """(position, forward, up, right) in the world for a head frame (e.g. `HeadPose.frame()`'s)."""
        basis = np.stack([np.asarray(head_right, float), np.asarray(head_up, float),
                          -np.asarray(head_forward, float)], axis=1)
        f, u, r = (basis @ v for v in self.axes_in_head())
        return np.asarray(head_position, float) + basis @ np.asarray(self.pose.position), f, u, r


@dataclass(frozen=True, eq=False)
class Headset:
    name: str
    eyes: tuple[EyeView, EyeView]  # (left, right)
    refresh_hz: tuple[float, ...]
    nominal_hz: float
    ipd: float
    title: str = ""
    sources: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    left = property(lambda self: self.eyes[0])
    right = property(lambda self: self.eyes[1])
    budget_ms = property(lambda self: 1000.0 / self.nominal_hz, doc="The frame budget at the nominal refresh rate.")

    def with_ipd(self, ipd: float) -> "Headset":
        """A copy with the eyes moved symmetrically about their midpoint to the given IPD (metres)."""
        ipd = _number("headset", "ipd", ipd, 0.0, 0.5, "metres")
        pl, pr = (np.asarray(e.pose.position) for e in self.eyes)
        mid, span = 0.5 * (pl + pr), pr - pl
        n = float(np.linalg.norm(span))
        axis = span / n if n > 0 else np.array([1.0, 0.0, 0.0])
        eyes = tuple(replace(e, pose=replace(e.pose, position=tuple((mid + s * 0.5 * ipd * axis).tolist())))
                     for e, s in zip(self.eyes, (-1.0, 1.0)))
        return replace(self, eyes=eyes, ipd=ipd)

    def to_json(self) -> dict:
        """The schema's dict (json.dumps-able); `headset_from_json(h.to_json())` gives h back."""
        def eye(e: EyeView) -> dict:
            a = e.angles
            return {"angles": {"angleLeft": a.angle_left, "angleRight": a.angle_right,
                               "angleUp": a.angle_up, "angleDown": a.angle_down},
                    "width": e.width, "height": e.height,
                    "pose": {"position": list(e.pose.position), "orientation": list(e.pose.orientation)},
                    "hidden_area": {"convention": "target_y_down", "triangles": e.hidden_area.tolist()},
                    "lens_centre": None if e.lens_centre is None else list(e.lens_centre),
                    "k1": e.k1, "k2": e.k2}
        return {"schema": SCHEMA, "name": self.name, "title": self.title,
                "refresh_hz": list(self.refresh_hz), "nominal_hz": self.nominal_hz, "ipd": self.ipd,
                "eyes": {"left": eye(self.left), "right": eye(self.right)},
                "sources": dict(self.sources), "notes": list(self.notes)}


# ----------------------------------------------------------------------------- loading, checks

# A runtime's hidden area is a border of thin triangles (the presets: 33 to 520 triangles whose
# bounding boxes add up to under 0.7 of the target). Each triangle is rasterised over its bounding
# box, so these bound the work a hostile file can ask for, far above any real mesh.
MAX_HIDDEN_TRIANGLES = 8192
MAX_HIDDEN_BOX_COVER = 4.0  # the triangles' bounding boxes, summed, over the target's area


def _check_hidden_work(where, t: np.ndarray) -> None:
    if len(t) > MAX_HIDDEN_TRIANGLES:
        raise _bad(where, "hidden_area", f"{len(t)} triangles", f"at most {MAX_HIDDEN_TRIANGLES} triangles per eye")
    cover = float(np.sum(np.ptp(t[..., 0], axis=1) * np.ptp(t[..., 1], axis=1))) if len(t) else 0.0
    if cover > MAX_HIDDEN_BOX_COVER:
        raise _bad(where, "hidden_area", f"triangles whose bounding boxes cover the target {cover:.1f} times",
                   f"at most {MAX_HIDDEN_BOX_COVER:g} times over (a hidden area is a border of thin triangles)")


def _bad(where, key, value, allowed) -> FovrayError:
    shown = repr(value) if isinstance(value, (int, float, str, type(None))) else json.dumps(value)
    shown = shown if len(shown) <= 60 else shown[:57] + "..."
    return FovrayError(f"{where}: {key} {shown} is not usable: allowed {allowed}")


def _number(where, key, v, lo, hi, what="", open_range=False) -> float:
    ok = isinstance(v, (int, float)) and not isinstance(v, bool)
    ok = ok and ((lo < v < hi) if open_range else (lo <= v <= hi))  # NaN fails; huge ints compare exactly
    if not ok:
        rng = f"({lo:g}, {hi:g})" if open_range else f"{lo:g}..{hi:g}"
        raise _bad(where, key, v, f"a finite number in {rng}{' ' + what if what else ''}")
    return float(v)


def _keys(where, prefix, d, required, optional=()):
    if not isinstance(d, dict):
        raise _bad(where, prefix or "headset", d, "a JSON object")
    for k in d:
        if k not in required and k not in optional:
            raise _bad(where, f"{prefix}.{k}" if prefix else k, "present",
                       f"only the keys {', '.join(tuple(required) + tuple(optional))}")
    for k in required:
        if k not in d:
            raise _bad(where, f"{prefix}.{k}" if prefix else k, "(missing)", "a value: the key is required")


def _size(where, key, v) -> int:
    if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or not MIN_SIZE <= v <= MAX_SIZE:
        raise _bad(where, key, v, f"an integer {MIN_SIZE}..{MAX_SIZE} (pixels)")
    return int(v)


def _vector(where, key, v, n, lo, hi, what=""):
    if not isinstance(v, list) or len(v) != n:
        raise _bad(where, key, v, f"a list of {n} finite numbers")
    return tuple(_number(where, f"{key}[{i}]", x, lo, hi, what) for i, x in enumerate(v))


_ANGLES = ("angleLeft", "angleRight", "angleUp", "angleDown")


def _angles(where, key, a) -> Fov:
    _keys(where, key, a, _ANGLES)
    ang = {k: _number(where, f"{key}.{k}", a[k], -HALF_PI, HALF_PI, "radians", open_range=True) for k in _ANGLES}
    if not ang["angleLeft"] < ang["angleRight"]:
        raise _bad(where, f"{key}.angleRight", ang["angleRight"], f"more than angleLeft ({ang['angleLeft']:g})")
    if not ang["angleDown"] < ang["angleUp"]:
        raise _bad(where, f"{key}.angleUp", ang["angleUp"], f"more than angleDown ({ang['angleDown']:g})")
    return Fov(*(ang[k] for k in _ANGLES))


def _eye(where, side, d) -> EyeView:
    p = f"eyes.{side}"
    _keys(where, p, d, ("angles", "width", "height", "pose"), ("hidden_area", "lens_centre", "k1", "k2"))
    fov = _angles(where, f"{p}.angles", d["angles"])
    size = [_size(where, f"{p}.{k}", d[k]) for k in ("width", "height")]
    _keys(where, f"{p}.pose", d["pose"], ("position", "orientation"))
    pos = _vector(where, f"{p}.pose.position", d["pose"]["position"], 3, -1.0, 1.0, "metres")
    q = np.array(_vector(where, f"{p}.pose.orientation", d["pose"]["orientation"], 4, -1.0, 1.0))
    if abs(float(np.linalg.norm(q)) - 1.0) > 1e-3:
        raise _bad(where, f"{p}.pose.orientation", d["pose"]["orientation"], "a unit quaternion [x, y, z, w] (norm 1 +- 0.001)")
    lens = d.get("lens_centre")
    lens = None if lens is None else _vector(where, f"{p}.lens_centre", lens, 2, 0.0, 1.0, "(normalised, y down)")
    k1, k2 = (_number(where, f"{p}.{k}", d.get(k, 0.0), -10.0, 10.0) for k in ("k1", "k2"))
    tris = _hidden(where, f"{p}.hidden_area", d.get("hidden_area"), fov)
    n = float(np.linalg.norm(q))
    quat = tuple(q.tolist()) if abs(n - 1.0) <= 1e-12 else tuple((q / n).tolist())  # stable on re-load
    return EyeView(side, fov, size[0], size[1], Pose(pos, quat), tris, lens, k1, k2)


def _hidden(where, key, h, fov: Fov) -> np.ndarray:
    if h is None:
        return np.zeros((0, 3, 2))
    if isinstance(h, dict) and "approximate" in h:
        _keys(where, key, h, ("approximate", "fraction"), ("extents", "source"))
        if h["approximate"] != "outline":
            raise _bad(where, f"{key}.approximate", h["approximate"], "'outline'")
        frac = _number(where, f"{key}.fraction", h["fraction"], 0.0, 0.9)
        ext = _angles(where, f"{key}.extents", h["extents"]) if "extents" in h else None
        return outline_hidden_area(fov, frac, ext, where=where)
    _keys(where, key, h, ("convention", "triangles"), ("source",))
    conv, t = h["convention"], h["triangles"]
    if conv not in ("target_y_down", "target_y_up", "tangent"):
        raise _bad(where, f"{key}.convention", conv, "'target_y_down', 'target_y_up' or 'tangent'")
    def is_tri(x):  # three [p, q] pairs of plain numbers (no strings or booleans numpy would coerce)
        return isinstance(x, list) and len(x) == 3 and all(
            isinstance(v, list) and len(v) == 2 and all(
                isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in v) for v in x)
    if not isinstance(t, list) or not all(is_tri(x) for x in t):
        raise _bad(where, f"{key}.triangles", t, "a list of triangles [[[p, q], [p, q], [p, q]], ...] of finite numbers")
    arr = np.array(t, dtype=np.float64).reshape(-1, 3, 2)
    if conv == "target_y_up":
        arr[..., 1] = 1.0 - arr[..., 1]
    elif conv == "tangent":
        tl, tr, tu, td = fov.tangents()
        arr = np.stack([(arr[..., 0] - tl) / (tr - tl), (tu - arr[..., 1]) / (tu - td)], axis=-1)
    tol = 1e-3
    if arr.size and (arr.min() < -tol or arr.max() > 1 + tol):
        bad = float(arr.min() if arr.min() < -tol else arr.max())
        raise _bad(where, f"{key}.triangles", bad, "vertices inside the target: 0..1 (normalised) after conversion")
    return arr


def headset_from_json(d: dict, where: str = "headset") -> Headset:
    """Build and validate a Headset from the schema's dict (`where` names it in errors)."""
    _keys(where, "", d, ("schema", "name", "refresh_hz", "nominal_hz", "ipd", "eyes"), ("title", "sources", "notes"))
    if d["schema"] != SCHEMA:
        raise _bad(where, "schema", d["schema"], repr(SCHEMA))
    if not isinstance(d["name"], str) or not 0 < len(d["name"]) <= 100:
        raise _bad(where, "name", d["name"], "a string of 1..100 characters")
    name, hz = d["name"], d["refresh_hz"]
    if not isinstance(hz, list) or not hz:
        raise _bad(where, "refresh_hz", hz, "a non-empty list of rates in Hz")
    rates = tuple(_number(where, f"refresh_hz[{i}]", v, 1.0, 1000.0, "Hz") for i, v in enumerate(hz))
    nominal = _number(where, "nominal_hz", d["nominal_hz"], 1.0, 1000.0, "Hz")
    if nominal not in rates:
        raise _bad(where, "nominal_hz", d["nominal_hz"], f"one of refresh_hz {list(rates)}")
    ipd = _number(where, "ipd", d["ipd"], 0.0, 0.5, "metres")
    _keys(where, "eyes", d["eyes"], ("left", "right"))
    eyes = (_eye(where, "left", d["eyes"]["left"]), _eye(where, "right", d["eyes"]["right"]))
    dist = float(np.linalg.norm(np.subtract(eyes[1].pose.position, eyes[0].pose.position)))
    if abs(dist - ipd) > 1e-3:
        raise _bad(where, "ipd", d["ipd"], f"the eyes' distance {dist:.4f} m +- 0.001 (eyes.*.pose.position)")
    title, sources, notes = d.get("title", ""), d.get("sources", {}), d.get("notes", [])
    for key, v, ok, allowed in (("title", title, isinstance(title, str), "a string"),
                                ("sources", sources, isinstance(sources, dict) and all(
                                    isinstance(x, str) for x in sources.values()), "an object of strings"),
                                ("notes", notes, isinstance(notes, list) and all(
                                    isinstance(x, str) for x in notes), "a list of strings")):
        if not ok:
            raise _bad(where, key, v, allowed)
    return Headset(name, eyes, rates, nominal, ipd, title, dict(sources), tuple(notes))


def symmetric_headset(vfov_deg: float, width: int, height: int, ipd: float = 0.063,
                      refresh_hz: float = 90.0, name: str = "custom") -> Headset:
    """Two identical centred frusta with square pixels: the `--vfov/--width/--height` display."""
    where = f"{name} display"
    half = math.radians(_number(where, "vfov_deg", vfov_deg, 1.0, 170.0, "degrees")) / 2.0
    w, h, ipd = _size(where, "width", width), _size(where, "height", height), _number(where, "ipd", ipd, 0.0, 0.5)
    side = math.atan(math.tan(half) * w / h)
    eye = {"angles": {"angleLeft": -side, "angleRight": side, "angleUp": half, "angleDown": -half},
           "width": w, "height": h}
    return headset_from_json({"schema": SCHEMA, "name": name, "refresh_hz": [refresh_hz], "nominal_hz": refresh_hz,
                              "ipd": ipd, "eyes": {k: {**eye, "pose": {"position": [sign * ipd / 2, 0.0, 0.0],
                                                                      "orientation": [0.0, 0.0, 0.0, 1.0]}}
                                                   for k, sign in (("left", -1), ("right", 1))}}, where=where)


def _presets_doc() -> dict:
    text = resources.files("fovray").joinpath("data/headsets.json").read_text(encoding="utf-8")
    return json.loads(text)["headsets"]


def preset_names() -> list[str]:
    return list(_presets_doc())


def _reject_constant(c):
    raise ValueError(f"non-finite number {c}")


def load_headset(path_or_name) -> Headset:
    """A preset by name (`preset_names()`) or a user JSON file in the schema (module docstring)."""
    if isinstance(path_or_name, str) and os.sep not in path_or_name and not path_or_name.endswith(".json"):
        presets = _presets_doc()
        if path_or_name not in presets:
            raise FovrayError(f"headset {path_or_name!r} is not usable: allowed a preset "
                              f"({', '.join(presets)}) or a .json file")
        return headset_from_json(presets[path_or_name], where=f"preset {path_or_name}")
    if not isinstance(path_or_name, (str, os.PathLike)):
        raise FovrayError(f"headset {path_or_name!r} is not usable: allowed a preset name or a path to a .json file")
    path = Path(path_or_name)

    def bad(allowed):
        return FovrayError(f"headset file {str(path)!r} is not usable: allowed {allowed}")
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):  # a FIFO or device could block or never end
            raise bad("a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise bad(f"at most {MAX_FILE_BYTES} bytes (it has {st.st_size})")
        d = json.loads(path.read_bytes().decode("utf-8"), parse_constant=_reject_constant)
    except FovrayError:
        raise
    except OSError as e:
        raise bad(f"an existing readable file ({e.strerror})") from None
    except UnicodeDecodeError:
        raise bad("UTF-8 JSON") from None
    except json.JSONDecodeError as e:
        raise bad(f"JSON (line {e.lineno} column {e.colno}: {e.msg})") from None
    except ValueError as e:
        raise bad(f"finite numbers only ({e})") from None
    return headset_from_json(d, where=str(path))


# -------------------------------------------------------------------------- angles per pixel

def pixels_per_degree(eye: EyeView) -> tuple[float, float]:
    """(horizontal, vertical) pixels per degree on the optical axis (a pinhole's most: d tan = d theta there)."""
    p = eye.intrinsics_params()
    return p["fx"] * math.pi / 180.0, p["fy"] * math.pi / 180.0


def pixel_angle_deg(eye: EyeView, x=None, y=None) -> np.ndarray:
    """Angular size (degrees) of a pixel at (x, y), default every centre ((H, W)): sqrt of its solid
    angle, da db / (1 + a^2 + b^2)^(3/2) steradians for tangent size da x db at (a, b)."""
    if x is None or y is None:
        x, y = np.meshgrid(np.arange(eye.width) + 0.5, np.arange(eye.height) + 0.5)
    p = eye.intrinsics_params()
    a, b = eye.tangents_at(x, y)
    omega = 1.0 / (p["fx"] * p["fy"]) / (1.0 + a * a + b * b) ** 1.5
    return np.degrees(np.sqrt(omega))


def eccentricity_deg(eye: EyeView, gaze_px, x=None, y=None) -> np.ndarray:
    """Angle (degrees) between the ray through (x, y) and the ray through the gaze point."""
    if x is None or y is None:
        x, y = np.meshgrid(np.arange(eye.width) + 0.5, np.arange(eye.height) + 0.5)
    g = eye.directions(gaze_px[0], gaze_px[1])
    d = eye.directions(x, y)
    return np.degrees(np.arccos(np.clip(d @ g, -1.0, 1.0)))
