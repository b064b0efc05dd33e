"""Frame: the outputs of one render, read on demand (nothing leaves the device unless asked)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import warp as wp

from ..display.camera import Eye
from ..errors import FovrayError
from ..outputs import check_output_files, json_bytes, npy_bytes, png_bytes, write_atomic

AOV_NAMES = ("depth", "normal", "albedo", "position", "material", "color")

# What each AOV holds (README "AOVs"; the sidecar carries it): space, units, range and miss value.
# Display layout: (H, 2W, C), left eye left; buffer layout `lp`: (h, 2w, C), texel (u, v) at
# column u, row v of each eye's half.
AOV_DOCS = {
    "color": {"channels": 3, "dtype": "float32", "space": "linear sRGB primaries (not gamma-encoded)",
              "units": "relative radiance, 1 = display white",
              "range": ">= 0, unclipped: what the panel shows before sRGB encoding (the PNG is it clipped and "
                       "encoded; with TAA or spp > 1 the accumulated colour); lp buffer: the shaded buffer",
              "miss": "the background colour (mixed with its neighbours by the periphery blur); black outside "
                      "the lens's field and in the hidden area",
              "exr": ["R", "G", "B"]},
    "depth": {"channels": 1, "dtype": "float32", "space": "distance along the eye's ray from the eye position",
              "units": "scene units (metres for the shared scenes)", "range": "> 0",
              "miss": "inf", "exr": ["Z"]},
    "normal": {"channels": 3, "dtype": "float32", "space": "world, unit length: the shading normal, turned to face the ray",
               "units": "none", "range": "[-1, 1] per component", "miss": "0, 0, 0",
               "exr": ["normal.X", "normal.Y", "normal.Z"]},
    "albedo": {"channels": 3, "dtype": "float32", "space": "linear sRGB primaries (textures decoded)",
               "units": "reflectance", "range": "[0, 1]", "miss": "0, 0, 0",
               "exr": ["albedo.R", "albedo.G", "albedo.B"]},
    "position": {"channels": 3, "dtype": "float32", "space": "world coordinates of the hit",
                 "units": "scene units", "range": "the scene's bounds", "miss": "NaN",
                 "exr": ["position.X", "position.Y", "position.Z"]},
    "material": {"channels": 1, "dtype": "int32 (.npy); float32 holding the integer (.exr)",
                 "space": "index into the scene's materials", "units": "none",
                 "range": "0 .. materials - 1; -2 where no ray was traced (the hidden area)", "miss": "-1",
                 "exr": ["material"]},
}


@dataclass
class Frame:
    renderer: "object"
    index: int
    eyes: list[Eye]
    gaze_px: list[tuple[float, float]]
    layouts: list  # per eye: plan.EyeFrame, the map's layout this frame (L, r0, inset radius, ...)
    timings_ms: dict[str, float] = field(default_factory=dict)
    # TAA as this frame applied it (None without TAA): the samples' jitter (texels of the buffer,
    # pixels of the inset and of full resolution), whether it blended reprojected history (not on
    # a clip's first frame, nor after a saccade), and how far motion faded history and jitter (0..1)
    taa: dict | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        # the renderer's settings when this frame was drawn: its sidecar and AOVs describe those
        self.settings_generation = self.renderer.settings_generation

    @property
    def L(self) -> list[float]:
        """Per eye: ln of the largest gaze-to-corner distance (px)."""
        return [e.L for e in self.layouts]

    @property
    def inset(self) -> list[tuple[float, int]]:
        """Per eye: inset radius (px, 0 = none) and first traced column."""
        return [(e.inset_r, e.inset_c0) for e in self.layouts]

    @property
    def hidden_pixels(self) -> int:
        return self.renderer.hidden_pixels

    def _live(self):
        r = self.renderer
        if self.index != r.frame_index:
            raise FovrayError(f"frame {self.index} was overwritten by frame {r.frame_index}: "
                              "read a frame's outputs before rendering the next one")
        if self.settings_generation != r.settings_generation:
            raise FovrayError(f"frame {self.index}'s renderer changed its settings (foveation, ipd or sampling) since "
                              "it was drawn: read a frame's outputs before changing them")
        return r

    @property
    def display(self) -> wp.array:
        """(H, 2W) uint32 RGBA8 on the device, no host copy (for interop)."""
        return self._live().read_buffer("display")

    @property
    def eye_params(self) -> wp.array:
        """(2,) EyeCamera on the device: this frame's eyes as the kernels saw them (the map's
        constants are the plan's: structs.map_params)."""
        return self._live().eye_params

    @property
    def image(self) -> np.ndarray:
        """(H, 2W, 3) uint8 sRGB, left eye on the left."""
        if "image" not in self._cache:
            d = self.display
            rgba = d.numpy().view(np.uint8).reshape(*d.shape, 4)
            self._cache["image"] = np.ascontiguousarray(rgba[..., :3])
        return self._cache["image"]

    @property
    def rays(self) -> dict[str, int]:
        """Rays actually traced this frame (texels off the display or under the inset are not),
        counted from what the frame wrote: counting costs the frame nothing."""
        if "rays" not in self._cache:
            self._cache["rays"] = self._live().rays_traced()
        return self._cache["rays"]

    def buffer(self, name: str) -> wp.array:
        """A buffer-layout G-buffer or colour array on the device, without a host copy."""
        if name not in AOV_NAMES:
            raise FovrayError(f"buffer {name!r} is not usable: allowed {', '.join(AOV_NAMES)}")
        r = self._live()
        r.complete_buffers()
        return r.read_buffer(name)

    def lp_aov(self, name: str) -> np.ndarray:
        """Buffer-layout AOV (h, 2w, C): the log-polar (or Cartesian) buffer as traced and shaded."""
        a = np.asarray(self.buffer(name).numpy())
        return a[..., None] if a.ndim == 2 else a

    def aov(self, name: str) -> np.ndarray:
        """Display-layout AOV (H, 2W, C), see AOV_DOCS. Nearest texel under foveation (the G-buffer),
        the inverse pass's own reconstruction for colour."""
        if name not in AOV_NAMES:
            raise FovrayError(f"AOV {name!r} is not usable: allowed {', '.join(AOV_NAMES)}")
        if "aovs" not in self._cache:
            self._cache["aovs"] = self._live().resample_aovs()
        return self._cache["aovs"][name]

    def sidecar(self) -> dict:
        """The JSON sidecar (to_json)."""
        return self.to_json()

    def to_json(self) -> dict:
        """What this frame was: the eyes, the scene, the rays and timings, and the foveation plan's
        own account of it (FoveationPlan.to_json)."""
        r = self._live()
        return {
            "fovray": r.version,
            "eyes": [e.to_json() for e in self.eyes],
            "ipd": r.ipd,
            "preset": r.preset,
            "scene": r.scene_summary,
            "lights": [lt.to_json() for lt in r.scene.lights],
            "device": r.device,
            "bvh": r.bvh,
            "rays": self.rays,
            "timings_ms": self.timings_ms,
            "passes": list(r.pass_names),
            "shading": {"mode": r.shading, "bounces": r.bounces if r.shading == "path" else None},
            "display": [2 * r.width, r.height],
            "display_transform": self._display_json(r),
            "foveation": r.plan.to_json(self),
            "aovs": AOV_DOCS,
        }

    @staticmethod
    def _display_json(r) -> dict:
        d = r.display.to_json()
        if r.display.auto:  # the scale this frame was shown with, read back once for the record
            scale = float(r.graph.output("exposure").numpy()[0])
            d["measured_ev"] = math.log2(scale) if scale > 0.0 else None
        return d

    def save(self, path: str | os.PathLike, aovs: tuple[str, ...] = (), protect: tuple = ()) -> list[Path]:
        """Write PNG + JSON sidecar (+ AOV .npy files), each whole or not at all. Returns the paths."""
        foveated = self.renderer.foveation.enabled
        paths = check_outputs(path, aovs, foveated, protect)
        aovs = tuple(dict.fromkeys(aovs))
        data = [png_bytes(self.image), json_bytes(self.sidecar())]
        for name in aovs:
            data.append(npy_bytes(self.aov(name)))
            if foveated:
                data.append(npy_bytes(self.lp_aov(name)))
        for p, d in zip(paths, data):
            write_atomic(p, d)
        return paths


def check_outputs(path: str | os.PathLike, aovs: tuple[str, ...] = (), foveated: bool = True,
                  protect: tuple = ()) -> list[Path]:
    """The files Frame.save(path, aovs) writes, in order, after checking them (call it before
    rendering to fail fast): FovrayError for a bad name or AOV, a missing folder, or an input file
    (`protect`) that would be overwritten."""
    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes) or "\0" in str(path):
        raise FovrayError(f"output {path!r:.60} is not usable: allowed a file name (str or path) ending in .png")
    for label, names in (("aovs", aovs), ("protect", protect)):
        if isinstance(names, (str, bytes)) or not isinstance(names, (tuple, list)) \
                or not all(isinstance(n, (str, os.PathLike)) and not isinstance(n, bytes) for n in names):
            kind = "AOV names, e.g. ('depth',)" if label == "aovs" else "input paths"
            raise FovrayError(f"{label} {names!r:.60} is not usable: allowed a tuple of {kind}")
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise FovrayError(f"output {str(path)!r} is not usable: allowed a file name ending in .png")
    for name in aovs:
        if name not in AOV_NAMES:
            raise FovrayError(f"AOV {name!r} is not usable: allowed {', '.join(AOV_NAMES)}")
    stem = path.with_suffix("")
    paths = [path, path.with_suffix(".json")]
    for name in dict.fromkeys(aovs):
        paths.append(Path(f"{stem}.{name}.npy"))
        if foveated:
            paths.append(Path(f"{stem}.lp.{name}.npy"))
    protected = {Path(p).resolve() for p in protect if p}
    for p in paths:
        if p.resolve() in protected:
            raise FovrayError(f"output {str(p)!r} would overwrite an input file: choose another --out")
    if not path.parent.exists():
        raise FovrayError(f"output folder {str(path.parent)!r} does not exist")
    check_output_files(paths, "path")
    return paths
