"""`fovray` command line: a thin layer over the Python API and options.py.

Bad input, an output that cannot be written, or Ctrl-C -> one line on stderr and exit 2 (130 for
Ctrl-C), never a traceback; any other exception is a bug and shows one. Each command takes only the
options it uses: the rest are refused, in one line, before any work.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time

from .errors import FovrayError
from .options import add_common_arguments, add_frame_arguments, import_libraries

EXIT_BAD_INPUT, EXIT_INTERRUPTED = 2, 130
BENCH_FOVEATION = ("ratio", "alpha", "blur", "no_inset", "lens", "map", "shape", "filter")  # full and buffer: bench sets them per row
SWEEP_FOVEATION = ("blur", "no_inset", "lens", "map", "shape", "filter")  # ratio and alpha: --ratios and --alphas
CPU_BENCH_WIDTH = 192  # per eye, when bench picks the size on the CPU
BENCH_BUDGET_S = 60.0  # what bench aims at on the CPU when it picks size and frames
SLOW_FRAME_MS = 10000.0  # a first frame longer than this: say that the timed one follows


class _Parser(argparse.ArgumentParser):
    """argparse, but its errors are one line (no usage block) and the exit status is 2, and no
    abbreviated options (`--ratio` must not silently mean `--ratios`)."""

    def __init__(self, *a, **kw):
        kw.setdefault("allow_abbrev", False)
        super().__init__(*a, **kw)

    def error(self, message):
        print(f"fovray: error: {message} (see `{self.prog} --help`)", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


# ---------------------------------------------------------------------------------------------
# Options
# ---------------------------------------------------------------------------------------------


def _value_options(parser) -> set[str]:
    """Option strings that take a value, in every sub-command."""
    out = set()
    for action in parser._actions:  # argparse has no public walk of its actions
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out |= _value_options(sub)
        elif action.option_strings and action.nargs is None:
            out.update(action.option_strings)
    return out


_NEGATIVE = re.compile(r"-\.?\d")


def join_negative_values(argv: list[str], value_options: set[str]) -> list[str]:
    """['--fixate', '-1.1,0.5,-1.2'] -> ['--fixate=-1.1,0.5,-1.2']: argparse takes a value that
    starts with '-' and is not a plain number for an option, so it never reaches our parsing."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            return out + argv[i:]
        if a in value_options and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _notice(args):
    return None if getattr(args, "quiet", False) else sys.stderr


def _say(args, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr)


# ---------------------------------------------------------------------------------------------
# render
# ---------------------------------------------------------------------------------------------


def mar_message(fov: dict) -> str | None:
    """The MAR fit in words, only where it changes what the user sees (the model is not met)."""
    mar = fov.get("mar")
    if not mar or mar["violation"] <= 1.0:
        return None
    if mar["min_ratio"] >= 1.0:
        return ("fovray: at this size no ratio below 1 meets the acuity model; the periphery will look "
                "coarser than the eye resolves (a headset's full size, e.g. --preset quest3 alone, meets it)")
    return (f"fovray: at ratio {fov['ratio']:.3g} the periphery will look coarser than the eye resolves; "
            f"--ratio {mar['min_ratio']:.2g} or more meets the acuity model at this size")


def _timed_first_frame(r, gaze, fixate) -> float:
    """Wall time of the first frame: kernel compilation (or cache loads) and first-use costs."""
    import warp as wp

    t0 = time.perf_counter()
    r.render(gaze=gaze, fixate=fixate)
    wp.synchronize_device(r.device)
    return (time.perf_counter() - t0) * 1e3


def _render_with_progress(r, args, gaze, fixate):
    """The timed frame; a converged path-traced reference (--spp N) shows its samples' progress."""
    if r.shading != "path" or args.spp <= 1:
        return r.render(gaze=gaze, fixate=fixate, profile=True)
    import warp as wp

    from .progress import Progress

    progress = Progress(args.spp, "render", "sample", enabled=not args.quiet)
    try:  # a launched sample is not a finished one: each step waits for its sample
        return r.render(gaze=gaze, fixate=fixate, profile=True,
                        on_sample=lambda: (wp.synchronize_device(r.device), progress.step()))
    finally:
        progress.close()


def cmd_render(args) -> int:
    from .aov_files import aovs_sidecar, check_aovs, check_format, frame_paths, write_frame
    from .options import (
        check_not_input,
        check_writable_file,
        gaze_from_options,
        load_scene_from_options,
        protected_inputs,
        renderer_from_options,
    )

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
    r = renderer_from_options(args, scene, _notice(args))
    first_ms = _timed_first_frame(r, gaze, fixate)
    if first_ms > SLOW_FRAME_MS:  # long work says what is left
        _say(args, f"fovray: the first frame took {first_ms / 1e3:.0f} s; the timed frame takes about as long "
                   "again" + (" (a smaller --width is faster on the CPU)" if not r.is_cuda else ""))
    frame = _render_with_progress(r, args, gaze, fixate)  # warm: the steady frame time
    frame_ms = frame.timings_ms["frame"]
    fov = frame.sidecar()["foveation"]
    message = mar_message(fov)
    if message:
        _say(args, message)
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


# ---------------------------------------------------------------------------------------------
# bench
# ---------------------------------------------------------------------------------------------


def _bench_frames(r, n_settings: int, warmup: int, gaze, fixate) -> tuple[int, float]:
    """Frames per setting that keep a CPU bench near BENCH_BUDGET_S, from one timed full frame;
    and the estimate in seconds. Each setting renders 1 + warmup + frames / 2 + frames frames."""
    from dataclasses import replace

    with r.settings(foveation=replace(r.foveation, enabled=False)):
        r.render(gaze=gaze, fixate=fixate)  # compiles
        t0 = time.perf_counter()
        r.render(gaze=gaze, fixate=fixate)
        frame_s = time.perf_counter() - t0
    per_frame = n_settings * frame_s  # foveated settings cost less: an upper bound
    frames = int((BENCH_BUDGET_S / max(per_frame, 1e-6) - 1 - warmup) / 1.5)
    frames = max(2, min(50, frames))
    return frames, per_frame * (1 + warmup + 1.5 * frames)


def cmd_bench(args) -> int:
    from .bench import bench_settings, default_settings, format_table, uniform_equivalent
    from .options import gaze_from_options, load_scene_from_options, renderer_from_options
    from .render.device import select_device
    from .progress import Progress
    from .sweep import parse_ratios

    if args.frames is not None and not 1 <= args.frames <= 10000:
        raise FovrayError(f"frames {args.frames} is out of range: allowed 1..10000")
    if not 0 <= args.warmup <= 1000:
        raise FovrayError(f"warmup {args.warmup} is out of range: allowed 0..1000 frames")
    if args.ratios and args.ratio is not None:
        raise FovrayError(f"ratio {args.ratio:g} is not usable with --ratios: allowed one of the two")
    ratios = parse_ratios(args.ratios) if args.ratios else None
    scene = load_scene_from_options(args)
    gaze, fixate = gaze_from_options(args, scene)
    device = select_device(args.device, notice=None)  # the size a CPU bench picks; the Renderer says it
    picked = device == "cpu" and args.width is None and args.height is None
    if picked:
        args.width = CPU_BENCH_WIDTH
    r = renderer_from_options(args, scene, _notice(args))
    settings = default_settings(r.foveation, ratios)
    frames = args.frames
    if frames is None and device == "cpu":
        frames, estimate = _bench_frames(r, len(settings), args.warmup, gaze, fixate)
        _say(args, f"fovray: bench on the CPU: {r.width}x{r.height} per eye, {frames} frames per setting, "
                   f"{len(settings)} settings, about {estimate:.0f} s (--width/--height/--frames choose)")
    elif picked:
        _say(args, f"fovray: bench on the CPU: {r.width}x{r.height} per eye (--width/--height choose)")
    frames = 50 if frames is None else frames
    progress = Progress(len(settings), "bench", "setting", enabled=not args.quiet)
    try:
        rows = bench_settings(r, progress.wrap(settings), frames=frames, warmup=args.warmup, gaze=gaze,
                              fixate=fixate)
    finally:
        progress.close()
    if args.diagnose:
        uniform_equivalent(r, rows, frames, args.warmup)
    header = {"scene": scene.name, "triangles": scene.triangle_count, "display": f"2x{r.width}x{r.height}",
              "device": r.device, "bvh": r.bvh["builder"], "frames": frames}
    peers = None
    if args.peers:
        from .peers import run_peers

        peers = run_peers(r, frames=frames, warmup=args.warmup, gaze=gaze)
    if args.json:
        doc = {"header": header, "bvh": r.bvh, "rows": rows}
        if peers is not None:
            doc["peers"] = peers
        print(json.dumps(doc, indent=1))
    else:
        print(format_table(rows, header))
        if peers is not None:
            from .peers import format_peers

            print()
            print(format_peers(peers, next((row for row in rows if not row["foveated"]), None), r.device))
    return 0


BENCH_EPILOG = """columns:
  passes     median ms of each pass over the profiled frames (synchronised between passes)
  frame ms   frames replayed back to back, divided by their number (what a frame budget is compared with)
  rays       primary rays traced over the full-resolution frame's (below the ratio where texels fall
             off the display or under the foveal inset)
  speedup    full-resolution frame ms over this row's
  ideal      1 / ratio: the speedup if time followed the buffer's texel count
  share      speedup / ideal"""


# ---------------------------------------------------------------------------------------------
# sweep, view, scenes
# ---------------------------------------------------------------------------------------------


def cmd_motion_sweep(args) -> int:
    """`fovray sweep --motion PATH`: each ratio, TAA on and off, as a clip against a supersampled
    ground-truth clip of the same head path and gaze (one scene, in this process)."""
    from pathlib import Path

    from .options import check_not_input, load_scene_from_options, protected_inputs, renderer_from_options
    from .sweep import parse_ratios
    from .temporal import format_table, write_motion_sweep
    from .temporal.options import check_motion_args, motion_sweep_from_args

    if args.scheduler is not None or args.workers is not None or args.resume or args.methods or args.iso_targets:
        raise FovrayError("--motion is not usable with --scheduler, --workers, --resume, --methods or --iso-targets: "
                          "allowed in-process, over --ratios")
    ratios = parse_ratios(args.ratios)
    check_motion_args(args)
    out = Path(args.motion_out) if args.motion_out else Path(args.out) / "motion"
    scene = load_scene_from_options(args)
    protect = protected_inputs(scene, args)
    check_not_input([out / "motion_sweep.csv", out / "motion_sweep.json"], protect)
    r = renderer_from_options(args, scene, _notice(args))
    result = motion_sweep_from_args(args, scene, r, ratios, progress=not (args.no_progress or args.quiet))
    if not args.motion_out and not out.parent.exists() and out.parent.parent.is_dir():
        out.parent.mkdir()  # --out itself, which holds motion/, made once there is something to write
    written = write_motion_sweep(result, out, protect=protect)
    print(format_table(result))
    _say(args, f"fovray: wrote {', '.join(str(p) for p in written)}")
    return 0


def cmd_sweep(args) -> int:
    if args.motion:
        return cmd_motion_sweep(args)
    from .temporal.options import check_no_motion_options

    check_no_motion_options(args)
    from . import sweep
    from .options import camera_from_options, check_not_input, display_size, foveation_from_options
    from .options import gaze_from_options, parse_tile, protected_inputs
    from .scene import load_scene

    ratios, metrics = sweep.parse_ratios(args.ratios), sweep.parse_metrics(args.metrics) if args.metrics else None
    methods, alphas, targets = sweep.method_axis_from_args(args, metrics)  # targets None: no iso table
    fov, tile = foveation_from_options(args), parse_tile(args.tile)
    fov.validate()
    width, height, vfov = display_size(args, _notice(args))
    head = camera_from_options(args)  # kept as data (position, target, up) so that workers rebuild the pose
    specs, gazes, fixates, scenes, protect = [], [], [], {}, []
    for name in sweep.parse_scenes(args.scene):
        scene = scenes[name] = load_scene(None if name == sweep.BUILTIN else name)
        gaze, fixate = gaze_from_options(args, scene)
        specs.append(sweep.RendererSpec(scene=name, width=width, height=height, preset=args.preset,
                                        vfov_deg=vfov, ipd=args.ipd, device=args.device, bvh=args.bvh,
                                        tile=tile, foveation=fov, head=head, shading=args.shading,
                                        bounces=args.bounces))
        gazes.append(gaze)
        fixates.append(fixate)
        protect += list(protected_inputs(scene, args))
    settings = sweep.sweep_settings(ratios, alphas, blur=args.blur, blur_off_too=args.blur_off_too, methods=methods)
    check_not_input(sweep.output_paths(args.out, iso=targets is not None), protect)
    sweep.check_out_dir(args.out, protect=protect)  # before any rendering
    done, parts = [0], None
    try:
        with sweep.connect(args.scheduler, args.workers, timeout=args.connect_timeout,
                           gpu=any(s.wants_gpu for s in specs)) as client:
            parts = sweep.prepare_out(args.out, protect=protect, resume=args.resume)
            result = sweep.run_sweep(specs, settings, gaze=gazes, fixate=fixates, frames=args.frames,
                                     warmup=args.warmup, fovea_deg=args.fovea_deg, bins=args.bins, metrics=metrics,
                                     progress=not (args.no_progress or args.quiet), client=client, parts=parts,
                                     resume=args.resume, retries=args.retries,
                                     scenes=scenes if client is None else None,
                                     on_done=lambda task: done.__setitem__(0, done[0] + 1))
        result["iso"] = None if targets is None else sweep.iso_table(result, targets)
        written = sweep.write_sweep(result, args.out, protect=protect, parts=parts)
    except KeyboardInterrupt:
        kept = f"; the {done[0]} tasks it finished are kept: rerun with --resume" if parts is not None and done[0] else ""
        print(f"fovray: interrupted{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(sweep.format_table(result) + ("" if targets is None else "\n\n" + sweep.format_iso(result["iso"])))
    _say(args, f"fovray: wrote {', '.join(str(p) for p in written)}")
    return 0


def cmd_scenes(args) -> int:
    from .scenes_list import default_scenes_dir, format_scenes, list_scenes

    folder = args.dir if args.dir is not None else default_scenes_dir()
    if folder is None:
        raise FovrayError("no scenes folder: ../shared/scenes is not beside this folder or the repository; "
                          "give one (fovray scenes DIR); `fovray render` alone renders the built-in room")
    rows = list_scenes(folder)
    print(json.dumps(rows, indent=1) if args.json else format_scenes(rows, folder))
    return 0


# ---------------------------------------------------------------------------------------------
# Parser and entry point
# ---------------------------------------------------------------------------------------------


def _add_render_parser(sub) -> None:
    p = sub.add_parser("render", help="render one stereo frame to PNG + JSON sidecar (+ AOVs)")
    add_frame_arguments(p)
    p.add_argument("--out", default="fovray.png", help="output PNG (default fovray.png); sidecar beside it")
    p.add_argument("--aov", help="also write AOVs: depth,normal,albedo,position,material,color")
    p.add_argument("--aov-format", default="npy", choices=("npy", "exr"),
                   help="npy: one array per AOV; exr: one multi-channel OpenEXR per frame (R,G,B linear colour, "
                        "Z depth, normal.X/Y/Z, ...), needs pip install 'fovray[exr]' (default npy)")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    p.set_defaults(func=cmd_render)


def _add_bench_parser(sub) -> None:
    b = sub.add_parser("bench", help="time full resolution against foveated settings in one run",
                       epilog=BENCH_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_frame_arguments(b, BENCH_FOVEATION)
    b.add_argument("--frames", type=int,
                   help="frames per setting (default 50; on the CPU, as many as fit about a minute)")
    b.add_argument("--warmup", type=int, default=5, help="warm-up frames per setting (default 5)")
    b.add_argument("--ratios", help="comma-separated foveated ratios to time (default: --ratio, else 0.25)")
    b.add_argument("--json", action="store_true", help="machine-readable output")
    b.add_argument("--diagnose", action="store_true",
                   help="also time uniform full-resolution frames with each foveated setting's ray count")
    b.add_argument("--peers", action="store_true",
                   help="also trace the full-resolution rays with Embree (embreex) and Mitsuba 3, if installed")
    b.set_defaults(func=cmd_bench)


def _add_sweep_parser(sub) -> None:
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
    s.add_argument("--fovea-deg", type=float, default=5.0, help="fovea radius in degrees for the fovea PSNR/SSIM (default 5)")
    s.add_argument("--bins", type=int, default=20, help="eccentricity bins for error vs eccentricity (default 20)")
    s.add_argument("--metrics", help="comma-separated psnr,ssim,flip,jod (default: every installed one; psnr, ssim always)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    from .sweep import options as sweep_options
    from .temporal.options import add_motion_arguments

    add_motion_arguments(s)
    sweep_options.add_method_arguments(s)
    c = s.add_argument_group("cluster (pip install 'fovray[cluster]')")
    c.add_argument("--scheduler", help="run the tasks on the Dask cluster at this address, tcp://HOST:PORT")
    c.add_argument("--workers", type=int, help="run the tasks on a local Dask cluster of N processes")
    c.add_argument("--resume", action="store_true", help="skip the tasks an interrupted run of this sweep finished")
    c.add_argument("--retries", type=int, default=2, help="reruns of a task that fails on a worker (default 2)")
    c.add_argument("--connect-timeout", type=float, default=10.0, help="seconds to reach the scheduler (default 10)")
    s.set_defaults(func=cmd_sweep)


def _add_scenes_parser(sub) -> None:
    s = sub.add_parser("scenes", help="list the scenes in a folder (default ../shared/scenes)")
    s.add_argument("dir", nargs="?", default=None, help="folder of scenes (default ../shared/scenes if present)")
    s.add_argument("--json", action="store_true", help="machine-readable output")
    add_common_arguments(s)
    s.set_defaults(func=cmd_scenes)


def versions_line() -> str:
    """What a bug report needs first; read from the installed metadata, so Warp is not imported."""
    from importlib.metadata import PackageNotFoundError, version

    from ._version import __version__

    try:
        warp = version("warp-lang")
    except PackageNotFoundError:
        warp = "not installed"
    return f"fovray {__version__} (warp-lang {warp}, Python {sys.version.split()[0]})"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fovray", description="Foveated stereo ray tracing for VR (NVIDIA Warp)")
    parser.add_argument("--version", action="version", version=versions_line(),
                        help="print fovray's, Warp's and Python's versions and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_render_parser(sub)
    _add_bench_parser(sub)
    _add_sweep_parser(sub)
    from .video import add_video_parser
    from .viewer.app import add_view_parser

    add_view_parser(sub)
    _add_scenes_parser(sub)

    add_video_parser(sub)
    return parser


def parse_args(argv=None) -> argparse.Namespace:
    parser = build_parser()
    argv = join_negative_values(list(sys.argv[1:] if argv is None else argv), _value_options(parser))
    args, extra = parser.parse_known_args(argv)
    if extra:
        unknown = next((a for a in extra if a.startswith("-")), extra[0])
        print(f"fovray: error: {args.command} does not use {unknown.split('=')[0]!r}: allowed the options in "
              f"`fovray {args.command} --help`", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)
    return args


def main(argv=None) -> int:
    from .interrupts import install

    install()
    try:
        args = parse_args(argv)
        import_libraries()
        if args.command != "view":  # the viewer starts Warp itself, after its display check
            from .render.device import init_warp

            init_warp(silence_native=True)  # Warp's native no-driver warning: fovray says it in one line
        return args.func(args)
    except BrokenPipeError:  # `fovray ... | head`: the reader has gone, nothing left to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except SystemExit as exc:  # argparse: --help (0) or a bad option (2, already said)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    except FovrayError as exc:
        print(f"fovray: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output that failed late (disk full, permissions changed mid-run)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"fovray: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("fovray: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
