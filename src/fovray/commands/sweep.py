"""`fovray sweep`: a (method x) ratio x alpha grid of time and quality against full resolution, or
with --motion, clips along a head path against a supersampled ground-truth clip."""

from __future__ import annotations

import re
import sys
from pathlib import Path

from ..errors import FovrayError
from ..options import add_frame_arguments
from .parsing import EXIT_INTERRUPTED, notice, say

SWEEP_FOVEATION = ("blur", "no_inset", "lens", "map", "shape", "filter")  # ratio and alpha: --ratios and --alphas


def add_parser(sub):
    from ..sweep import options as sweep_options
    from ..temporal.options import add_motion_arguments

    s = sub.add_parser("sweep", help="(method x) ratio x alpha grid: time and quality against full resolution "
                                      "(CSV, JSON, plots, iso-quality)")
    add_frame_arguments(s, SWEEP_FOVEATION)  # its `scene`: a comma-separated list, 'builtin' the built-in room
    s.add_argument("--ratios", default="0.5,0.25,0.1", help="comma-separated ratios (default 0.5,0.25,0.1)")
    s.add_argument("--alphas", help="comma-separated alphas >= 1 or 'mar' (default 1,2,4; with --methods mar)")
    s.add_argument("--blur-off-too", action="store_true", help="also measure every setting with the blur off (0)")
    s.add_argument("--out", default="sweep",
                   help="output folder (default ./sweep): sweep.csv, sweep.json, rows.parquet, plots; replaced whole")
    s.add_argument("--frames", type=int, default=10, help="timed frames per setting (default 10)")
    s.add_argument("--warmup", type=int, default=2, help="warm-up frames per setting (default 2)")
    s.add_argument("--ref-spp", type=int, default=None,
                   help="--shading path: samples per pixel of the converged full-resolution reference every frame "
                        "is scored against (default 256; 1: the 1-spp full frame itself); the motion sweep's is --gt-spp")
    s.add_argument("--history", type=int, default=0,
                   help="frames drawn at the gaze, from an empty history, before each scored frame: the warm-up "
                        "of what accumulates over frames, e.g. a temporal denoiser (default 0: a single frame)")
    s.add_argument("--fovea-deg", type=float, default=5.0, help="fovea radius in degrees for the fovea PSNR/SSIM (default 5)")
    s.add_argument("--bins", type=int, default=20, help="eccentricity bins for error vs eccentricity (default 20)")
    s.add_argument("--metrics", help="comma-separated psnr,ssim,flip,jod (default: every installed one; psnr, ssim always)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_motion_arguments(s)
    sweep_options.add_method_arguments(s)
    c = s.add_argument_group("cluster (pip install 'fovray[cluster]')")
    c.add_argument("--scheduler", help="run the tasks on the Dask cluster at this address, tcp://HOST:PORT")
    c.add_argument("--workers", type=int, help="run the tasks on a local Dask cluster of N processes")
    c.add_argument("--gpus", help="run the tasks on a local Dask cluster of one worker per GPU: 'all' or N "
                   "(the first N of CUDA_VISIBLE_DEVICES or the driver's list), each pinned to its own")
    c.add_argument("--resume", action="store_true", help="skip the tasks an interrupted run of this sweep finished")
    c.add_argument("--retries", type=int, default=2, help="reruns of a task that fails on a worker (default 2)")
    c.add_argument("--connect-timeout", type=float, default=10.0, help="seconds to reach the scheduler (default 10)")
    return s


def run(args) -> int:
    return run_motion(args) if args.motion is not None else run_still(args)


def run_motion(args) -> int:
    """`fovray sweep --motion PATH`: each ratio, TAA on and off, as a clip against a supersampled
    ground-truth clip of the same head path and gaze (one scene, in this process)."""
    from ..options import check_not_input, load_scene_from_options, path_option, protected_inputs, renderer_from_options
    from ..sweep import parse_ratios
    from ..temporal import format_table, write_motion_sweep
    from ..temporal.options import check_motion_args, motion_sweep_from_args

    if (args.scheduler is not None or args.workers is not None or args.gpus is not None or args.resume
            or args.methods or args.iso_targets):
        raise FovrayError("--motion is not usable with --scheduler, --workers, --gpus, --resume, --methods or --iso-targets: "
                          "allowed in-process, over --ratios")
    if args.ref_spp is not None or args.history:
        flag = f"--ref-spp {args.ref_spp}" if args.ref_spp is not None else f"--history {args.history}"
        raise FovrayError(f"{flag} is not usable with --motion: allowed without it (the motion sweep's reference "
                          "is --gt-spp samples per pixel, and every clip starts from an empty history)")
    ratios = parse_ratios(args.ratios)
    check_motion_args(args)
    motion_out = path_option(args.motion_out, "--motion-out")
    out = Path(motion_out) if motion_out is not None else Path(args.out) / "motion"
    scene = load_scene_from_options(args)
    protect = protected_inputs(scene, args)
    check_not_input([out / "motion_sweep.csv", out / "motion_sweep.json"], protect)
    r = renderer_from_options(args, scene, notice(args))
    result = motion_sweep_from_args(args, scene, r, ratios, progress=not (args.no_progress or args.quiet))
    if args.motion_out is None and not out.parent.exists() and out.parent.parent.is_dir():
        out.parent.mkdir()  # --out itself, which holds motion/, made once there is something to write
    written = write_motion_sweep(result, out, protect=protect)
    print(format_table(result))
    say(args, f"fovray: wrote {', '.join(str(p) for p in written)}")
    return 0


def run_still(args) -> int:
    from .. import sweep
    from ..interrupts import handled
    from ..options import (bounces_from_options, camera_from_options, check_not_input, denoise_from_options,
                           denoise_settings_from_options, display_from_options, display_size, edge_samples_from_options,
                           foveation_from_options)
    from ..options import gaze_from_options, parse_tile, preset_size_notice, probe_folder, protected_inputs
    from ..render.device_scene import check_scene_settings
    from ..scene import load_scene
    from ..sweep.tasks import check_sampling, check_task_numbers
    from ..temporal.options import check_no_motion_options

    check_no_motion_options(args)
    check_task_numbers(args.frames, args.warmup, args.fovea_deg, args.bins)  # before any notice
    ratios = sweep.parse_ratios(args.ratios)
    metrics = sweep.parse_metrics(args.metrics) if args.metrics is not None else None
    methods, alphas, targets = sweep.method_axis_from_args(args, metrics)  # targets None: no iso table
    fov, tile = foveation_from_options(args), parse_tile(args.tile)
    fov.validate()
    check_renderer_options(args)
    check_sampling(args.ref_spp, args.history, args.shading)
    if edge_samples_from_options(args):  # the grid's workers build their renderers from a RendererSpec, which has none
        raise FovrayError(f"--edge-samples {args.edge_samples} is not usable with a still sweep: allowed 0 "
                          "(`fovray sweep --motion`, render, bench, video and view take it)")
    width, height, vfov = display_size(args, None)  # its notice once every option is checked
    head = camera_from_options(args)  # kept as data (position, target, up) so that workers rebuild the pose
    display, denoise, bounces = display_from_options(args), denoise_from_options(args), bounces_from_options(args)
    specs, gazes, fixates, scenes, protect = [], [], [], {}, []
    for name in sweep.parse_scenes(args.scene):
        scene = scenes[name] = load_scene(None if name == sweep.BUILTIN else name)
        check_scene_settings(scene, args.bvh, None)  # the workers' Renderers would say it after the notices
        gaze, fixate = gaze_from_options(args, scene)
        specs.append(sweep.RendererSpec(scene=name, width=width, height=height, preset=args.preset,
                                        vfov_deg=vfov, ipd=args.ipd, device=args.device, bvh=args.bvh,
                                        tile=tile, foveation=fov, head=head, display=display,
                                        shading=args.shading, bounces=bounces, denoise=denoise,
                                        denoise_settings=denoise_settings_from_options(args)))
        gazes.append(gaze)
        fixates.append(fixate)
        protect += list(protected_inputs(scene, args))
    settings = sweep.sweep_settings(ratios, alphas, blur=args.blur, blur_off_too=args.blur_off_too, methods=methods)
    check_not_input(sweep.output_paths(args.out, iso=targets is not None), protect)
    sweep.check_out_dir(args.out, protect=protect)  # before any rendering
    if Path(args.out).parent.is_dir():
        probe_folder(Path(args.out).parent, args.out)  # named by --out, not by its .partial sibling
    preset_size_notice(args, notice(args))
    done, parts = [0], None
    try:
        with sweep.connect(args.scheduler, args.workers, timeout=args.connect_timeout,
                           gpu=any(s.wants_gpu for s in specs), gpus=args.gpus) as client:
            parts = sweep.prepare_out(args.out, protect=protect, resume=args.resume)
            result = sweep.run_sweep(specs, settings, gaze=gazes, fixate=fixates, frames=args.frames,
                                     warmup=args.warmup, fovea_deg=args.fovea_deg, bins=args.bins, metrics=metrics,
                                     progress=not (args.no_progress or args.quiet), notice=notice(args) or None,
                                     client=client, parts=parts,
                                     resume=args.resume, retries=args.retries,
                                     scenes=scenes if client is None else None,
                                     ref_spp=args.ref_spp, history=args.history,
                                     on_done=lambda task: done.__setitem__(0, done[0] + 1))
        result["iso"] = None if targets is None else sweep.iso_table(result, targets)
        written = sweep.write_sweep(result, args.out, protect=protect, parts=parts)
    except KeyboardInterrupt:
        handled()
        kept = f"; the {done[0]} tasks it finished are kept: rerun with --resume" if parts is not None and done[0] else ""
        print(f"fovray: interrupted{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(sweep.format_table(result) + ("" if targets is None else "\n\n" + sweep.format_iso(result["iso"])))
    say(args, f"fovray: wrote {', '.join(str(p) for p in written)}")
    return 0


def check_renderer_options(args) -> None:
    """What each task's Renderer would refuse, said here: before any notice and any task."""
    from ..display.camera import check_resolution
    from ..render.settings import number

    if args.spp != 1:
        raise FovrayError(f"spp {args.spp} is not usable in a sweep: allowed 1 (each setting is measured against "
                          "the full-resolution frame; in path mode --ref-spp sets the reference's samples)")
    if args.history and args.shading != "path":  # nothing accumulates: the frames before would change nothing
        raise FovrayError(f"--history {args.history} is not usable with --shading direct: allowed with --shading path "
                          "(a direct frame draws nothing from the frames before it)")
    if args.ipd is not None:
        number(args.ipd, "ipd (m)", 0.0, 0.5)
    check_resolution(8 if args.width is None else args.width, 8)
    check_resolution(8, 8 if args.height is None else args.height)
    if not re.fullmatch(r"auto|cpu|cuda(:\d+)?", args.device):  # whether it exists: where the tasks run
        raise FovrayError(f"device {args.device!r} is unknown: allowed auto, cpu, cuda, cuda:N")
