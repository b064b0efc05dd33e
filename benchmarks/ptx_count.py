"""How heavy each kernel is, without a GPU: the PTX instructions of its forward entry for sm_90.

    PYTHONPATH=src python benchmarks/ptx_count.py [MODULE | SET ...]

Warp's NVRTC compiles the modules here, with no driver (its public ahead-of-time API, as
benchmarks/kernel_cache.py does), into a scratch cache; each `.entry ..._cuda_kernel_forward` is
counted by instructions and by the kinds that dominate. A static count, not an executed one
(both sides of a branch count, a loop counts once): a proxy for comparing two versions of a
kernel, which only the GPU can time (BENCHMARKS.md, "TAA's pass"). Default modules: the
frame's passes after the trace (the AOV resample, inverse, TAA). A SET names kernels made per
variant, each in a module of its own (KERNEL_SETS: `path` is the path tracer's launch and the
fused trace + path launch, uncapped and at the default cap; `wavefront` the wavefront path
tracer's start, shade and extend launches, likewise, and its persistent steps at the cap;
`accumulate` the buffer accumulation's kernel, uncapped: its module holds no kernel of its own).

The same modules are also built as sm_90 CUBIN, and each kernel's registers and stack (what bounds
its occupancy) are read from the cubin's own records (benchmarks/kernel_resources.py, which
agrees with `cuobjdump -res-usage`). Where `cuobjdump` is found (on PATH, or from the `kernels`
extra: `pip install -e '.[kernels]'`, the CUDA toolkit's own, no driver needed) its static SASS
instructions are counted too. For the trace
and shade kernels' variants, with spill stores and loads apart from the traversal's stack, see
benchmarks/kernel_registers.py (ptxas -v).
"""

from __future__ import annotations

import collections
import glob
import importlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from kernel_resources import kernel_resources

DEFAULT = ("fovray.render.aovs", "fovray.render.inverse", "fovray.render.taa")


def _path_set():
    from fovray.render.path import path_kernel, trace_path_kernel
    from fovray.render.settings import LaunchSettings

    caps = (None, LaunchSettings.path_max_registers)
    return [path_kernel(c) for c in caps] + [trace_path_kernel(c) for c in caps]


def _wavefront_set():
    from fovray.render.path_wavefront import wavefront_kernel, wavefront_start_kernel
    from fovray.render.settings import LaunchSettings

    caps = (None, LaunchSettings.path_max_registers)
    return ([wavefront_start_kernel(c) for c in caps] + [wavefront_kernel(e, c) for e in (False, True) for c in caps]
            + [wavefront_kernel(e, caps[1], True) for e in (False, True)])


def _accumulate_set():
    from fovray.render.accumulate import accumulate_kernel

    return [accumulate_kernel()]  # the default: no cap (benchmarks/kernel_sass.py for the caps)


# a set's kernels, each in its own Warp module (device.capped_kernel): labelled by kernel name
KERNEL_SETS = {"path": _path_set, "wavefront": _wavefront_set, "accumulate": _accumulate_set}
_ENTRY = re.compile(r"\.entry (\w+_cuda_kernel_forward)\((.*?)\n\}\n", re.S)


def count(ptx: str) -> dict[str, collections.Counter]:
    """{kernel entry: Counter of instruction kinds} of one PTX file."""
    out = {}
    for m in _ENTRY.finditer(ptx):
        kinds = collections.Counter()
        for line in m.group(2).splitlines():
            s = line.strip()
            if not s or ";" not in s or s.startswith(("//", ".", "$", "{", "}", ")")):
                continue
            op = s.split()[1] if s.startswith("@") else s.split()[0]
            kinds[op.split(".")[0]] += 1
        out[m.group(1)] = kinds
    return out


def main() -> None:
    names = sys.argv[1:] or DEFAULT
    cache = tempfile.mkdtemp(prefix="ptx_count_")
    os.environ["WARP_CACHE_PATH"] = cache  # before Warp starts: nothing lands in the user's cache
    import warp as wp

    from fovray.render.device import init_warp

    init_warp(silence_native=True)
    try:
        _report(names, cache, wp)
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def _modules(names) -> list[tuple[str, object, str]]:
    """(label, module to compile, its cache files' stem) of each module name or kernel set."""
    out = []
    for name in names:
        if name in KERNEL_SETS:
            out += [(k.key, k.module, "wp_" + k.module.name) for k in KERNEL_SETS[name]()]
        else:
            out.append((name, importlib.import_module(name), "wp_" + name))
    return out


def _report(names, cache: str, wp) -> None:
    modules = _modules(names)
    for name, module, stem in modules:
        wp.compile_aot_module(module, arch=90, use_ptx=True)
        for path in sorted(glob.glob(os.path.join(cache, "**", f"{stem}_*.ptx"), recursive=True)):
            with open(path) as f:
                kernels = count(f.read())
            for kernel, kinds in sorted(kernels.items()):
                top = ", ".join(f"{k} {n}" for k, n in kinds.most_common(6))
                print(f"{name}: {kernel}: {sum(kinds.values())} instructions ({top})")
    # registers and stack from each cubin's own records (kernel_resources.py); SASS where cuobjdump is
    tool = cuobjdump()
    if tool is None:
        print("SASS counts: no cuobjdump here (pip install -e '.[kernels]')")
    for name, module, stem in modules:
        wp.compile_aot_module(module, arch=90, use_ptx=False)
        for path in sorted(glob.glob(os.path.join(cache, "**", f"{stem}_*.cubin"), recursive=True)):
            sass = {}
            if tool is not None:
                # -sass runs nvdisasm, which the nvidia-cuda-nvdisasm wheel puts beside cuobjdump
                env = dict(os.environ, PATH=os.pathsep.join((os.path.dirname(tool), os.environ.get("PATH", ""))))
                sass = sass_counts(subprocess.run([tool, "-sass", path], capture_output=True, text=True, env=env).stdout)
            for kernel, res in kernel_resources(Path(path)).items():
                n_sass = f", {sass.get(kernel, 0)} SASS instructions" if tool is not None else ""
                print(f"{name}: {kernel}: {res['registers']} registers, stack {res['stack_bytes']} B{n_sass}")


def cuobjdump() -> str | None:
    """The cuobjdump on PATH, else the one the nvidia-cuda-cuobjdump wheel puts in site-packages."""
    found = shutil.which("cuobjdump")
    if found:
        return found
    for root in sys.path:
        hits = sorted(glob.glob(os.path.join(root, "nvidia", "cu*", "bin", "cuobjdump")))
        if hits:
            return hits[-1]
    return None


def sass_counts(sass: str) -> dict[str, int]:
    """{forward kernel entry: static SASS instructions} of `cuobjdump -sass` output (the trailing
    NOPs and BRA-to-self that pad a function are left out)."""
    out, kernel = {}, None
    for line in sass.splitlines():
        if "Function : " in line:
            kernel = line.split("Function : ", 1)[1].strip()
            out[kernel] = 0
        elif kernel and re.match(r"\s*/\*[0-9a-f]{4,}\*/\s+\S", line) and not re.search(r"\b(NOP|BRA `?\(\.L_x_\d+\)`?\s*;\s*$)", line):
            out[kernel] += 1
    return out


if __name__ == "__main__":
    main()
