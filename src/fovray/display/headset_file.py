"""Headset files: the JSON schema's parser and checks, and the presets in fovray/data/headsets.json.
The model they build is headset.py's; it checks its own values, this module the file's shape.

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
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from .headset import (SCHEMA, EyeView, Fov, Headset, Pose, bad_value, check_angles, check_keys, check_number,
                      check_size)
from .hidden_area import outline_hidden_area

MAX_FILE_BYTES = 16 * 1024 * 1024


def _vector(where, key, v, n, lo, hi, what=""):
    if not isinstance(v, list) or len(v) != n:
        raise bad_value(where, key, v, f"a list of {n} finite numbers")
    return tuple(check_number(where, f"{key}[{i}]", x, lo, hi, what) for i, x in enumerate(v))


def _eye(where, side, d) -> EyeView:
    p = f"eyes.{side}"
    check_keys(where, p, d, ("angles", "width", "height", "pose"), ("hidden_area", "lens_centre", "k1", "k2"))
    fov = check_angles(where, f"{p}.angles", d["angles"])
    size = [check_size(where, f"{p}.{k}", d[k]) for k in ("width", "height")]
    check_keys(where, f"{p}.pose", d["pose"], ("position", "orientation"))
    pos = _vector(where, f"{p}.pose.position", d["pose"]["position"], 3, -1.0, 1.0, "metres")
    q = np.array(_vector(where, f"{p}.pose.orientation", d["pose"]["orientation"], 4, -1.0, 1.0))
    if abs(float(np.linalg.norm(q)) - 1.0) > 1e-3:
        raise bad_value(where, f"{p}.pose.orientation", d["pose"]["orientation"], "a unit quaternion [x, y, z, w] (norm 1 +- 0.001)")
    lens = d.get("lens_centre")
    lens = None if lens is None else _vector(where, f"{p}.lens_centre", lens, 2, 0.0, 1.0, "(normalised, y down)")
    k1, k2 = (check_number(where, f"{p}.{k}", d.get(k, 0.0), -10.0, 10.0) for k in ("k1", "k2"))
    tris = _hidden(where, f"{p}.hidden_area", d.get("hidden_area"), fov)
    n = float(np.linalg.norm(q))
    quat = tuple(q.tolist()) if abs(n - 1.0) <= 1e-12 else tuple((q / n).tolist())  # stable on re-load
    return EyeView(side, fov, size[0], size[1], Pose(pos, quat), tris, lens, k1, k2)


def _hidden(where, key, h, fov: Fov) -> np.ndarray:
    if h is None:
        return np.zeros((0, 3, 2))
    if isinstance(h, dict) and "approximate" in h:
        check_keys(where, key, h, ("approximate", "fraction"), ("extents", "source"))
        if h["approximate"] != "outline":
            raise bad_value(where, f"{key}.approximate", h["approximate"], "'outline'")
        frac = check_number(where, f"{key}.fraction", h["fraction"], 0.0, 0.9)
        ext = check_angles(where, f"{key}.extents", h["extents"]) if "extents" in h else None
        return outline_hidden_area(fov, frac, ext, where=where)
    check_keys(where, key, h, ("convention", "triangles"), ("source",))
    conv, t = h["convention"], h["triangles"]
    if conv not in ("target_y_down", "target_y_up", "tangent"):
        raise bad_value(where, f"{key}.convention", conv, "'target_y_down', 'target_y_up' or 'tangent'")
    def is_tri(x):  # three [p, q] pairs of plain numbers (no strings or booleans numpy would coerce)
        return isinstance(x, list) and len(x) == 3 and all(
            isinstance(v, list) and len(v) == 2 and all(
                isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in v) for v in x)
    if not isinstance(t, list) or not all(is_tri(x) for x in t):
        raise bad_value(where, f"{key}.triangles", t, "a list of triangles [[[p, q], [p, q], [p, q]], ...] of finite numbers")
    arr = np.array(t, dtype=np.float64).reshape(-1, 3, 2)
    if conv == "target_y_up":
        arr[..., 1] = 1.0 - arr[..., 1]
    elif conv == "tangent":
        tl, tr, tu, td = fov.tangents()
        arr = np.stack([(arr[..., 0] - tl) / (tr - tl), (tu - arr[..., 1]) / (tu - td)], axis=-1)
    tol = 1e-3
    if arr.size and (arr.min() < -tol or arr.max() > 1 + tol):
        bad = float(arr.min() if arr.min() < -tol else arr.max())
        raise bad_value(where, f"{key}.triangles", bad, "vertices inside the target: 0..1 (normalised) after conversion")
    return arr


def headset_from_json(d: dict, where: str = "headset") -> Headset:
    """Build and validate a Headset from the schema's dict (`where` names it in errors)."""
    check_keys(where, "", d, ("schema", "name", "refresh_hz", "nominal_hz", "ipd", "eyes"), ("title", "sources", "notes"))
    if d["schema"] != SCHEMA:
        raise bad_value(where, "schema", d["schema"], repr(SCHEMA))
    if not isinstance(d["name"], str) or not 0 < len(d["name"]) <= 100:
        raise bad_value(where, "name", d["name"], "a string of 1..100 characters")
    name, hz = d["name"], d["refresh_hz"]
    if not isinstance(hz, list) or not hz:
        raise bad_value(where, "refresh_hz", hz, "a non-empty list of rates in Hz")
    rates = tuple(check_number(where, f"refresh_hz[{i}]", v, 1.0, 1000.0, "Hz") for i, v in enumerate(hz))
    nominal = check_number(where, "nominal_hz", d["nominal_hz"], 1.0, 1000.0, "Hz")
    if nominal not in rates:
        raise bad_value(where, "nominal_hz", d["nominal_hz"], f"one of refresh_hz {list(rates)}")
    ipd = check_number(where, "ipd", d["ipd"], 0.0, 0.5, "metres")
    check_keys(where, "eyes", d["eyes"], ("left", "right"))
    eyes = (_eye(where, "left", d["eyes"]["left"]), _eye(where, "right", d["eyes"]["right"]))
    dist = float(np.linalg.norm(np.subtract(eyes[1].pose.position, eyes[0].pose.position)))
    if abs(dist - ipd) > 1e-3:
        raise bad_value(where, "ipd", d["ipd"], f"the eyes' distance {dist:.4f} m +- 0.001 (eyes.*.pose.position)")
    title, sources, notes = d.get("title", ""), d.get("sources", {}), d.get("notes", [])
    for key, v, ok, allowed in (("title", title, isinstance(title, str), "a string"),
                                ("sources", sources, isinstance(sources, dict) and all(
                                    isinstance(x, str) for x in sources.values()), "an object of strings"),
                                ("notes", notes, isinstance(notes, list) and all(
                                    isinstance(x, str) for x in notes), "a list of strings")):
        if not ok:
            raise bad_value(where, key, v, allowed)
    return Headset(name, eyes, rates, nominal, ipd, title, dict(sources), tuple(notes))


def symmetric_headset(vfov_deg: float, width: int, height: int, ipd: float = 0.063,
                      refresh_hz: float = 90.0, name: str = "custom") -> Headset:
    """Two identical centred frusta with square pixels: the `--vfov/--width/--height` display."""
    where = f"{name} display"
    half = math.radians(check_number(where, "vfov_deg", vfov_deg, 1.0, 170.0, "degrees")) / 2.0
    w, h, ipd = check_size(where, "width", width), check_size(where, "height", height), check_number(where, "ipd", ipd, 0.0, 0.5)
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


