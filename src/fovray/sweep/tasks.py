"""A sweep as explicit tasks: one reference per (scene, gaze), one task per (scene, setting, gaze).

A setting's task depends on its reference's: it is handed the reference frame's image (rendered
once) and the gaze in pixels the reference resolved. `run_task` runs either kind in any process,
given a cache of renderers; a worker keeps its cache between tasks, so a scene's BVH is built
once per worker, not once per task. Everything a task carries is plain data (picklable), so the
same tasks run in-process, in order, or on a Dask cluster.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
from collections import OrderedDict
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..errors import FovrayError
from .measure import Reference, make_row, timing
from .settings import BUILTIN, METRICS, SweepSetting

TASK_FORMAT = 3  # part of every task's hash: bump when a row's meaning changes, so --resume recomputes
CACHE_SIZE = 4  # renderers a process keeps (one per scene and renderer options), least recently used out
REFERENCE_CACHE_SIZE = 8
DEFAULT_REF_SPP = 256  # path mode: samples per pixel of the converged full-resolution reference
MAX_HISTORY = 1000


@dataclass(frozen=True)
class RendererSpec:
    """How to build a Renderer anywhere: the scene (a path every worker can read, or 'builtin') and
    the Renderer's keyword arguments. `head` is (position, target, up or None) or None for the scene
    camera. `device` 'cuda' / 'cuda:N' makes the tasks ask a Dask cluster for a GPU resource."""

    scene: str = BUILTIN
    width: int | None = None
    height: int | None = None
    preset: str | None = None
    vfov_deg: float | None = None
    ipd: float = 0.063
    device: str = "auto"
    bvh: str = "auto"
    tile: tuple[int, int] = (16, 8)  # LaunchSettings.tile (tests/render/test_graph.py checks they agree)
    foveation: object = None  # a render.Foveation (the lens and inset every setting keeps); None: the default
    head: tuple | None = None
    display: object = None  # a display.transform.DisplaySettings; None: the default
    shading: str = "direct"  # Renderer(shading=...): "direct" or "path"
    bounces: int = 2
    denoise: bool | None = None  # Renderer(denoise=...): None, on with path shading only
    denoise_settings: object = None  # a render.denoise.DenoiseSettings; None: the default

    @property
    def key(self) -> str:
        """Canonical text of the spec: the renderer cache's key and part of every task's hash."""
        return json.dumps(asdict(self), sort_keys=True, default=_plain)

    @property
    def wants_gpu(self) -> bool:
        return str(self.device).startswith("cuda")

    def build(self, scene=None):
        """A Renderer for this spec; `scene`: the Scene already loaded from `self.scene`, if any."""
        from ..display.camera import HeadPose
        from ..render import Renderer
        from ..scene import load_scene

        if scene is None:
            scene = load_scene(None if self.scene == BUILTIN else self.scene)
        r = Renderer(scene, width=self.width, height=self.height, preset=self.preset, vfov_deg=self.vfov_deg,
                     ipd=self.ipd, device=self.device, bvh=self.bvh, tile=tuple(self.tile),
                     foveation=self.foveation, display=self.display, notice=None, shading=self.shading,
                     bounces=self.bounces, denoise=self.denoise, denoise_settings=self.denoise_settings)
        if self.head is not None:
            pos, tgt, up = self.head
            if up is None:
                up = r.head.up if r.head is not None else (0.0, 1.0, 0.0)
            r.set_head(HeadPose(np.asarray(pos, float), np.asarray(tgt, float), np.asarray(up, float)))
        return r


def _plain(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"{type(o).__name__} is not plain data")


@dataclass(frozen=True)
class Task:
    """One unit of work. `key` sorts group-major with the reference first; its hash names what is
    measured, so a part written by another sweep is never taken for this one's."""

    key: str
    group: str  # "s000-g000": scene index, gaze index
    spec: RendererSpec
    gaze: object  # as for Renderer.render: None, (x, y) or ((xl, yl), (xr, yr)), normalised
    fixate: tuple | None
    setting: SweepSetting | None  # None: the reference (full resolution)
    ref_key: str | None
    frames: int
    warmup: int
    fovea_deg: float
    bins: int
    metrics: tuple[str, ...]
    ref_spp: int = 1  # the reference's samples per pixel; 1: the timed full-resolution frame itself
    history: int = 0  # frames drawn from an empty history before the compared one (temporal accumulation)
    local: str | None = field(default=None, compare=False)  # cache key of an in-process Renderer

    @property
    def is_reference(self) -> bool:
        return self.setting is None


def _digest(*parts) -> str:
    text = json.dumps(parts, sort_keys=True, default=_plain)
    return hashlib.sha1(text.encode()).hexdigest()[:10]


def check_task_numbers(frames, warmup, fovea_deg, bins) -> None:
    """A sweep's counts, checked before anything else it does (its notices come after)."""
    if not (isinstance(frames, int) and 1 <= frames <= 10000):
        raise FovrayError(f"frames {frames!r} is out of range: allowed 1..10000")
    if not (isinstance(warmup, int) and 0 <= warmup <= 1000):
        raise FovrayError(f"warmup {warmup!r} is out of range: allowed 0..1000")
    if not (isinstance(fovea_deg, (int, float)) and math.isfinite(fovea_deg) and 0 < fovea_deg < 90):
        raise FovrayError(f"fovea radius {fovea_deg!r} deg is out of range: allowed 0 < deg < 90")
    if not (isinstance(bins, int) and 1 <= bins <= 1000):
        raise FovrayError(f"bins {bins!r} is out of range: allowed 1..1000 eccentricity bins")


def check_sampling(ref_spp, history, shading: str = "path") -> None:
    """The reference's samples per pixel and the compared frame's history, one line if unusable.
    ref_spp None is the default (DEFAULT_REF_SPP in path mode, 1 in direct mode)."""
    from ..render.settings import MAX_SPP

    if ref_spp is not None:
        if not (isinstance(ref_spp, (int, np.integer)) and not isinstance(ref_spp, bool) and 1 <= ref_spp <= MAX_SPP):
            raise FovrayError(f"reference spp {ref_spp!r} is not usable: allowed an integer 1..{MAX_SPP} samples "
                              "per pixel")
        if shading != "path" and ref_spp != 1:
            raise FovrayError(f"reference spp {ref_spp} is not usable with shading {shading!r}: allowed with shading "
                              "'path' (direct shading has no samples to converge: its reference is the full frame)")
    if not (isinstance(history, (int, np.integer)) and not isinstance(history, bool) and 0 <= history <= MAX_HISTORY):
        raise FovrayError(f"history {history!r} is not usable: allowed an integer 0..{MAX_HISTORY} frames")


def reference_spp(spec: RendererSpec, ref_spp) -> int:
    """The reference's samples per pixel for this spec: `ref_spp`, else the shading's default."""
    if ref_spp is None:
        return DEFAULT_REF_SPP if spec.shading == "path" else 1
    return int(ref_spp)


def plan_tasks(groups, settings: list[SweepSetting], *, frames: int = 10, warmup: int = 2,
               fovea_deg: float = 5.0, bins: int = 20, metrics: tuple[str, ...] = ("psnr", "ssim"),
               local_keys=None, ref_spp: int | None = None, history: int = 0) -> list[Task]:
    """Tasks of a sweep, in run order. `groups`: (RendererSpec, gaze, fixate) per (scene, gaze); a
    spec that appears again is the same scene with another gaze. `local_keys`: per group, the cache
    key of an in-process Renderer (None for specs built from their description). `ref_spp`: the
    path-traced reference's samples per pixel (None: DEFAULT_REF_SPP in path mode, 1 in direct
    mode); `history`: frames drawn at the gaze, from an empty history, before each compared frame."""
    from ..render import Foveation

    if not settings:
        raise FovrayError("the sweep has no settings: give at least one ratio and one alpha")
    if not groups:
        raise FovrayError("the sweep has no scenes: give at least one scene")
    check_task_numbers(frames, warmup, fovea_deg, bins)
    for spec, _, _ in groups:
        check_sampling(ref_spp, history, spec.shading)
    bad = [m for m in metrics if m not in METRICS]
    if bad:
        raise FovrayError(f"metric {bad[0]!r} is unknown: allowed {', '.join(METRICS)}")
    for s in settings:
        s.foveation(Foveation()).validate()
    fovea_deg, metrics = float(fovea_deg), tuple(metrics)
    scene_index: dict[str, int] = {}
    gaze_count: dict[int, int] = {}
    tasks = []
    for n, (spec, gaze, fixate) in enumerate(groups):
        local = local_keys[n] if local_keys else None
        ident = local or spec.key
        si = scene_index.setdefault(ident, len(scene_index))
        gi = gaze_count.get(si, 0)
        gaze_count[si] = gi + 1
        group = f"s{si:03d}-g{gi:03d}"
        spp = reference_spp(spec, ref_spp)
        common = dict(group=group, spec=spec, gaze=gaze, fixate=fixate, frames=frames, warmup=warmup,
                      fovea_deg=fovea_deg, bins=bins, metrics=metrics, ref_spp=spp, history=int(history), local=local)
        what = (TASK_FORMAT, ident, gaze, fixate, frames, warmup, fovea_deg, bins, metrics, spp, int(history))
        ref = Task(key=f"{group}-0000-{_digest(*what)}", setting=None, ref_key=None, **common)
        tasks.append(ref)
        for k, s in enumerate(settings, 1):
            tasks.append(Task(key=f"{group}-{k:04d}-{_digest(*what, asdict(s))}", setting=s, ref_key=ref.key, **common))
    return tasks


# ---------------------------------------------------------------------------------------------
# Running one task
# ---------------------------------------------------------------------------------------------


class RendererCache:
    """Renderers by spec (scene path and options), least recently used dropped past `size`.
    `preloaded`: scenes already loaded here, by spec scene name; `local`: in-process Renderers."""

    def __init__(self, size: int = CACHE_SIZE, preloaded=None, local=None):
        self.size = size
        self.preloaded = dict(preloaded or {})
        self.local = dict(local or {})
        self.renderers: OrderedDict = OrderedDict()  # spec key -> (Renderer, its foveation as built)
        self.references: OrderedDict = OrderedDict()
        self.bases = {key: r.foveation for key, r in self.local.items()}
        self.built = 0  # renderers built (a test counts them)

    def renderer(self, task: Task):
        """-> (Renderer, base Foveation): the foveation it was made with, whose lens and inset every
        setting keeps. Each task sets the foveation it measures and leaves it: restoring the base
        after every task would cost a configuration (and a MAR fit) per task for nothing."""
        if task.local is not None:
            return self.local[task.local], self.bases[task.local]
        key = task.spec.key
        entry = self.renderers.pop(key, None)
        if entry is None:
            r = task.spec.build(self.preloaded.get(task.spec.scene))
            entry = (r, r.foveation)
            self.built += 1
        self.renderers[key] = entry
        while len(self.renderers) > self.size:
            self.renderers.popitem(last=False)
        return entry

    def reference(self, task: Task, ref: dict) -> Reference:
        """The Reference of `ref` (a reference task's payload), rebuilt once per process."""
        r = self.references.pop(task.ref_key, None)
        if r is None:
            r = Reference(ref["image"], ref["gaze_px"], ref["fov"], task.fovea_deg, task.bins)
        self.references[task.ref_key] = r
        while len(self.references) > REFERENCE_CACHE_SIZE:
            self.references.popitem(last=False)
        return r


_WORKER_CACHE = RendererCache()
_LOCK = threading.Lock()  # one task at a time per process: renderers are not shared between threads


def worker_cache() -> RendererCache:
    """This process's renderer cache, the one a Dask worker's tasks share (`built` counts its builds)."""
    return _WORKER_CACHE


def run_task(task: Task, ref: dict | None = None, cache: RendererCache | None = None) -> dict:
    """Run a task -> {"key", "row"} (+ "ref": the payload its settings need, for a reference task).
    `ref`: the reference task's payload, for a setting's task. `cache`: renderers to reuse (default:
    this process's own)."""
    cache = _WORKER_CACHE if cache is None else cache
    with _LOCK:
        r, base = cache.renderer(task)
        if task.is_reference:
            return _run_reference(task, r, base)
        return _run_setting(task, r, base, ref, cache)


def remote_task(task: Task, ref=None) -> dict:
    """run_task for a Dask worker: a FovrayError (bad input, the same on every try) comes back as
    {"error": message} instead of being raised, so the scheduler does not retry it."""
    if isinstance(ref, dict) and "error" in ref:
        return {"key": task.key, "error": ref["error"]}
    try:
        return run_task(task, ref["ref"] if isinstance(ref, dict) and "ref" in ref else ref)
    except FovrayError as exc:
        return {"key": task.key, "error": str(exc)}


def _keys(task: Task, r, gaze_n) -> dict:
    return {"task": task.key, "group": task.group, "scene": r.scene.name,
            "gaze_lx": gaze_n[0][0], "gaze_ly": gaze_n[0][1], "gaze_rx": gaze_n[1][0], "gaze_ry": gaze_n[1][1]}


def _run_reference(task: Task, r, base) -> dict:
    from .._version import __version__
    from .. import metrics as M

    # one normalised gaze for every setting: a fixation point becomes the gaze it projects to
    gaze_px = r.gaze_pixels(r.eyes_for(), task.gaze, task.fixate)
    gaze_n = [(float(x) / r.width, float(y) / r.height) for x, y in gaze_px]
    full = replace(base, enabled=False)
    t = timing(r, "full", full, task.frames, task.warmup, gaze_n)  # leaves `full` set
    frame = compared_frame(r, task.history, gaze_n)
    image = np.array(frame.image)
    fov = [(e.hfov_deg, e.vfov_deg) for e in frame.eyes]
    gaze_px = [tuple(map(float, g)) for g in frame.gaze_px]
    converged, ref_ms = converged_image(r, task.ref_spp, task.history, gaze_n, image)
    ref = Reference(converged, gaze_px, fov, task.fovea_deg, task.bins)
    q, curve = ref.compare(image, task.metrics)
    row = {**_keys(task, r, gaze_n), **make_row("full", None, t, q, curve, full_ms=t["frame_ms"], fov=full,
                                                   display_px=2 * r.width * r.height)}
    s, lens = r.scene, base.lens
    lo, hi = s.bounds
    header = {
        "fovray": __version__,
        "group": task.group,
        "scene": {"path": s.path, "name": s.name, "triangles": s.triangle_count,
                  "bounds": [np.asarray(lo).tolist(), np.asarray(hi).tolist()], "spec": task.spec.scene},
        "device": r.device,
        "bvh": r.bvh["builder"],
        "shading": r.shading,
        "bounces": r.bounces if r.shading == "path" else None,
        "tonemap": r.display.tonemap,
        "exposure": "auto" if r.display.auto else r.display.ev,
        "reference": {"spp": task.ref_spp, "ms": ref_ms,
                      "what": ("the full-resolution frame itself" if task.ref_spp == 1 else
                               f"full resolution, {task.ref_spp} path samples per pixel (jittered in the pixel)")},
        "history": task.history,
        "display": {"per_eye": [r.width, r.height], "image": [2 * r.width, r.height], "preset": r.preset},
        "fov_deg": {"horizontal": fov[0][0], "vertical": fov[0][1]},
        "pixels_per_degree": M.pixels_per_degree(r.width, fov[0][0]),
        "ipd": r.ipd,
        "lens": lens if isinstance(lens, str) else list(lens),
        "gaze": {"normalised": [list(g) for g in gaze_n], "px": [list(g) for g in gaze_px],
                 "fixate": None if task.fixate is None else [float(v) for v in task.fixate]},
        "fovea_deg": task.fovea_deg,
        "frames": task.frames,
        "warmup": task.warmup,
        "metrics": list(task.metrics),
        "eye_average": "psnr: in the MSE domain; others: arithmetic mean of the two eyes",
        "eccentricity_bins_deg": ref.eccentricity_bins(),
        "nonfinite": "in sweep.json, null stands for inf (PSNR of identical images) or NaN (an empty bin)",
    }
    payload = {"image": converged, "gaze_n": gaze_n, "gaze_px": gaze_px, "fov": fov, "full_ms": t["frame_ms"],
               "header": header}
    return {"key": task.key, "row": row, "ref": payload}


def _run_setting(task: Task, r, base, ref: dict, cache: RendererCache) -> dict:
    if ref is None or "image" not in ref:
        raise FovrayError(f"task {task.key} needs its reference {task.ref_key}'s result: run the reference first")
    s = task.setting
    reference = cache.reference(task, ref)
    gaze_n = [tuple(g) for g in ref["gaze_n"]]
    fov = s.foveation(base)
    t = timing(r, s.label, fov, task.frames, task.warmup, gaze_n)  # leaves `fov` set
    frame = compared_frame(r, task.history, gaze_n)
    q, curve = reference.compare(frame.image, task.metrics)
    row = {**_keys(task, r, gaze_n), **make_row(s.label, s, t, q, curve, full_ms=ref["full_ms"], fov=fov,
                                                display_px=2 * r.width * r.height)}
    return {"key": task.key, "row": row}


def compared_frame(r, history: int, gaze_n):
    """The frame a setting (or the full resolution) is scored by: from an empty history, after
    `history` frames (a task's) at the same head and gaze, so that what accumulates over frames (TAA,
    a temporal denoiser) has had the same frames in every setting, whatever the timing drew. In
    path mode it is the sampler's frame `history` (its samples are independent of the reference's)."""
    r.reset_history()
    for _ in range(history):
        r.render(gaze=gaze_n)
    return r.render(gaze=gaze_n)


def converged_image(r, ref_spp: int, history: int, gaze_n, image: np.ndarray) -> tuple[np.ndarray, float | None]:
    """-> (the reference image, ms it took or None): `image` itself with ref_spp 1, else the
    full-resolution frame of ref_spp samples, rendered right after the compared frames (the
    foveation is still the full one). Changing spp starts the sampler's sequence afresh; the
    reference is moved to its frame history + 1, whose sample indices (history + 1) x ref_spp ..
    are past every index a compared frame used (0 .. history): it shares no sample with them."""
    import time

    if ref_spp == 1:
        return image, None
    t0 = time.perf_counter()
    with r.settings(spp=ref_spp):
        r.temporal.sequence = history + 1
        out = np.array(r.render(gaze=gaze_n).image)
    return out, (time.perf_counter() - t0) * 1e3
