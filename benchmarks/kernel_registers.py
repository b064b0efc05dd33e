"""Registers, stack and spills of the trace and shade kernels for an H100 (sm_90), without a GPU.

    pip download --no-deps nvidia-cuda-nvcc==13.1.80 && unzip the wheel   # for its ptxas
    python benchmarks/kernel_registers.py PATH/TO/ptxas

Warp compiles each kernel variant ahead of time to PTX with its own NVRTC (no driver needed);
ptxas -v then reports what each thread needs. Registers decide occupancy: an SM has 64 K
registers and at most 64 warps, so a kernel of R registers keeps floor(65536 / (32 * ceil8(R)))
warps in flight, rounded down to whole blocks. A BVH traversal is a chain of dependent loads;
more warps in flight hide more of their latency. Warp's NVRTC may emit a newer PTX ISA than the
ptxas wheel reads; the header is lowered to the wheel's version (the kernels use nothing newer).
The other kernels (blur, inverse, TAA, the AOVs): benchmarks/ptx_count.py, with cuobjdump.
"""

import re
import subprocess
import sys
import tempfile
from pathlib import Path

import warp as wp
from kernel_resources import warps_per_sm

from fovray.render.shade import shade_kernel
from fovray.render.trace import trace_kernel

ptxas = sys.argv[1]
BLOCK = 128  # threads per block (Renderer's default)
wp.config.quiet = True
wp.init()
lower_isa = "13.1" in subprocess.run([ptxas, "--version"], capture_output=True, text=True).stdout
variants = [("trace", trace_kernel(False, None)), ("shade", shade_kernel(None)), ("trace + shade (fused)", trace_kernel(True, None))]
variants += [(f"trace, cap {n}", trace_kernel(False, n)) for n in (80, 72, 64)]
variants += [(f"shade, cap {n}", shade_kernel(n)) for n in (72, 64)]
variants += [(f"trace + shade, cap {n}", trace_kernel(True, n)) for n in (80, 72, 64)]
print(f"| kernel | registers | stack bytes | spill stores / loads | warps per SM ({BLOCK}-thread blocks) |")
print("| --- | --- | --- | --- | --- |")
with tempfile.TemporaryDirectory() as tmp:
    for label, k in variants:
        d = Path(tmp) / str(abs(hash(label)))
        wp.compile_aot_module(k.module, arch=90, module_dir=d, use_ptx=True)
        ptx = next(d.glob("*.ptx")).read_bytes().replace(b"\0", b"")
        if lower_isa:  # ptxas 13.1 reads PTX ISA 9.1; Warp 1.19's NVRTC (CUDA 13.4) writes 9.4
            ptx = re.sub(rb"^\.version \d+\.\d+", b".version 9.1", ptx, count=1, flags=re.M)
        (d / "k.ptx").write_bytes(ptx)
        info = subprocess.run([ptxas, "-arch=sm_90", "-v", str(d / "k.ptx"), "-o", str(d / "k.cubin")],
                              capture_output=True, text=True).stderr
        regs = int(re.search(r"Used (\d+) registers", info).group(1))
        stack = int(re.search(r"(\d+) bytes stack frame", info).group(1))
        st, ld = (int(x) for x in re.search(r"(\d+) bytes spill stores, (\d+) bytes spill loads", info).groups())
        warps = warps_per_sm(regs, BLOCK)
        print(f"| {label} | {regs} | {stack} | {st} / {ld} | {warps} ({100 * warps // 64} %) |")
