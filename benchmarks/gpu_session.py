"""One GPU lease's work, in priority order, each step under its own time limit.

    python benchmarks/gpu_session.py SCENES_DIR OUT_DIR GROUP[,GROUP...] [SECONDS]
    python benchmarks/gpu_session.py --help          # the groups, one line each

GROUP names what it measures (`--help` lists them: presets, variants, peers, scaling, taa-cuts,
motion-quest3, ...); several, comma-separated, run in that order, each step once. The
environment (card, driver, package versions) is logged first. Every step writes its results
under OUT_DIR as it goes (at most 8 files per call: what the device tool brings back; PACK=FILE
packs OUT_DIR into one tarball after every step), and its output into OUT_DIR/session_<GROUP>.log.
A step that overruns its limit (or what is left of SECONDS, default 570) is stopped and the next
one starts. On the GPU machine, after staging (.device/, see docs/runs/03-h200-defaults.md):
    source .device/part1/setup.sh && WARP_CACHE_PATH=$PWD/.kcache python3 benchmarks/gpu_session.py .scenes $OUT lease
(.kcache: the kernels prebuilt by kernel_cache.py, carried; without it every module compiles.)
SIZE=64x64 FRAMES=2 rehearses it on the CPU (ncu is skipped where it is absent). AB_TREES=NAME,NAME
limits the A/B groups to those staged .ab/ trees. Runs 2 to 6
named their groups by letters (A ... X); docs/runs/ gives each run's group by its name today.
"""

from __future__ import annotations

import argparse
import difflib
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
py = sys.executable


def say(msg: str) -> None:
    print(msg, flush=True)
    log.write(msg + "\n")


def step(name: str, cmd: list[str], limit: float, stdout_file: Path | None = None) -> None:
    left = deadline - time.monotonic()
    if left < 15:
        say(f"## {name}: skipped ({left:.0f} s left)")
        return
    limit = min(limit, left - 5)
    say(f"## {name} (limit {limit:.0f} s): {' '.join(cmd)}")
    t0 = time.monotonic()
    sink = open(stdout_file, "w") if stdout_file else subprocess.PIPE
    p = subprocess.Popen(cmd, stdout=sink, stderr=subprocess.PIPE if stdout_file else subprocess.STDOUT,
                         text=True, start_new_session=True)
    stopped = []

    def stop():
        stopped.append(True)
        os.killpg(p.pid, signal.SIGKILL)

    watchdog = threading.Timer(limit, stop)
    watchdog.start()
    try:
        for ln in (p.stderr if stdout_file else p.stdout):  # echoed as it comes: a cut-off call still shows it
            say("  " + ln.rstrip())
        p.wait()
    finally:
        watchdog.cancel()
        if stdout_file:
            sink.close()
    pack()
    if stopped:
        say(f"## {name}: STOPPED at its limit after {time.monotonic() - t0:.0f} s (results so far are kept)")
    else:
        say(f"## {name}: exit {p.returncode} after {time.monotonic() - t0:.0f} s")


def pack() -> None:
    """PACK=FILE: OUT_DIR as one tarball, rewritten after every step (the device tool brings back
    at most 8 files; a call cut off keeps the last one). Without the sweeps' PNG figures: run 16's
    pack with them was over the tool's size limit and came back not at all."""
    target = os.environ.get("PACK")
    if target:
        tmp = target + ".tmp"
        subprocess.run(["tar", "czf", tmp, "--exclude=*.png", "-C", str(out), "."], check=False)
        os.replace(tmp, target)


def tree_env(src: str) -> list[str]:
    """The command prefix that runs the fovray tree at `src` (an .ab/NAME/src) instead of this one."""
    path = os.pathsep.join((os.environ.get("SITE", "/root/site"), src))  # SITE: where Warp is (setup.sh's)
    return ["env", f"PYTHONPATH={path}"]


def ncu(tag: str, which: str, kernels: str = "trace_gbuffer|shade_lambert", per_frame: int = 2, extra=(),
        source: bool = False, src: str | None = None) -> None:
    """Nsight Compute on `per_frame` kernels of one frame; `source`: also each SASS instruction's
    executions and stalls (the source page), to see where a kernel's issue slots go; `src`: the
    fovray tree to profile (an .ab/NAME/src), else this one."""
    import glob

    exe = shutil.which("ncu") or next(iter(sorted(glob.glob("/opt/nvidia/nsight-compute/*/ncu")
                                                + glob.glob("/usr/local/cuda*/bin/ncu"))), None)
    if exe is None:
        say(f"## ncu {tag}: skipped (no ncu here)")
        return
    warmup = 3
    rep = f"/tmp/ncu_{tag}"
    # --clock-control none: measure the card as found (ncu would otherwise lock its clocks)
    tree = [] if src is None else tree_env(src)
    step(f"ncu {tag}", tree + [exe, "--clock-control", "none", "--kernel-name", f"regex:{kernels}",
                        "--launch-skip", str(per_frame * warmup), "--launch-count", str(per_frame), "--section", "SpeedOfLight",
                        "--section", "Occupancy", "--section", "LaunchStats", "--section", "WarpStateStats",
                        "--section", "SchedulerStats", "--section", "MemoryWorkloadAnalysis",
                        "--section", "MemoryWorkloadAnalysis_Tables", "--section", "ComputeWorkloadAnalysis",
                        "--section", "SourceCounters", "-f", "-o", rep,
                        py, str(HERE / "ncu_trace.py"), scenes, which, str(warmup), *extra], 80)
    if Path(rep + ".ncu-rep").exists():
        for page in ("details", "raw"):
            step(f"ncu {tag} {page} csv", [exe, "--import", rep + ".ncu-rep", "--page", page, "--csv"], 40,
                 stdout_file=out / f"ncu_{tag}_{page}.csv")
        if source:
            step(f"ncu {tag} source csv", [exe, "--import", rep + ".ncu-rep", "--page", "source", "--print-source", "sass",
                                           "--csv"], 40, stdout_file=out / f"ncu_{tag}_source.csv")


batch = str(HERE / "gpu_batch.py")
scenes = ""                 # set by main(): the scenes folder, the output folder, the session's end
out = Path(".")
deadline = 0.0
log = None
TAA_KERNELS = "temporal_aa|resolve_half"


def env() -> None:
    step("environment", [py, "-c", "import shutil, subprocess, warp as wp; wp.init(); import numpy, PIL, trimesh; "
                         "smi = shutil.which('nvidia-smi'); print(subprocess.run([smi], capture_output=True, text=True).stdout[-1500:] if smi else 'no nvidia-smi'); "
                         "print('numpy', numpy.__version__, 'pillow', PIL.__version__, 'trimesh', trimesh.__version__); "
                         "import drjit, mitsuba; print('mitsuba', mitsuba.__version__, 'drjit', drjit.__version__)"], 60)


def gpu_batch(part: str, name: str, limit: float, src: str | None = None) -> None:
    """gpu_batch.py PART into OUT_DIR/NAME.json (src: another fovray tree's, an .ab/NAME/src)."""
    prefix = [] if src is None else tree_env(src)
    step(f"gpu_batch {part}" + (f" ({src})" if src else ""),
         prefix + [py, batch, scenes, str(out / f"{name}.json"), part], limit)


def tree_step(name: str, src: str, part: str = "tiny", limit: float = 100) -> None:
    """The A/B step of one source tree: gpu_batch.py PART into ab_NAME.json (tiny) or
    ab_PART_NAME.json."""
    tag = name if part == "tiny" else f"{part}_{name}"
    step(f"A/B {tag}", tree_env(src) + [py, batch, scenes, str(out / f"ab_{tag}.json"), part], limit)


def staged_trees() -> list[Path]:
    """The staged .ab/NAME/src trees, or only those AB_TREES names (NAME,NAME): one staging can
    then serve groups that need different trees."""
    only = [n for n in os.environ.get("AB_TREES", "").split(",") if n]
    return [t for t in sorted(Path(".ab").glob("*/src")) if t.is_dir() and (not only or t.parent.name in only)]


def trees(part: str = "tiny", limit: float = 100) -> None:
    """This tree, then every staged .ab/NAME/src (`git archive COMMIT src | tar -C .ab/NAME -x`),
    then this tree again: an A/B on one warm machine, each gpu_batch.py PART."""
    tree_step("this", str(HERE.parent / "src"), part, limit)
    for t in staged_trees():
        tree_step(t.parent.name, str(t), part, limit)
    tree_step("this_again", str(HERE.parent / "src"), part, limit)


def accum_identity() -> None:
    """The accumulation's frames bit for bit on the card: benchmarks/accum_digests.py on this tree
    and on each staged .ab/NAME/src (the CPU's digests say nothing of the GPU's bits), each into
    OUT_DIR/accum_digests_NAME.txt; identical files: the same frames."""
    device = "cpu" if os.environ.get("SIZE") else "cuda"
    tests = str(HERE.parent / "tests")
    for name, src in [("this", str(HERE.parent / "src"))] + [(t.parent.name, str(t)) for t in staged_trees()]:
        env = tree_env(src)
        env[-1] += os.pathsep + tests
        step(f"accumulation digests {name}", env + [py, str(HERE / "accum_digests.py"), "--device", device], 120,
             stdout_file=out / f"accum_digests_{name}.txt")


def motion(tag: str, limit: float, *args: str) -> None:
    """`fovray sweep --motion pan` on the living room at Quest 3 size (issue 11's clip: 24 frames, a
    16-spp ground truth, FovVideoVDP on the left eye, on the GPU); SIZE and FRAMES shrink it for a
    rehearsal."""
    size = os.environ.get("SIZE")
    cmd = [py, "-m", "fovray", "sweep", str(Path(scenes) / "modern_living_room_wig42"), "--motion", "pan",
           "--preset", "quest3", "--motion-frames", os.environ.get("FRAMES", "24"), "--gt-spp", "16",
           "--jod-eyes", "left", "--out", str(out / tag), "--no-progress", *args]
    step(f"motion {tag}", cmd + (["--width", size.split("x")[0]] if size else []), limit)


def motion_env() -> None:
    step("environment (motion)", [py, "-c", "import torch, pyfvvdp, scipy, warp as wp; wp.init(); "
                                  "print('torch', torch.__version__, 'cuda', torch.cuda.is_available(), 'scipy', scipy.__version__)"], 60)


def fovray(tag: str, args: list[str], limit: float, stdout: str | None = None, src: str | None = None) -> None:
    """The fovray command line as a user runs it (`python -m fovray ...`), on a shared scene by its
    folder name; SIZE=WxH shrinks it (--width W) for a rehearsal, FRAMES=N its frame count. Its
    stdout (a --json summary) goes to OUT_DIR/stdout; src: another fovray tree's (an .ab/NAME/src)."""
    a = [str(Path(scenes) / x) if x in SCENE_NAMES else x for x in args]
    size, frames = os.environ.get("SIZE"), os.environ.get("FRAMES")
    if size:
        a += ["--width", size.split("x")[0]]
    if frames and a[0] == "bench":
        a += ["--frames", frames, "--warmup", "1"]
    prefix = [] if src is None else tree_env(src)
    step(f"fovray {tag}", prefix + [py, "-m", "fovray", *a], limit, stdout_file=out / stdout if stdout else None)


SCENE_NAMES = ("modern_living_room_wig42", "grey_white_room_wig42", "cornell_box", "spot_cow", "stanford_bunny",
               "utah_teapot")
PRESETS = ("quest3", "quest2", "index", "pico4", "varjo_xr4", "visionpro_class")


def presets_direct() -> None:
    """Every preset at the defaults (direct shading, ratio 0.25) with the uniform twin: one JSON each."""
    for p in PRESETS:
        fovray(f"bench {p}", ["bench", "modern_living_room_wig42", "--preset", p, "--ratios", "0.25,0.1", "--uniform",
                              "--json", "-q"], 90, f"presets_{p}.json")


ALL_SCENES = ("cornell_box", "grey_white_room_wig42", "modern_living_room_wig42", "spot_cow", "stanford_bunny",
              "utah_teapot")


def path_quality() -> None:
    """Issue 30's quality targets: every shared scene at Quest 3 size, foveated + denoised against
    the 256-spp full-resolution reference (JOD, PSNR, FLIP), after 8 frames of history."""
    scenes_arg = ",".join(str(Path(scenes) / s) for s in ALL_SCENES)
    size = os.environ.get("SIZE")
    step("path quality", [py, "-m", "fovray", "sweep", scenes_arg, "--preset", "quest3", "--shading", "path",
                          "--bounces", "2", "--ref-spp", "256" if not size else "4", "--ratios", "0.25,0.1",
                          "--alphas", "mar", "--metrics", "psnr,flip,jod", "--frames", "4", "--warmup", "1",
                          "--history", "8" if not size else "1", "--device", "cuda" if not size else "cpu",
                          "--out", str(out / "path_quality"), "--no-progress"]
         + (["--width", size.split("x")[0]] if size else [])
         # BUFFER_ITERATIONS=N: the log-polar buffer's a-trous passes (docs/path_tracing.md, "Fewer a-trous passes")
         + (["--denoise-buffer-iterations", os.environ["BUFFER_ITERATIONS"]] if os.environ.get("BUFFER_ITERATIONS")
            else [])
         # GAZE=0.2,0.5: the object scenes' objects in the periphery (at their own gaze the buffer holds none)
         + (["--gaze", os.environ["GAZE"]] if os.environ.get("GAZE") else []), 300)


def buffer_passes() -> None:
    """Issue 30: the log-polar buffer's a-trous passes (5 / 4 / 3) scored against one 256-spp
    reference per scene, every shared scene at Quest 3 (benchmarks/buffer_passes_quality.py). Its
    JSON is rewritten after each scene, so a step cut off keeps the scenes done."""
    size = os.environ.get("SIZE")
    step("buffer passes", [py, str(HERE / "buffer_passes_quality.py"), str(out / "buffer_passes_quality.json"),
                           # the rooms first: the largest gap to full (run 16), and a cut-off step keeps them
                           ",".join(str(Path(scenes) / s) for s in sorted(ALL_SCENES, key=lambda s: "wig42" not in s)),
                           "--device", "cuda" if not size else "cpu",
                           # BUFFER_PASSES=default,3: fewer counts, less time a scene
                           "--iterations", os.environ.get("BUFFER_PASSES", "default,4,3")]
         # GAZE=0.2,0.5: the object scenes' objects in the periphery (at their own gaze the buffer holds none)
         + (["--gaze", os.environ["GAZE"]] if os.environ.get("GAZE") else [])
         + (["--width", size.split("x")[0], "--ref-spp", "4", "--history", "1"] if size else []), 420)


def periphery_flicker() -> None:
    """Issue 31's table on every shared scene at Quest 3 size: added flicker per band, no TAA / old
    TAA / the buffer's accumulation / full + TAA (benchmarks/periphery_flicker.py). A step a scene:
    at Quest 3 size one scene's six clips take about 200 s on an H200 (run 18; the error maps are
    numpy on the host), so a call holds two or three; FLICKER_SCENES=a,b picks the next ones, and
    FLICKER_VARIANTS=v1;v2 the variant clips beside the base ones, and FLICKER_NO_BASE=1 them alone."""
    size = os.environ.get("SIZE")
    picked = [s for s in os.environ.get("FLICKER_SCENES", "").split(",") if s] or list(ALL_SCENES)
    # and the accumulation with edge samples read in place (docs/edge_samples.md: 0.61-0.70x of no
    # TAA on the CPU at a quarter of Quest 3); FLICKER_VARIANTS= (empty) leaves it out
    variants = [v for v in os.environ.get("FLICKER_VARIANTS", "edge.samples=4").split(";") if v]
    for scene in picked:
        step(f"periphery flicker {scene}", [py, str(HERE / "periphery_flicker.py"),
                                            str(out / f"periphery_flicker_{scene}.json"), str(Path(scenes) / scene),
                                            "--device", "cuda" if not size else "cpu"]
             + [a for v in variants for a in ("--variant", v)]
             # FLICKER_NO_BASE=1: the variants alone (a room's base clips fill the step at Quest 3 size)
             + (["--no-base"] if os.environ.get("FLICKER_NO_BASE") and variants else [])
             + (["--width", size.split("x")[0], "--frames", os.environ.get("FRAMES", "3")] if size else []), 280)


def path_pan() -> None:
    """Issue 30's quality target in motion: ratio 0.25, denoised, along `pan` against a 256-spp
    ground truth (JOD of the left eye), the living room and the grey room at Quest 3 size. 12
    frames: 30 against 256 spp outran the step's 280 s on an H200, on both rooms (run 18); 12 took
    202 s and 260 s on an H100 (run 21). PATH_PAN_SCENES=a,b picks other scenes (ALL_SCENES)."""
    size = os.environ.get("SIZE")
    picked = [s for s in os.environ.get("PATH_PAN_SCENES", "").split(",") if s]
    for scene in picked or ("modern_living_room_wig42", "grey_white_room_wig42"):
        step(f"path pan {scene}", [py, "-m", "fovray", "sweep", str(Path(scenes) / scene), "--motion", "pan",
                                   "--shading", "path", "--bounces", "2", "--preset", "quest3", "--ratios", "0.25",
                                   "--gt-spp", "256" if not size else "2", "--motion-frames",
                                   os.environ.get("FRAMES", "12"), "--jod-eyes", "left",
                                   "--device", "cuda" if not size else "cpu", "--out", str(out / f"path_pan_{scene}"),
                                   "--no-progress"] + (["--width", size.split("x")[0]] if size else []), 280)


def error_budget() -> None:
    """Where the Cornell box's and the grey room's path-traced error goes at Quest 3 size
    (benchmarks/path_error_budget.py): above all, how far an independent 256-spp frame lies from
    the reference (the reference's own noise, the ceiling of any JOD against it)."""
    size = os.environ.get("SIZE")
    for scene in ("cornell_box", "grey_white_room_wig42"):
        step(f"error budget {scene}", [py, str(HERE / "path_error_budget.py"), str(Path(scenes) / scene),
                                       "--width", size.split("x")[0] if size else "2064",
                                       "--device", "cuda" if not size else "cpu"]
             + (["--ref-spp", "2", "--clean-spp", "2", "--long-history", "2", "--history", "1"] if size else []),
             200, stdout_file=out / f"error_budget_{scene}.log")


def reference_noise() -> None:
    """How converged the Cornell box's 256-spp reference is at Quest 3 size: two independent
    frames of 256 and 1024 spp against each other, with the scene's point light as shipped (1.5 mm
    under the ceiling) and 5 cm lower (benchmarks/reference_noise.py)."""
    size = os.environ.get("SIZE")
    for tag, dy in (("as_shipped", "0"), ("light_5cm_lower", "-0.05")):
        step(f"reference noise cornell {tag}", [py, str(HERE / "reference_noise.py"), str(Path(scenes) / "cornell_box"),
                                                "--width", size.split("x")[0] if size else "2064",
                                                "--spp", "4,8" if size else "256,1024", "--light-dy", dy,
                                                "--device", "cuda" if not size else "cpu",
                                                "--json", str(out / f"reference_noise_cornell_{tag}.json")], 150)


def final_benches() -> None:
    """Issue 32's and 30's committed outputs (docs/gpu/latest/) from the staged .ab/merged/src (a
    tree of several branches merged for adoption), else this tree: `fovray bench` as a user types it."""
    src = ".ab/merged/src" if Path(".ab/merged/src").is_dir() else None
    living, grey = "modern_living_room_wig42", "grey_white_room_wig42"
    for tag, args in (("quest3_living", [living, "--preset", "quest3", "--ratios", "0.5,0.25,0.1", "--uniform"]),
                      ("quest3_living_path", [living, "--preset", "quest3", "--shading", "path", "--ratios", "0.25,0.1",
                                              "--uniform"]),
                      ("xr4_grey_path", [grey, "--preset", "varjo_xr4", "--shading", "path", "--ratios", "0.1"])):
        fovray(f"final {tag}", ["bench", *args, "--json", "-q"], 120, f"final_{tag}.json", src)


def soak_cuda() -> None:
    frames = os.environ.get("FRAMES")
    step("soak", [py, str(HERE / "soak.py"), "--frames", "200" if frames else "100000", "--preset", "quest3",
                  "--device", "cuda" if not frames else "cpu", "--json", str(out / "soak.json")]
         + (["--width", os.environ["SIZE"].split("x")[0]] if os.environ.get("SIZE") else []), 560)


def taa_settings() -> None:
    size = os.environ.get("SIZE")
    step("TAA variants", [py, str(HERE / "taa_variants.py"), str(Path(scenes) / "modern_living_room_wig42"),
                          str(out / "taa_variants.json")]
         + (["--width", size.split("x")[0], "--frames", os.environ.get("FRAMES", "24")] if size else []), 540)


# name: (what it measures, its steps). Each step is a function; a comma-separated list of groups
# runs each step once, in the order given.
GROUPS: dict[str, tuple[str, list]] = {
    "presets": ("the defaults at every preset and both rooms, full / 0.25 / 0.1 (gpu_batch.py defaults)",
                [lambda: gpu_batch("defaults", "gpu_batch_defaults", 210)]),
    "presets-quick": ("Quest 3, Quest 2, Index and Quest 3 on the grey room at the defaults (gpu_batch.py quick)",
                      [lambda: gpu_batch("quick", "gpu_batch_quick", 600)]),
    "quest3-taa-xr4": ("Quest 3 with and without TAA and the XR-4-class display, a minute (gpu_batch.py tiny)",
                       [lambda: gpu_batch("tiny", "gpu_batch_tiny", 600)]),
    "variants": ("register caps, fused or two-pass shading, paired eyes; inset and fused frames checked on the device",
                 [lambda: gpu_batch("variants", "gpu_batch_variants", 140)]),
    "peers": ("Warp's own query, Mitsuba 3 cuda_ad_rgb and Embree on the same rays (gpu_peers.py)",
              [lambda: step("peers", [py, str(HERE / "gpu_peers.py"), scenes, str(out / "gpu_peers.json")], 130)]),
    "trace-profile": ("Nsight Compute on the trace and shade kernels at ratio 0.1",
                      [lambda: ncu("r0.1", "0.1")]),
    "scaling": ("frame time against display size and triangle count (scaling.py display, triangles)",
                [lambda: step("scaling: display", [py, str(HERE / "scaling.py"), scenes, str(out / "scaling_display.json"), "display"], 80),
                 lambda: step("scaling: triangles", [py, str(HERE / "scaling.py"), scenes, str(out / "scaling_triangles.json"), "triangles"], 90)]),
    "diagnostics": ("Nsight at full resolution, cost against ray count (gpu_probe.py), BVH builders",
                    [lambda: ncu("full", "full"),
                     lambda: step("probe", [py, str(HERE / "gpu_probe.py"), scenes, str(out / "gpu_probe.json")], 120),
                     lambda: gpu_batch("bvh", "gpu_batch_bvh", 120)]),
    "launch-shapes": ("tiles, block sizes and persistent threads against the sparse-ray gap (gpu_batch.py sparse)",
                      [lambda: gpu_batch("sparse", "gpu_batch_sparse", 200)]),
    "taa-pass": ("TAA's pass at Quest 3 and XR-4 class, and Nsight's source page of TAA and the inverse pass",
                 [lambda: gpu_batch("taa", "gpu_batch_taa", 100),
                  lambda: ncu("taa_r0.25", "0.25", TAA_KERNELS, 2, ("taa",), source=True)]),
    "inverse-profile": ("issue 32: Nsight on the inverse pass (resolve_display) at full resolution and at 0.25, "
                        "Quest 3, with its source page: why it takes 5x its memory roofline",
                        [lambda: ncu("inverse_full", "full", "resolve_display", 1, source=True),
                         lambda: ncu("inverse_r0.25", "0.25", "resolve_display", 1, source=True)]),
    "accumulate-profile": ("issue 31: Nsight on the buffer's accumulation (accumulate_buffer) at 0.25, Quest 3, TAA "
                           "on, with its source page: where 0.48 ms goes against the 0.1 ms asked",
                           [lambda: ncu("accumulate_r0.25", "0.25", "accumulate_buffer", 1, ("taa",), source=True)]),
    "xr4-profile": ("Nsight on the XR-4-class frame's trace, blur and inverse kernels at ratio 0.25",
                    [lambda: ncu("xr4_r0.25", "0.25", "trace_gbuffer|blur_along|resolve_display", 4, ("preset=varjo_xr4",)),
                     lambda: ncu("xr4_inverse_r0.25", "0.25", "resolve_display", 1, ("preset=varjo_xr4",), source=True)]),
    "trees": ("A/B of source trees on one machine: this tree, each staged .ab/NAME/src, this tree again",
              [trees]),
    "trees-edge": ("A/B of source trees by the edge samples' cost (gpu_batch.py edge): this tree, each staged "
                   ".ab/NAME/src, this tree again", [lambda: trees("edge", 200)]),
    "taa-cuts": ("run 6's A/B of TAA's cuts (.ab/flat48, cross48, depth48, depth56) and Nsight on cross48's TAA",
                 [lambda: tree_step("this", str(HERE.parent / "src")), lambda: tree_step("flat48", ".ab/flat48/src"),
                  lambda: tree_step("cross48", ".ab/cross48/src"), lambda: tree_step("depth48", ".ab/depth48/src"),
                  lambda: tree_step("depth56", ".ab/depth56/src"), lambda: tree_step("this_again", str(HERE.parent / "src")),
                  lambda: ncu("taa_cross48_r0.25", "0.25", TAA_KERNELS, 2, ("taa",), source=True, src=".ab/cross48/src")]),
    "motion-quest3": ("issue 11's motion sweeps at Quest 3 size: pan at 0.5 / 0.25 / 0.1, saccades at 0.25 (pyfvvdp staged)",
                      [motion_env, lambda: motion("motion_pan", 330, "--fixate", "red_vase_top", "--ratios", "0.5,0.25,0.1"),
                       lambda: motion("motion_saccades", 200, "--saccades", "3", "--ratios", "0.25"),
                       lambda: gpu_batch("tiny", "gpu_batch_tiny", 60)]),
    "taa-settings": ("TAA's settings one at a time on issue 11's clip at Quest 3 size (taa_variants.py)",
                     [taa_settings]),
    "smoke": ("a minute's check that every frame configuration runs and captures on the GPU (gpu_smoke.py)",
              [lambda: step("smoke", [py, str(HERE / "gpu_smoke.py")] + (["--device", "cpu", "--width", "32"]
                                                                          if os.environ.get("SIZE") else []), 120)]),
    "foveation-pays": ("issue 32: Quest 3 on the living room, direct, 0.5 / 0.25 / 0.1 beside full and each "
                       "row's uniform twin, with the diagnosis of the gap (fovray bench --uniform --diagnose)",
                       [lambda: fovray("bench quest3 living", ["bench", "modern_living_room_wig42", "--preset", "quest3",
                                                               "--ratios", "0.5,0.25,0.1", "--uniform", "--json", "-q"],
                                       120, "quest3_living.json"),
                        lambda: fovray("bench quest3 living diagnose", ["bench", "modern_living_room_wig42", "--preset",
                                                                        "quest3", "--ratios", "0.5,0.25,0.1", "--diagnose",
                                                                        "--json", "-q"], 150, "quest3_living_diagnose.json")]),
    "path-pays": ("issue 30: the path tracer (2 bounces) on Quest 3 / living room at 0.25 / 0.1 beside full and "
                  "the uniform twins, and the XR-4-class display on the grey room at 0.1",
                  [lambda: fovray("bench quest3 living path", ["bench", "modern_living_room_wig42", "--preset", "quest3",
                                                               "--shading", "path", "--ratios", "0.25,0.1", "--uniform",
                                                               "--json", "-q"], 150, "quest3_living_path.json"),
                   lambda: fovray("bench xr4 grey path", ["bench", "grey_white_room_wig42", "--preset", "varjo_xr4",
                                                          "--shading", "path", "--ratios", "0.1", "--json", "-q"],
                                  120, "xr4_grey_path.json")]),
    "presets-direct": ("the VR bar: every preset at the defaults, direct, 0.25 / 0.1 beside full and the twins",
                       [presets_direct]),
    "taa-cost": ("issue 31: the accumulation's cost with TAA, Quest 3 and the XR-4 class (gpu_batch.py taa)",
                 [lambda: gpu_batch("taa", "gpu_batch_taa", 90)]),
    "path-profile": ("Nsight on the path frame's path tracer, accumulation, a-trous and inverse kernels at 0.25",
                     [lambda: ncu("path_r0.25", "0.25", "path_trace|accumulate_buffer|resolve_display", 3, ("path",),
                                  source=True),
                      lambda: ncu("atrous_r0.25", "0.25", "atrous_step", 10, ("path",))]),
    "path-quality": ("issue 30: every shared scene at Quest 3, foveated + denoised against 256 spp (JOD)",
                     [path_quality]),
    "buffer-passes": ("issue 30: the buffer's a-trous passes 5 / 4 / 3 against one 256-spp reference a scene, every "
                      "shared scene at Quest 3, ratio 0.25 (JOD, PSNR)", [buffer_passes]),
    "flicker": ("issue 31: flicker per band on every shared scene at Quest 3 (periphery_flicker.py)",
                          [periphery_flicker]),
    "path-caps": ("the path tracer's register caps at Quest 3, path frames full / 0.25 / 0.1 (gpu_batch.py path-caps)",
                  [lambda: gpu_batch("path-caps", "gpu_batch_path_caps", 150)]),
    "accum-caps": ("issue 31: the accumulation's register caps x block sizes at Quest 3, TAA and path frames full / "
                   "0.25 / 0.1, the accumulate pass's ms a row (gpu_batch.py accum-caps; prebuild: kernel_cache.py "
                   "--defaults --accum-caps)",
                   [lambda: gpu_batch("accum-caps", "gpu_batch_accum_caps", 300)]),
    "path-fused": ("issue 30: the path frame's trace and path tracer in one launch or two, Quest 3 living room, "
                   "full / 0.25 / 0.1, and the frames' identity on the device (gpu_batch.py path-fused)",
                   [lambda: gpu_batch("path-fused", "gpu_batch_path_fused", 240)]),
    "path-wavefront": ("issue 32: the path tracer as a wavefront against the megakernel, Quest 3 living room "
                       "full / 0.25 / 0.1 and the XR-4 class grey room at 0.1, and the frames' identity on the device "
                       "(gpu_batch.py path-wavefront)",
                       [lambda: gpu_batch("path-wavefront", "gpu_batch_path_wavefront", 300)]),
    "accum-identity": ("issue 31: the accumulation's frames on the card, this tree against each staged .ab/NAME/src "
                       "(accum_digests.py --device cuda)", [accum_identity]),
    "edge-threads": ("issue 31: the edge list's trace launch at 1 and 4 resident fills and a thread an item, "
                     "Quest 3 on both rooms at 0.25 with TAA (gpu_batch.py edge-threads)",
                     [lambda: gpu_batch("edge-threads", "gpu_batch_edge_threads", 150)]),
    "edge-cost": ("issue 31: edge samples (K = 4) read where they were taken, with TAA, against TAA alone, Quest 3 "
                  "on both rooms (gpu_batch.py edge)",
                  [lambda: gpu_batch("edge", "gpu_batch_edge", 200)]),
    "moving": ("issue 32: a still head and gaze against moving ones, direct and path, every ratio (gpu_batch.py moving)",
               [lambda: gpu_batch("moving", "gpu_batch_moving", 200)]),
    "ab-path": ("A/B of source trees by pass: this tree, each staged .ab/NAME/src, this tree again (gpu_batch.py path)",
                [lambda: trees("path", 110)]),
    "final": ("issues 32 and 30: the committed bench JSONs, from .ab/merged/src if staged (else this tree)",
              [final_benches]),
    "soak-cuda": ("issue 32 item 4: 100,000 frames on the GPU, memory flat (benchmarks/soak.py)", [soak_cuda]),
    "reference-noise": ("issue 30: is the Cornell box's 256-spp reference converged at Quest 3? two independent "
                        "frames at 256 and 1024 spp, the light as shipped and 5 cm lower (reference_noise.py)",
                        [reference_noise]),
    "error-budget": ("issue 30: the Cornell box's and grey room's error budget at Quest 3, the reference's own noise "
                     "(path_error_budget.py)", [error_budget]),
    "path-pan": ("issue 30: ratio 0.25 denoised along pan against 256 spp, living and grey rooms at Quest 3 (JOD)",
                 [path_pan]),
}
# several groups for one lease, in priority order
BUNDLES = {"lease": ("presets", "variants", "peers", "trace-profile", "scaling"),
           # what run 18 left unrun, in priority order (docs/runs/18-h200-wavefront-soak.md); a call
           # holds about two of its steps
           "next-lease": ("path-pan", "error-budget", "flicker"),
           "short-lease": ("presets", "trace-profile", "variants", "scaling")}
# the letters runs 2 to 6 used, only to point at today's names (docs/runs/ says what each ran)
LETTERS = {"A": "presets,variants,peers", "B": "trace-profile,scaling,diagnostics", "ALL": "lease",
           "Q": "presets-quick", "S": "short-lease", "T": "quest3-taa-xr4",
           "U": "trees,launch-shapes,xr4-profile,presets", "V": "trees,taa-pass,variants,xr4-profile,launch-shapes,presets",
           "W": "taa-cuts", "M": "motion-quest3", "X": "taa-settings"}


def parse(argv: list[str]) -> argparse.Namespace:
    listing = "\n".join([f"  {n:<16}{d}" for n, (d, _) in GROUPS.items()]
                        + [f"  {n:<16}{', '.join(g)}" for n, g in BUNDLES.items()])
    ap = argparse.ArgumentParser(
        prog="gpu_session.py", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="One GPU lease's work in priority order, each step under its own time limit; results "
                    "under OUT_DIR as each step ends. SIZE=64x64 FRAMES=2 rehearses it on the CPU.",
        epilog="groups:\n" + listing + "\n\nexample: WARP_CACHE_PATH=$PWD/.kcache python3 benchmarks/gpu_session.py "
               ".scenes $OUT presets,variants")
    ap.add_argument("scenes", metavar="SCENES_DIR", help="the shared scenes (scene.json + scene.glb each)")
    ap.add_argument("out", metavar="OUT_DIR", type=Path, help="where results and session_GROUP.log go")
    ap.add_argument("groups", metavar="GROUP[,GROUP...]", help="what to measure (below)")
    ap.add_argument("seconds", metavar="SECONDS", nargs="?", type=float, default=570.0,
                    help="the whole session's limit (default 570)")
    args = ap.parse_args(argv)
    names = []
    for g in args.groups.split(","):
        if g in LETTERS:
            ap.error(f"group {g!r} is not usable: the letters of runs 2 to 6 are named now ({g} is {LETTERS[g]})")
        if g not in GROUPS and g not in BUNDLES:
            near = difflib.get_close_matches(g, list(GROUPS) + list(BUNDLES), n=1)
            ap.error(f"group {g!r} is not usable: allowed {', '.join(list(GROUPS) + list(BUNDLES))}"
                     + (f" (did you mean {near[0]}?)" if near else ""))
        names += BUNDLES.get(g, (g,))
    args.names = list(dict.fromkeys(names))
    return args


def cached_modules() -> set[str]:
    root = Path(os.environ.get("WARP_CACHE_PATH", "/nonexistent"))
    return {p.name for p in root.glob("*/wp_*")}


def main(argv: list[str]) -> None:
    global scenes, out, deadline, log
    args = parse(argv)
    scenes, out = args.scenes, args.out
    deadline = time.monotonic() + args.seconds
    out.mkdir(parents=True, exist_ok=True)
    # '_' between groups: the device tool brings back no file with a '+' in its name (run 16)
    log = open(out / f"session_{args.groups.replace(',', '_')}.log", "a", buffering=1)
    say(f"# gpu_session {args.groups} ({' '.join(args.names)}) at {time.strftime('%H:%M:%S')}; "
        f"SIZE={os.environ.get('SIZE')} FRAMES={os.environ.get('FRAMES')}")
    before = cached_modules()
    env()
    for name in args.names:
        for s in GROUPS[name][1]:
            s()
    built = cached_modules() - before
    say(f"# kernel cache: {len(before)} modules carried, {len(built)} compiled here{': ' if built else ''}{' '.join(sorted(built))}")
    say(f"# done at {time.strftime('%H:%M:%S')}")


if __name__ == "__main__":
    main(sys.argv[1:])
