"""One GPU lease's work, in priority order, each step under its own time limit.

    python benchmarks/gpu_session.py SCENES_DIR OUT_DIR A|B|ALL|Q|S|T|U|V|W|M|X [SECONDS]

A: (i) the defaults (gpu_batch.py defaults), (ii) the kernel variants (gpu_batch.py variants),
   (iii) the peers on the same rays (gpu_peers.py: Warp's query, Mitsuba 3 cuda_ad_rgb, Embree).
B: (iv) Nsight Compute on the trace and shade kernels at ratio 0.1, (v) the scaling curves
   (scaling.py display, triangles), then ncu at full resolution, gpu_probe.py, BVH builders.
ALL: A, then B up to the scaling curves, in one call. Q: the defaults at the presets alone.
S: the defaults, ncu at ratio 0.1, the variants, the display-size curve (a short lease).
T: Quest 3 at the defaults, with TAA, and the XR-4-class display (a lease of a minute or two).
U: T for this tree and each .ab/NAME/src beside it (an A/B on one machine), the launch shapes
   against the sparse-ray gap (gpu_batch.py sparse), Nsight on the XR-4 frame's passes, the defaults.
V: (after U) this tree, TAA's two passes against the fused one and Nsight on both, the kernel
   variants, Nsight on the XR-4 inverse pass, the launch shapes, run 3's tree, the defaults.
W: run 6's A/B of TAA's cuts. M: issue 11's motion sweeps at Quest 3 size (pyfvvdp, scipy staged).
X: TAA's settings one at a time on that clip (taa_variants.py).
Every step writes its results under OUT_DIR as it goes (at most 8 files per group: what the
device tool brings back), and its output into OUT_DIR/session_<group>.log. A step that
overruns its limit (or what is left of SECONDS, default 570) is stopped and the next one starts.
On the GPU machine, after staging (.device/, see BENCHMARKS.md):
    source .device/part1/setup.sh && WARP_CACHE_PATH=$PWD/.kcache python3 benchmarks/gpu_session.py .scenes $OUT A
(.kcache: the kernels prebuilt by kernel_cache.py, carried; without it every module compiles.)
SIZE=64x64 FRAMES=2 rehearses it on the CPU (ncu is skipped where it is absent).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
scenes, out, group = sys.argv[1], Path(sys.argv[2]), sys.argv[3]
deadline = time.monotonic() + (float(sys.argv[4]) if len(sys.argv) > 4 else 570.0)
out.mkdir(parents=True, exist_ok=True)
log = open(out / f"session_{group}.log", "a", buffering=1)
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
    at most 8 files; a call cut off keeps the last one)."""
    target = os.environ.get("PACK")
    if target:
        tmp = target + ".tmp"
        subprocess.run(["tar", "czf", tmp, "-C", str(out), "."], check=False)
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


say(f"# gpu_session {group} at {time.strftime('%H:%M:%S')}; SIZE={os.environ.get('SIZE')} FRAMES={os.environ.get('FRAMES')}")
batch = str(HERE / "gpu_batch.py")
A = [lambda: step("environment", [py, "-c", "import shutil, subprocess, warp as wp; wp.init(); import numpy, PIL, trimesh; "
                                  "smi = shutil.which('nvidia-smi'); print(subprocess.run([smi], capture_output=True, text=True).stdout[-1500:] if smi else 'no nvidia-smi'); "
                                  "print('numpy', numpy.__version__, 'pillow', PIL.__version__, 'trimesh', trimesh.__version__); "
                                  "import drjit, mitsuba; print('mitsuba', mitsuba.__version__, 'drjit', drjit.__version__)"], 60),
     lambda: step("(i) defaults", [py, batch, scenes, str(out / "gpu_batch_defaults.json"), "defaults"], 210),
     lambda: step("(ii) kernel variants", [py, batch, scenes, str(out / "gpu_batch_variants.json"), "variants"], 140),
     lambda: step("(iii) peers", [py, str(HERE / "gpu_peers.py"), scenes, str(out / "gpu_peers.json")], 130)]
B = [lambda: ncu("r0.1", "0.1"),
     lambda: step("(v) scaling: display", [py, str(HERE / "scaling.py"), scenes, str(out / "scaling_display.json"), "display"], 80),
     lambda: step("(v) scaling: triangles", [py, str(HERE / "scaling.py"), scenes, str(out / "scaling_triangles.json"), "triangles"], 90),
     lambda: ncu("full", "full"),
     lambda: step("probe", [py, str(HERE / "gpu_probe.py"), scenes, str(out / "gpu_probe.json")], 120),
     lambda: step("bvh", [py, batch, scenes, str(out / "gpu_batch_bvh.json"), "bvh"], 120)]
# ALL: one call in priority order, for a lease that may allow only one (at most 8 files come back:
# the log, three JSON of A, two ncu CSV, two scaling JSON; ncu full, probe and bvh are B's).
Q = [lambda: step("(i) defaults, quick", [py, batch, scenes, str(out / "gpu_batch_quick.json"), "quick"], 600)]
# S: a short lease (what is left of a session's device time): the defaults, then what Nsight shows
# of the sparse trace, then the kernel variants and the display-size curve
S = [A[0], A[1], B[0], A[2], B[1]]
# T: a lease of a minute or two: Quest 3 at the defaults, with TAA, and the XR-4-class display
T = [lambda: step("(i) defaults, tiny", [py, batch, scenes, str(out / "gpu_batch_tiny.json"), "tiny"], 600)]
# U: A/B of source trees on one warm machine (each .ab/NAME/src, copied from a commit: see
# BENCHMARKS.md, run 4), this tree first; then the launch shapes against the sparse-ray gap, Nsight
# on the fixed passes at the XR-4-class display, and the defaults
def tree_step(name: str, src: str) -> None:
    step(f"A/B {name}", tree_env(src) + [py, batch, scenes, str(out / f"ab_{name}.json"), "tiny"], 100)


trees = {t.parent.name: (lambda t=t: tree_step(t.parent.name, str(t)))
         for t in sorted(Path(".ab").glob("*/src")) if t.is_dir()}


def tree(name: str) -> list:
    """The A/B step of .ab/NAME, taken out of `trees` (none where it is not staged)."""
    return [trees.pop(name)] if name in trees else []


# the trees in the order of what their figures decide (a short lease keeps the first): the fused
# resolve + TAA as the default, run 3's code (base), then any others by name
U = ([A[0], lambda: tree_step("this", str(HERE.parent / "src"))] + tree("resolve")
     + [lambda: step("sparse-ray launch shapes", [py, batch, scenes, str(out / "gpu_batch_sparse.json"), "sparse"], 200)]
     + tree("base") + [lambda: ncu("xr4_r0.25", "0.25", "trace_gbuffer|blur_along|resolve_display", 4, ("preset=varjo_xr4",))]
     + list(trees.values()) + [A[1]])
TAA_KERNELS = "temporal_aa|resolve_half"
V = [A[0], lambda: tree_step("this", str(HERE.parent / "src")),
     lambda: step("TAA's pass", [py, batch, scenes, str(out / "gpu_batch_taa.json"), "taa"], 100),
     lambda: ncu("taa_r0.25", "0.25", TAA_KERNELS, 2, ("taa",), source=True),
     A[2],
     lambda: ncu("xr4_inverse_r0.25", "0.25", "resolve_display", 1, ("preset=varjo_xr4",), source=True),
     lambda: step("sparse-ray launch shapes", [py, batch, scenes, str(out / "gpu_batch_sparse.json"), "sparse"], 200),
     lambda: tree_step("base", ".ab/base/src"),
     A[1]]
# W: TAA's surface distance from the inverse pass (branch taa-depth-from-inverse: flat48 its head,
# with TAA's arrays flat; depth48 its first commit; depth56 that without the inverse pass's cap of
# 48 registers) and the clip box of five pixels (branch taa-cross-clip: cross48), between two runs
# of this tree
W = [A[0], lambda: tree_step("this", str(HERE.parent / "src")), lambda: tree_step("flat48", ".ab/flat48/src"),
     lambda: tree_step("cross48", ".ab/cross48/src"),
     lambda: tree_step("depth48", ".ab/depth48/src"), lambda: tree_step("depth56", ".ab/depth56/src"),
     lambda: tree_step("this_again", str(HERE.parent / "src")),
     lambda: ncu("taa_cross48_r0.25", "0.25", TAA_KERNELS, 2, ("taa",), source=True, src=".ab/cross48/src")]


def motion(tag: str, limit: float, *args: str) -> None:
    """`fovray sweep --motion pan` on the living room at Quest 3 size (issue 11's clip: 24 frames, a
    16-spp ground truth, FovVideoVDP on the left eye, on the GPU); SIZE and FRAMES shrink it for a
    rehearsal."""
    size = os.environ.get("SIZE")
    cmd = [py, "-m", "fovray", "sweep", str(Path(scenes) / "modern_living_room_wig42"), "--motion", "pan",
           "--preset", "quest3", "--motion-frames", os.environ.get("FRAMES", "24"), "--gt-spp", "16",
           "--jod-eyes", "left", "--out", str(out / tag), "--no-progress", *args]
    step(f"motion {tag}", cmd + (["--width", size.split("x")[0]] if size else []), limit)


# M: issue 11's temporal targets at the size it names (Quest 3, 2064 x 2240 per eye), on the GPU:
# the pan with fixation on the vase at three ratios, then the synthetic saccade trace at 0.25
M = [lambda: step("environment", [py, "-c", "import torch, pyfvvdp, scipy, warp as wp; wp.init(); "
                                  "print('torch', torch.__version__, 'cuda', torch.cuda.is_available(), 'scipy', scipy.__version__)"], 60),
     lambda: motion("motion_pan", 330, "--fixate", "red_vase_top", "--ratios", "0.5,0.25,0.1"),
     lambda: motion("motion_saccades", 200, "--saccades", "3", "--ratios", "0.25"),
     lambda: step("(i) defaults, tiny", [py, batch, scenes, str(out / "gpu_batch_tiny.json"), "tiny"], 60)]
# X: TAA's settings one at a time on the same clip at Quest 3 size (taa_variants.py: no FovVideoVDP)
X = [lambda: step("TAA variants", [py, str(HERE / "taa_variants.py"), str(Path(scenes) / "modern_living_room_wig42"),
                                   str(out / "taa_variants.json")]
                  + (["--width", os.environ["SIZE"].split("x")[0], "--frames", os.environ.get("FRAMES", "24")]
                     if os.environ.get("SIZE") else []), 540)]
groups = {"A": A, "B": B, "ALL": A + B[:3], "Q": Q, "S": S, "T": T, "U": U, "V": V, "W": W, "M": M, "X": X}
if group not in groups:
    sys.exit(f"group {group!r} is unknown: allowed A, B, ALL, Q, S, T, U, V, W, M, X")


def cached_modules() -> set[str]:
    root = Path(os.environ.get("WARP_CACHE_PATH", "/nonexistent"))
    return {p.name for p in root.glob("*/wp_*")}


before = cached_modules()
for s in groups[group]:
    s()
built = cached_modules() - before
say(f"# kernel cache: {len(before)} modules carried, {len(built)} compiled here{': ' if built else ''}{' '.join(sorted(built))}")
say(f"# done at {time.strftime('%H:%M:%S')}")
