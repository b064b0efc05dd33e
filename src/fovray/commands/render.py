"""`fovray render`: one stereo frame to PNG + JSON sidecar (+ AOVs)."""

from __future__ import annotations

import json
import os
import sys
import time

from ..errors import FovrayError
from ..options import add_frame_arguments
from .parsing import notice, say

SLOW_FRAME_MS = 10000.0  # a first frame longer than this was kernel compilation: say so
# the options the acuity fit depends on: its notice is for a user who chose one of them
RATIO_OPTIONS = ("ratio", "buffer")
SIZE_OPTIONS = ("width", "height", "preset", "vfov")


def add_parser(sub):
    p = sub.add_parser("render", help="render one stereo frame to PNG + JSON sidecar (+ AOVs)")
    add_frame_arguments(p)
    p.add_argument("--out", default="fovray.png", help="output PNG (default fovray.png); sidecar beside it")
    p.add_argument("--aov", help="also write AOVs: depth,normal,albedo,position,material,color")
    p.add_argument("--aov-format", default="npy", choices=("npy", "exr"),
                   help="npy: one array per AOV; exr: one multi-channel OpenEXR per frame (R,G,B linear colour, "
                        "Z depth, normal.X/Y/Z, ...), needs pip install 'fovray[exr]' (default npy)")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    return p


def chosen(args, names) -> bool:
    return any(getattr(args, n, None) is not None for n in names)


def mar_message(fov: dict, ratio_chosen: bool = True, size_chosen: bool = True) -> str | None:
    """The MAR fit in words, only where it changes what the user sees (the model is not met) and
    only about what the user chose: the defaults do not warn about themselves."""
    mar = fov.get("mar")
    if not mar or mar["violation"] <= 1.0:
        return None
    if mar["min_ratio"] >= 1.0:
        if not (size_chosen or ratio_chosen):
            return None
        return ("fovray: at this size no ratio below 1 meets the acuity model; the periphery will look "
                "coarser than the eye resolves (a headset's full size, e.g. --preset quest3 alone, meets it)")
    if not ratio_chosen:
        return None
    return (f"fovray: at ratio {fov['ratio']:.3g} the periphery will look coarser than the eye resolves; "
            f"--ratio {mar['min_ratio']:.2g} or more meets the acuity model at this size")


def cache_entries() -> tuple[str | None, int]:
    """Warp's kernel cache folder and how many modules it holds (compiled kernels land there)."""
    import warp as wp

    where = getattr(wp.config, "kernel_cache_dir", None)
    try:
        return where, len(os.listdir(where)) if where else 0
    except OSError:
        return where, 0


def first_frame_message(first_ms: float, frame_ms: float, compiled: bool, where: str | None, is_cuda: bool) -> str:
    """What a slow first frame was: Warp compiling the kernels (once: they are cached on disk), or,
    where nothing was compiled, the first use of what is cached."""
    tail = "" if is_cuda else " (a smaller --width is faster on the CPU)"
    if compiled:
        return (f"fovray: the first frame took {first_ms / 1e3:.0f} s: Warp compiled its kernels, which are now "
                f"cached{f' in {where}' if where else ''}, so the next run starts in seconds; a frame itself takes "
                f"{frame_ms:.3g} ms{tail}")
    return (f"fovray: the first frame took {first_ms / 1e3:.0f} s (loading the cached kernels and first-use costs); "
            f"a frame itself takes {frame_ms:.3g} ms{tail}")


def timed_first_frame(r, gaze, fixate) -> tuple[float, bool]:
    """Wall time of the first frame (kernel compilation or cache loads, first-use costs), and
    whether it compiled kernels (new modules in Warp's cache)."""
    import warp as wp

    where, before = cache_entries()
    t0 = time.perf_counter()
    r.render(gaze=gaze, fixate=fixate)
    wp.synchronize_device(r.device)
    ms = (time.perf_counter() - t0) * 1e3
    return ms, cache_entries()[1] > before


def _render_with_progress(r, args, gaze, fixate):
    """The timed frame; a converged path-traced reference (--spp N) shows its samples' progress."""
    if r.shading != "path" or args.spp <= 1:
        return r.render(gaze=gaze, fixate=fixate, profile=True)
    import warp as wp

    from ..progress import Progress

    progress = Progress(args.spp, "render", "sample", enabled=not args.quiet)
    try:  # a launched sample is not a finished one: each step waits for its sample
        return r.render(gaze=gaze, fixate=fixate, profile=True,
                        on_sample=lambda: (wp.synchronize_device(r.device), progress.step()))
    finally:
        progress.close()


def run(args) -> int:
    from ..options import (check_not_input, check_writable_file, gaze_from_options, load_scene_from_options,
                           protected_inputs, renderer_from_options)
    from .aov_files import aovs_sidecar, check_aovs, check_format, frame_paths, write_frame

    fmt = check_format(args.aov_format)
    names = args.aov.split(",") if args.aov is not None else []
    if any(not n.strip() for n in names):
        raise FovrayError(f"--aov {args.aov!r} is not usable: allowed AOV names separated by commas, e.g. depth,normal")
    aovs = check_aovs(n.strip() for n in names)
    check_writable_file(args.out)
    frame_paths(args.out, aovs, not args.full, fmt)  # a bad name fails before the scene loads
    scene = load_scene_from_options(args)
    protect = protected_inputs(scene, args)
    check_not_input(frame_paths(args.out, aovs, not args.full, fmt), protect)
    gaze, fixate = gaze_from_options(args, scene)
    r = renderer_from_options(args, scene, notice(args))
    first_ms, compiled = timed_first_frame(r, gaze, fixate)
    frame = _render_with_progress(r, args, gaze, fixate)  # warm: the steady frame time
    frame_ms = frame.timings_ms["frame"]
    if first_ms > SLOW_FRAME_MS:
        say(args, first_frame_message(first_ms, frame_ms, compiled, cache_entries()[0], r.is_cuda))
    fov = frame.sidecar()["foveation"]
    message = mar_message(fov, chosen(args, RATIO_OPTIONS), chosen(args, SIZE_OPTIONS))
    if message:
        say(args, message)
    if args.verbose and "mar" in fov:
        print(f"fovray: alpha from MAR: {fov['alpha']:g} (smallest ratio meeting the acuity model: "
              f"{fov['mar']['min_ratio']:.3f}; worst spacing/allowed at this ratio {fov['mar']['violation']:.2f})",
              file=sys.stderr)
    extra = {"first_frame_ms": first_ms, "frame_ms": frame_ms, "aovs": aovs_sidecar(aovs, fmt)}
    written = write_frame(frame, args.out, aovs, fmt, protect, sidecar_extra=extra)
    rays = frame.rays
    if args.json:
        print(json.dumps({"written": [str(p) for p in written], "display": [2 * r.width, r.height],
                          "device": r.device, "first_frame_ms": first_ms, "frame_ms": frame_ms,
                          "timings_ms": frame.timings_ms, "rays": rays, "foveation": fov}, indent=1))
    elif not args.quiet:
        print(f"fovray: wrote {', '.join(str(p) for p in written)} "
              f"({2 * r.width}x{r.height}, {rays['primary']} primary + {rays['shadow']} shadow rays, "
              f"frame {frame_ms:.2f} ms on {r.device}; first frame {first_ms:.0f} ms, with kernel loading)")
    if args.verbose:
        print("fovray: passes " + ", ".join(f"{k} {v:.2f} ms" for k, v in frame.timings_ms.items()), file=sys.stderr)
    return 0
