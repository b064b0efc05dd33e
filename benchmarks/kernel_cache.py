"""Build Warp's kernel cache for the GPU machine here, on a machine with no GPU.

    python benchmarks/kernel_cache.py DIR [--arch 90 | --cpu]

Each GPU lease starts on a fresh machine, which compiles every kernel module with NVRTC on first
launch (docs/runs/03-h200-defaults.md: seconds a module, most of a minute per batch of variants). Warp's
public ahead-of-time API compiles the same modules here, for sm_90 (H100 and H200) as both PTX
and CUBIN, since Warp picks one by the driver it finds; on the GPU machine
`export WARP_CACHE_PATH=$PWD/DIR` makes its ordinary first launch find them. A module whose
hash differs there (another Warp, other options) is simply compiled as before.

`--cpu` builds the same modules for this machine's CPU instead, to check that the modules and
options listed here are the ones a session loads: a rehearsal with WARP_CACHE_PATH=DIR
(`SIZE=64x64 FRAMES=2 python benchmarks/gpu_session.py .scenes OUT lease`) then ends with
"kernel cache: 18 modules carried, 0 compiled here". Rebuild after any kernel change.
"""

from __future__ import annotations

import argparse
import os
import time

TRACE_CAPS = (80, None, 72, 64)  # gpu_batch.py's variants; 80 is the default
PATH_CAPS = (80, None, 128, 96, 64)  # gpu_batch.py path-caps: the path tracer's register caps; 80 is the default
# gpu_batch.py accum-caps: the buffer accumulation's register caps and block sizes; the first of
# each is the default (LaunchSettings.accumulate_max_registers, accumulate_block_dim)
ACCUM_CAPS = (64, None, 72, 80, 96)
ACCUM_BLOCKS = (128, 256)
# gpu_batch.py sparse: (fused, persistent, block_dim) of the trace launch at cap 80 (tiles are not
# compiled in)
LAUNCH_SHAPES = ((True, True, 128), (True, False, 32), (True, False, 64), (True, True, 64), (False, True, 128))
# trace, shade and accumulation kernels are made per variant, each in a module of its own (built below); the
# other kernel modules a session loads: the renderer's, and the Warp peer's
FACTORY_MODULES = ("fovray.render.trace", "fovray.render.shade", "fovray.render.accumulate")
EXTRA_MODULES = ("fovray.peers.backends",)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--arch", type=int, default=90)
    ap.add_argument("--cpu", action="store_true")
    ap.add_argument("--defaults", action="store_true",
                    help="only the modules the default launch settings load (cap 80; no variants or launch shapes): "
                         "what fovray render / bench / sweep use, in a fraction of the time")
    ap.add_argument("--path-caps", action="store_true",
                    help="with --defaults, also the path tracer's register caps gpu_batch.py path times")
    ap.add_argument("--accum-caps", action="store_true",
                    help="with --defaults, also the accumulation's register caps and block sizes gpu_batch.py "
                         "accum-caps times")
    ap.add_argument("--path-fused", action="store_true",
                    help="with --defaults, also the fused trace + path launch (LaunchSettings.path_fused) that "
                         "gpu_batch.py path-fused times")
    ap.add_argument("--path-wavefront", action="store_true",
                    help="with --defaults, also the wavefront path tracer's launches (LaunchSettings.path_wavefront) "
                         "that gpu_batch.py path-wavefront times")
    a = ap.parse_args()
    os.makedirs(a.dir, exist_ok=True)
    os.environ["WARP_CACHE_PATH"] = os.path.abspath(a.dir)

    import importlib

    import warp as wp

    from fovray.render.accumulate import accumulate_kernel
    from fovray.render.device import KERNEL_MODULES, init_warp
    from fovray.render.path import path_kernel, trace_path_kernel
    from fovray.render.path_wavefront import wavefront_kernel, wavefront_start_kernel
    from fovray.render.settings import LaunchSettings
    from fovray.render.shade import shade_kernel
    from fovray.render.trace import trace_kernel

    init_warp()
    block = LaunchSettings().block_dim  # the trace and shade launches pass it; the others take Warp's
    targets = [dict(device="cpu")] if a.cpu else [dict(arch=a.arch, use_ptx=True), dict(arch=a.arch, use_ptx=False)]
    t0 = time.perf_counter()
    named = [m for m in KERNEL_MODULES if m not in FACTORY_MODULES] + list(EXTRA_MODULES)
    jobs = [(name, wp.get_module(importlib.import_module(name).__name__), None) for name in named]
    for cap in TRACE_CAPS[:1] if a.defaults else TRACE_CAPS:
        jobs += [(f"trace fused={f} cap={cap}", trace_kernel(f, cap).module, block) for f in (False, True)]
        jobs.append((f"shade cap={cap}", shade_kernel(cap).module, block))
    if not a.defaults:
        jobs += [(f"trace fused={f} persistent={p} block={b}", trace_kernel(f, 80, p).module, b)
                 for f, p, b in LAUNCH_SHAPES]
    for cap in PATH_CAPS if (a.path_caps or not a.defaults) else PATH_CAPS[:1]:
        jobs.append((f"path cap={cap}", path_kernel(cap).module, block))
    accum = [(c, b) for b in ACCUM_BLOCKS for c in ACCUM_CAPS] if (a.accum_caps or not a.defaults) else [
        (ACCUM_CAPS[0], ACCUM_BLOCKS[0])]
    # both variants the frames take: TAA's and the denoiser's (demodulated)
    jobs += [(f"accumulate cap={c} block={b} demodulate={d}", accumulate_kernel(c, b, d).module, b)
             for c, b in accum for d in (False, True)]
    if a.path_fused or not a.defaults:  # off by default: only the A/B loads it (at the default cap)
        cap = LaunchSettings().path_max_registers
        jobs.append((f"trace + path cap={cap}", trace_path_kernel(cap).module, block))
    if a.path_wavefront or not a.defaults:  # likewise: the wavefront's launches, capped and not (its A/B)
        if a.defaults:  # its persistent row's trace launch (LAUNCH_SHAPES has it otherwise)
            jobs.append(("trace fused=False persistent=True block=128", trace_kernel(False, 80, True).module, block))
        for cap, persistent in ((LaunchSettings().path_max_registers, False), (None, False),
                                (LaunchSettings().path_max_registers, True)):
            if not persistent:
                jobs.append((f"wavefront start cap={cap}", wavefront_start_kernel(cap).module, block))
            jobs += [(f"wavefront {'extend' if e else 'shade'} cap={cap} persistent={persistent}",
                      wavefront_kernel(e, cap, persistent).module, block) for e in (False, True)]
    for i, (label, module, block_dim) in enumerate(jobs):
        if a.cpu:
            block_dim = 1  # Warp launches every CPU kernel one thread to a block, whatever it is asked
            jobs[i] = (label, module, block_dim)
        if block_dim is not None:
            # a module's launch block size is part of its hash
            wp.set_module_options({"block_dim": block_dim}, module=module)
    # Every module's hash before any is compiled: compiling one rebuilds the wp.funcs it shares
    # with others (trace_item, next_item), and a module hashed after that got another hash than a
    # session's, which hashes each module before it builds it. Run 18's card then compiled three
    # of the cache's kernels again, among them the default direct trace.
    for _, module, block_dim in jobs:
        module.get_module_hash(block_dim)
    for label, module, block_dim in jobs:
        for t in targets:
            wp.compile_aot_module(module, **t)
        print(f"{label}: built ({time.perf_counter() - t0:.1f} s so far)", flush=True)
    print(f"kernel cache: {len(jobs)} modules x {len(targets)} targets in {a.dir} "
          f"({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
