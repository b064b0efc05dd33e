"""The motion sweep: each setting (ratio x TAA on/off, and the full-resolution 1-spp frame with and
without TAA) rendered as a clip along a head path with a gaze over time, against the ground-truth
clip (full resolution, `gt_spp` stratified samples per pixel, no TAA) of the same path and gaze,
rendered once.

Every clip starts from frame 0 with an empty TAA history and every frame counts: TAA's warm-up is
part of what a user sees. Each setting renders one untimed frame first, in a settings block of its
own (so that compiling kernels is not in the first frame's ms, and its history is dropped).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import FovrayError
from ..motion.clip import render_clip
from .clip_metrics import BAND_NAMES, ClipErrors, frame_eccentricity, jod_available, video_jod

EYES = ("left", "right")
SUMMARY_KEYS = (*BAND_NAMES, "beyond_10")


@dataclass(frozen=True)
class MotionSetting:
    ratio: float | None  # None: full resolution (no foveation)
    taa: bool

    @property
    def label(self) -> str:
        base = "full" if self.ratio is None else f"ratio {self.ratio:g}"
        return base + (" + TAA" if self.taa else "")


def motion_settings(ratios) -> list[MotionSetting]:
    """Full resolution without and with TAA, then each ratio without and with TAA."""
    out = [MotionSetting(None, False), MotionSetting(None, True)]
    for r in ratios:
        out += [MotionSetting(float(r), False), MotionSetting(float(r), True)]
    return out


def _int(v, label: str, lo: int, hi: int) -> int:
    if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and lo <= v <= hi):
        raise FovrayError(f"{label} {v!r} is not usable: allowed an integer {lo}..{hi}")
    return int(v)


MAX_CLIP_FRAMES = 100000


def clip_length(path, fps: float, frames: int | None = None) -> int:
    """Frames per clip: `frames`, else the path's duration at `fps` (at least 2). A path too long
    for a clip is refused by name rather than rendered for days."""
    if frames is not None:
        return int(frames)
    n = path.duration * fps
    if not n <= MAX_CLIP_FRAMES:
        raise FovrayError(f"head path {path.name!r} lasts {path.duration:.6g} s: {n:.6g} frames at {fps:g} fps are "
                          f"not usable: allowed at most {MAX_CLIP_FRAMES} (give --motion-frames)")
    return max(2, math.ceil(n - 1e-9))


def machine_memory_bytes() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return None


def check_clip_memory(frames: int, width: int, height: int, memory: int | None = None) -> None:
    """The sweep keeps every ground-truth frame (RGB8, both eyes) with its eccentricity zones (2
    bytes a pixel), and one setting's frames for FovVideoVDP: refused beyond half the machine's
    memory, which would end in the kernel's out-of-memory kill instead of a line."""
    memory = machine_memory_bytes() if memory is None else memory
    if memory is None:
        return
    need = int(frames) * 2 * int(width) * int(height) * (3 + 2 + 3)
    if need > memory // 2:
        raise FovrayError(f"a motion sweep of {frames} frames at {width}x{height} per eye is not usable: it keeps "
                          f"{need / 1e9:.1f} GB of frames, allowed at most {memory / 2e9:.1f} GB (half this "
                          "machine's memory): fewer --motion-frames or a smaller size")


def check_motion_settings(frames, fps, gt_spp, fovea_deg, jod_eyes) -> None:
    """What run_motion_sweep refuses, checked without a renderer (the CLI asks before it makes one)."""
    from ..render.settings import MAX_SPP

    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1.0 <= fps <= 1000.0):
        raise FovrayError(f"fps {fps!r} is not usable: allowed 1..1000")
    if frames is not None:
        _int(frames, "frames", 2, MAX_CLIP_FRAMES)
    _int(gt_spp, "ground-truth spp", 1, MAX_SPP)
    bad = [e for e in jod_eyes if e not in EYES]
    if bad:
        raise FovrayError(f"JOD eye {bad[0]!r} is not usable: allowed {', '.join(EYES)}")
    ClipErrors(fovea_deg)  # checks fovea_deg


def run_motion_sweep(renderer, path, gaze, *, ratios=(0.5, 0.25, 0.1), frames: int | None = None,
                     fps: float = 90.0, gt_spp: int = 16, fovea_deg: float = 5.0, jod_eyes=EYES,
                     progress=None, header: dict | None = None) -> dict:
    """Render the ground truth and every setting's clip along `path` (a HeadPath) with `gaze` (anything
    with render_kwargs(t): GazeTrace, FixedGaze, Fixation), and measure each clip against it.

    frames: clip length (default the path's duration at `fps`); jod_eyes: the eyes FovVideoVDP rates
    (their mean is the row's JOD; () for none; skipped with a reason when pyfvvdp is missing);
    progress: called with a label after every frame. Returns {"header", "ground_truth", "rows"}."""
    check_motion_settings(frames, fps, gt_spp, fovea_deg, jod_eyes)
    n = clip_length(path, fps, frames)
    check_clip_memory(n, renderer.width, renderer.height)
    gt_spp = int(gt_spp)
    zoning = ClipErrors(fovea_deg)
    settings = motion_settings(ratios)
    times = np.arange(n) / float(fps)
    for t in times:  # every frame's head and gaze, before the first frame is rendered
        renderer.gaze_pixels(renderer.eyes_for(path.at(float(t))), **gaze.render_kwargs(float(t)))
    jod_skip = jod_available() if jod_eyes else "no eyes asked for"
    # the headset's hidden area (never traced, black) is excluded from every mean
    hidden = renderer.hidden_mask
    valid = None if hidden is None else ~hidden
    base = renderer.foveation
    full = dataclasses.replace(base, enabled=False)
    tick = progress or (lambda label: None)
    w = renderer.width

    truth, ecc, fix, gt_ms, gt_rays = [], [], [], [], []

    def keep_truth(i, frame, image, ms):
        truth.append(image)
        ecc.append(zoning.zones(frame_eccentricity(frame.eyes, frame.gaze_px), valid))
        fix.append(np.asarray(frame.gaze_px, dtype=np.float64))
        gt_ms.append(ms)
        gt_rays.append(frame.rays)
        tick(f"ground truth ({gt_spp} spp)")

    render_clip(renderer, path, gaze, times, {"foveation": full, "taa": False, "spp": gt_spp}, keep_truth)
    hfov = [e.hfov_deg for e in renderer.eyes_for(path.at(0.0))]

    rows = []
    for s in settings:
        errors, images, ms, rays, taa = ClipErrors(fovea_deg), [], [], [], []

        def measure(i, frame, image, t_ms):
            if frame.gaze_px and np.abs(np.asarray(frame.gaze_px) - fix[i]).max() > 1e-6:
                raise FovrayError(f"setting {s.label!r} frame {i} gaze {frame.gaze_px} is not usable: allowed the "
                                  f"ground truth's {fix[i].tolist()} (a gaze source must be deterministic)")
            errors.add(image, truth[i], ecc[i])
            if jod_skip is None:
                images.append(image)
            ms.append(t_ms)
            rays.append(frame.rays)
            taa.append(frame.taa)
            tick(s.label)

        fov = full if s.ratio is None else dataclasses.replace(base, enabled=True, ratio=s.ratio)
        render_clip(renderer, path, gaze, times, {"foveation": fov, "taa": s.taa, "spp": 1}, measure)
        jods = {}
        if jod_skip is None:
            clip, gt = np.stack(images), np.stack(truth)
            for e in jod_eyes:
                k = EYES.index(e)
                jods[e] = video_jod(gt[:, :, k * w:(k + 1) * w], clip[:, :, k * w:(k + 1) * w],
                                    np.stack(fix)[:, k], fps, hfov[k])
        row = _row(s, errors.result(), ms, rays, jods)
        # frames after the first whose history TAA dropped (saccades): what the clip's TAA did
        row["history_resets"] = sum(not t["history"] for t in taa[1:]) if s.taa else None
        rows.append(row)
    # path shading: the ground truth's samples are path samples (Renderer spp), so it is converged light
    gt_row = {"spp": gt_spp, "shading": renderer.shading, "frames": n, "ms_per_frame": float(np.mean(gt_ms)),
              "rays_primary": float(np.mean([r.get("primary", 0) for r in gt_rays]))}
    head = {"frames": n, "fps": float(fps), "seconds": n / float(fps), "width": w, "height": renderer.height,
            "preset": renderer.preset, "device": renderer.device, "fovea_deg": float(fovea_deg),
            "bands_deg": list(BAND_NAMES), "hidden_pixels": renderer.hidden_pixels,
            "skipped_frames": 0, "jod_eyes": list(jod_eyes), "jod_skipped": jod_skip,
            "foveation": {"alpha": base.alpha, "blur": base.blur}, "shading": renderer.shading,
            "bounces": renderer.bounces if renderer.shading == "path" else None, **(header or {})}
    return {"header": head, "ground_truth": gt_row, "rows": rows}


def _row(s: MotionSetting, q: dict, ms: list, rays: list, jods: dict) -> dict:
    row = {"setting": s.label, "ratio": s.ratio, "taa": s.taa, "frames": q["frames"],
           "rays_primary": float(np.mean([r.get("primary", 0) for r in rays])),
           "rays_shadow": float(np.mean([r.get("shadow", 0) for r in rays])),
           "ms_per_frame": float(np.mean(ms)),
           "jod": float(np.mean(list(jods.values()))) if jods else None}
    for e in EYES:
        row[f"jod_{e}"] = jods.get(e)
    for kind in ("temporal", "added_flicker", "static"):
        for b in SUMMARY_KEYS:
            row[f"{kind}_{b}"] = q[kind][b]
    row["fovea_psnr"] = q["fovea_psnr"]
    return row


CSV_COLUMNS = ("setting", "ratio", "taa", "frames", "rays_primary", "rays_shadow", "ms_per_frame", "jod",
               "jod_left", "jod_right", *(f"temporal_{b}" for b in SUMMARY_KEYS),
               *(f"added_flicker_{b}" for b in SUMMARY_KEYS),
               *(f"static_{b}" for b in SUMMARY_KEYS), "fovea_psnr", "history_resets")


def format_table(result: dict) -> str:
    """The rows as a fixed-width text table (what the entry point prints)."""
    cols = [("setting", 14, "s"), ("jod", 6, ".2f"), *((f"temporal_{b}", 8, ".2f") for b in BAND_NAMES),
            *((f"added_flicker_{b}", 7, ".2f") for b in BAND_NAMES[2:]), ("static_beyond_10", 9, ".2f"),
            ("fovea_psnr", 7, ".2f"), ("rays_primary", 9, ".0f"), ("ms_per_frame", 9, ".1f")]
    names = {"temporal_0_5": "T0-5", "temporal_5_10": "T5-10", "temporal_10_20": "T10-20",
             "temporal_20_40": "T20-40", "temporal_40_plus": "T40+", "added_flicker_10_20": "F10-20",
             "added_flicker_20_40": "F20-40", "added_flicker_40_plus": "F40+", "static_beyond_10": "S>10",
             "fovea_psnr": "PSNRf", "rays_primary": "rays", "ms_per_frame": "ms"}
    lines = [" ".join(f"{names.get(c, c):>{w}}" for c, w, _ in cols)]
    for r in result["rows"]:
        cells = []
        for c, w, spec in cols:
            v = r.get(c)
            cells.append(f"{'-' if v is None else format(v, spec):>{w}}")
        lines.append(" ".join(cells))
    g = result["ground_truth"]
    path = f" (path, {result['header'].get('bounces')} bounces)" if g.get("shading") == "path" else ""
    lines.append(f"ground truth: {g['spp']} spp{path}, {g['frames']} frames, {g['ms_per_frame']:.1f} ms per frame")
    if result["header"].get("jod_skipped"):
        lines.append(f"JOD skipped: {result['header']['jod_skipped']}")
    return "\n".join(lines)
