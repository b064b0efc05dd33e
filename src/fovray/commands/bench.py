"""`fovray bench`: full resolution against foveated settings in one run (fovray.bench measures;
this module picks the size and frames on the CPU, and prints)."""

from __future__ import annotations

import argparse
import json
import time

from ..errors import FovrayError
from ..options import add_frame_arguments
from .parsing import notice, say

BENCH_FOVEATION = ("ratio", "alpha", "blur", "no_inset", "lens", "map", "shape", "filter")  # full and buffer: per row
CPU_BENCH_WIDTH = 192  # per eye, when bench picks the size on the CPU
BENCH_BUDGET_S = 60.0  # what bench aims at on the CPU when it picks size and frames

EPILOG = """columns:
  passes     median ms of each pass over the profiled frames (synchronised after every pass)
  = passes   their sum: the profiled frame, pass by pass
  frame ms   frames replayed back to back, divided by their number (what a frame budget is compared with);
             no synchronisation between passes, so on the CPU it can be below the passes' sum
  rays       primary rays traced over the full-resolution frame's (below the ratio where texels fall
             off the display or under the foveal inset)
  speedup    full-resolution frame ms over this row's
  ideal      1 / ratio: the speedup if time followed the buffer's texel count
  share      speedup / ideal
  uniform    (--uniform) the row's uniform twin: a full-resolution frame of the display scaled to the
             rays the row traced, same field of view, hidden area and settings; its frame ms
  overhead   (--uniform) the row's frame ms over its twin's (1.00: foveation costs only its rays)
  diagnosis  (--diagnose, implies --uniform) the gap to the twin by cause: (a) sparse rays, (b)
             display-sized passes, (c) latency floor (docs/bench.md)"""
SOURCES = ("passes: median of {n} profiled frame(s), synchronised after every pass (= passes: their sum); "
           "frame ms: {frames} frames back to back")


def add_parser(sub):
    b = sub.add_parser("bench", help="time full resolution against foveated settings in one run",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_frame_arguments(b, BENCH_FOVEATION)
    b.add_argument("--frames", type=int,
                   help="frames per setting (default 50; on the CPU, as many as fit about a minute)")
    b.add_argument("--warmup", type=int, default=5, help="warm-up frames per setting (default 5)")
    b.add_argument("--ratios", help="comma-separated foveated ratios to time (default: --ratio, else 0.25)")
    b.add_argument("--json", action="store_true", help="machine-readable output")
    b.add_argument("--uniform", action="store_true",
                   help="also time each foveated row's uniform twin: the display scaled to the same primary rays")
    b.add_argument("--diagnose", action="store_true",
                   help="--uniform, and say which cause takes the gap to the twin (sparse rays, display-sized "
                        "passes, latency floor)")
    b.add_argument("--peers", action="store_true",
                   help="also trace the full-resolution rays with Embree (embreex) and Mitsuba 3, if installed")
    return b


def bench_frames(r, n_settings: int, warmup: int, gaze, fixate) -> tuple[int, float]:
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


def run(args) -> int:
    from ..bench import add_uniform_twins, bench_settings, default_settings
    from ..options import gaze_from_options, load_scene_from_options, renderer_from_options
    from ..progress import Progress
    from ..render.device import device_info, select_device
    from ..sweep import parse_ratios

    if args.frames is not None and not 1 <= args.frames <= 10000:
        raise FovrayError(f"frames {args.frames} is out of range: allowed 1..10000")
    if not 0 <= args.warmup <= 1000:
        raise FovrayError(f"warmup {args.warmup} is out of range: allowed 0..1000 frames")
    if args.ratios is not None and args.ratio is not None:
        raise FovrayError(f"ratio {args.ratio:g} is not usable with --ratios: allowed one of the two")
    ratios = parse_ratios(args.ratios) if args.ratios is not None else None
    twins = args.uniform or args.diagnose
    if twins and args.spp != 1:
        raise FovrayError(f"spp {args.spp} is not usable with --{'diagnose' if args.diagnose else 'uniform'}: "
                          "allowed --spp 1 (a twin is timed against a headset's frame)")
    if twins and args.peers:
        raise FovrayError("--peers is not usable with --uniform or --diagnose: allowed one of the two per run "
                          "(each builds its own renderers)")
    scene = load_scene_from_options(args)
    gaze, fixate = gaze_from_options(args, scene)
    device = select_device(args.device, notice=None)  # the size a CPU bench picks; the Renderer says it
    picked = device == "cpu" and args.width is None and args.height is None
    if picked:
        args.width = CPU_BENCH_WIDTH
    r = renderer_from_options(args, scene, notice(args))
    settings = default_settings(r.foveation, ratios)
    frames = args.frames
    if frames is None and device == "cpu":
        frames, estimate = bench_frames(r, len(settings), args.warmup, gaze, fixate)
        say(args, f"fovray: bench on the CPU: {r.width}x{r.height} per eye, {frames} frames per setting, "
                  f"{len(settings)} settings, about {estimate:.0f} s (--width/--height/--frames choose)")
    elif picked:
        say(args, f"fovray: bench on the CPU: {r.width}x{r.height} per eye (--width/--height choose)")
    frames = 50 if frames is None else frames
    progress = Progress(len(settings), "bench", "setting", enabled=not args.quiet)
    try:
        rows = bench_settings(r, progress.wrap(settings), frames=frames, warmup=args.warmup, gaze=gaze,
                              fixate=fixate)
    finally:
        progress.close()
    if twins:
        progress = Progress(len(settings), "uniform twins", "setting", enabled=not args.quiet)
        try:
            add_uniform_twins(r, rows, progress.wrap(settings), frames, args.warmup, gaze, fixate)
        finally:
            progress.close()
    if args.diagnose:
        from ..bench_diagnosis import diagnose

        diagnose(r, rows, settings, frames, args.warmup, gaze, fixate)
    header = {"scene": scene.name, "triangles": scene.triangle_count, "display": f"2x{r.width}x{r.height}",
              "preset": r.preset, "vfov_deg": r.vfov_deg, "device": r.device, **device_info(r.device),
              "bvh": r.bvh["builder"], "frames": frames, "shading": r.shading,
              "bounces": r.bounces if r.shading == "path" else None, "spp": 1}
    peers = None
    if args.peers:
        from ..peers import run_peers

        peers = run_peers(r, frames=frames, warmup=args.warmup, gaze=gaze)
    if args.json:
        doc = {"header": header, "bvh": r.bvh, "rows": rows}
        if peers is not None:
            doc["peers"] = peers
        print(json.dumps(doc, indent=1))
    else:
        print(format_table(rows, header))
        if args.diagnose:
            from ..bench_diagnosis import format_diagnosis

            print()
            print(format_diagnosis(rows))
        if peers is not None:
            from ..peers import format_peers

            print()
            print(format_peers(peers, next((row for row in rows if not row["foveated"]), None), r.device))
    return 0


def format_table(rows: list[dict], header: dict) -> str:
    """The rows as a table, with a last line saying where each time comes from."""
    from ..render.frame_passes import PASS_NAMES

    shown = [p for p in PASS_NAMES if any(p in r["passes_ms"] for r in rows)]  # fused or two passes

    def cells(passes):
        return " ".join(f"{passes[p]:{max(8, len(p))}.3f}" if p in passes else f"{'-':>{max(8, len(p))}}" for p in shown)

    twins = any("uniform_ms" in r for r in rows)
    name = f" ({header['device_name']})" if header.get("device_name") else ""
    lines = [
        f"scene {header['scene']} | {header['triangles']} triangles | {header['display']} "
        f"| device {header['device']}{name} | bvh {header['bvh']} | {header['frames']} frames" + _shading_text(header),
        f"{'setting':<12} {'buffer':>11} {'alpha':>5} " + " ".join(f"{p:>8}" for p in shown)
        + f" {'= passes':>9} {'frame ms':>9} {'fps':>7} {'Mrays/s':>8} {'rays':>6} {'speedup':>8} {'ideal':>6} {'share':>6}"
        + (f" {'uniform':>8} {'overhead':>8}" if twins else "")
        + (f" {'budget':>7} {'headroom':>8}" if any(r.get("budget_ms") for r in rows) else ""),
    ]
    for r in rows:
        alpha = "-" if r["alpha"] is None else f"{r['alpha']:.2f}"
        twin = ""
        if twins:
            twin = (f" {r['uniform_ms']:8.3f} {r['overhead']:7.2f}x" if "uniform_ms" in r else f" {'-':>8} {'-':>8}")
        lines.append(
            f"{r['label']:<12} {r['buffer'][0]:>5}x{r['buffer'][1]:<5} {alpha:>5} {cells(r['passes_ms'])} "
            f"{sum(r['passes_ms'].values()):9.3f} {r['frame_ms']:9.3f} "
            f"{r['fps']:7.1f} {r['mrays_per_s']:8.1f} {r.get('ray_fraction', 1):6.3f} {r.get('speedup', 1):7.2f}x {r.get('ideal', 1):6.2f} "
            f"{r.get('share_of_ideal', 1):6.2f}" + twin
            + (f" {r['budget_ms']:7.2f} {r['headroom_ms']:8.2f}" if r.get("budget_ms") else "")
        )
        if "uniform" in r:
            u = r["uniform"]
            lines.append(f"{'  uniform':<12} {u['size'][0]:>5}x{u['size'][1]:<5} {'':>5} {cells(u['passes_ms'])}"
                         f" {u['passes_sum_ms']:9.3f} {u['frame_ms']:9.3f}   its twin: {u['rays']['primary']} primary "
                         f"rays ({u['ray_match']:.3f} of the row's), same field of view and settings")
    lines.append(SOURCES.format(n=max(1, header["frames"] // 2), frames=header["frames"]))
    return "\n".join(lines)


def _shading_text(header: dict) -> str:
    if header.get("shading") == "path":
        return f" | shading path, {header['bounces']} bounces, 1 spp"
    return " | shading direct" if "shading" in header else ""
