"""How heavy each kernel is, without a GPU: the PTX instructions of its forward entry for sm_90.

    PYTHONPATH=src python benchmarks/ptx_count.py [MODULE | SET ...]

Warp's NVRTC compiles the modules here, with no driver (its public ahead-of-time API, as
benchmarks/kernel_cache.py does), into a scratch cache; each `.entry ..._cuda_kernel_forward` is
counted by instructions and by the kinds that dominate. A static count, not an executed one
(both sides of a branch count, a loop counts once): a proxy for comparing two versions of a
kernel, which only the GPU can time (BENCHMARKS.md, "TAA's pass"). Default modules: the
frame's passes after the trace (the AOV resample, inverse, TAA). A SET names kernels made per
variant, each in a module of its own (KERNEL_SETS: `path` is the path tracer's launch and the
fused trace + path launch, uncapped and at the default cap).

Where `cuobjdump` is found (on PATH, or from the `kernels` extra: `pip install -e '.[kernels]'`, the
CUDA toolkit's own, no driver needed) the same modules are also built as sm_90 CUBIN and each
kernel's registers, stack and local bytes are printed (what bounds its occupancy), with its
static SASS instructions. For the trace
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

DEFAULT = ("fovray.render.aovs", "fovray.render.inverse", "fovray.render.taa")


def _path_set():
    from fovray.render.path import path_kernel, trace_path_kernel
    from fovray.render.settings import LaunchSettings

    caps = (None, LaunchSettings.path_max_registers)
    return [path_kernel(c) for c in caps] + [trace_path_kernel(c) for c in caps]


# a set's kernels, each in its own Warp module (device.capped_kernel): labelled by kernel name
KERNEL_SETS = {"path": _path_set}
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
    tool = cuobjdump()
    if tool is None:
        print("registers: no cuobjdump here (pip install -e '.[kernels]')")
        return
    for name, module, stem in modules:
        wp.compile_aot_module(module, arch=90, use_ptx=False)
        for path in sorted(glob.glob(os.path.join(cache, "**", f"{stem}_*.cubin"), recursive=True)):
            usage = subprocess.run([tool, "-res-usage", path], capture_output=True, text=True).stdout
            # -sass runs nvdisasm, which the nvidia-cuda-nvdisasm wheel puts beside cuobjdump
            env = dict(os.environ, PATH=os.pathsep.join((os.path.dirname(tool), os.environ.get("PATH", ""))))
            sass = sass_counts(subprocess.run([tool, "-sass", path], capture_output=True, text=True, env=env).stdout)
            for kernel, res in resources(usage).items():
                print(f"{name}: {kernel}: {res['REG']} registers, stack {res['STACK']} B, local {res['LOCAL']} B, "
                      f"{sass.get(kernel, 0)} SASS instructions")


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


def resources(usage: str) -> dict[str, dict[str, int]]:
    """{forward kernel entry: {REG, STACK, LOCAL, ...}} of `cuobjdump -res-usage` output."""
    out, kernel = {}, None
    for line in usage.splitlines():
        if "Function " in line:
            kernel = line.split("Function ", 1)[1].strip(" :")
        elif kernel and kernel.endswith("_cuda_kernel_forward") and "REG:" in line:
            out[kernel] = {k: int(v) for k, v in re.findall(r"(\w+):(\d+)", line)}
            kernel = None
    return out


if __name__ == "__main__":
    main()
