"""The path tracer's registers, spills and static SASS for an H100 (sm_90), without a GPU.

    PYTHONPATH=src:benchmarks python benchmarks/path_sass.py [--caps 0 64 80 96 128] [--fused]
        [--json OUT] [--dump DIR]

The path pass runs under a register cap (LaunchSettings.path_max_registers) far below the 240-odd
registers it would take, so what it costs at the cap is what it spills: its live state moved to
local memory (STL) and read back (LDL) around every call that needs the registers. Warp's NVRTC
compiles each cap's module here ahead of time (as benchmarks/kernel_cache.py does) as sm_90 PTX
and CUBIN. The CUBIN is what an H100 loads: its own records give registers and stack
(kernel_resources.py) and `cuobjdump -sass` its instructions: in all, local stores and loads
(STL / LDL: spills), global loads, MUFU and branches. ptxas -v on the PTX gives the spill bytes
(the CUDA toolkit's ptxas, which may be older than Warp's NVRTC: the PTX's ISA header is lowered
to what it reads; its register count is printed beside the cubin's as a check). These are static
counts (every branch once, a loop once): a change that removes spill instructions here removes
them from every warp that passes there, but the time is the GPU's to say (gpu_batch.py path-caps).
`--fused` probes the trace + path launch (LaunchSettings.path_fused) instead; `--dump DIR` keeps
each cap's .cu, .ptx and SASS for reading. 0 in --caps is no cap (the compiler's choice).
`--lines N` also builds the first cap with line info and prints, per fovray function, the
instructions inlined from it (inclusive: a function's callees count in it too) and its STL / LDL,
then the N source lines holding the most instructions (each at its innermost fovray line).
"""

from __future__ import annotations

import argparse
import collections
import glob
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import kernel_sass
from kernel_resources import kernel_resources
from kernel_sass import PADDING, SASS_OP, SOURCE_LINE
from ptx_count import cuobjdump

BLOCK = 128  # the renderer's launches (LaunchSettings.block_dim), part of a module's hash


def ptxas() -> str | None:
    found = shutil.which("ptxas")
    if found:
        return found
    hits = sorted(glob.glob("/usr/local/cuda*/bin/ptxas"))
    return hits[-1] if hits else None


def ptxas_info(tool: str, ptx: bytes, work: Path) -> dict:
    """ptxas -v's registers, stack frame and spill bytes of the forward entry in `ptx`."""
    version = subprocess.run([tool, "--version"], capture_output=True, text=True).stdout
    m = re.search(r"release (\d+)\.(\d+)", version)
    if m:  # this ptxas reads PTX ISA 9.x for CUDA 13.x; Warp's NVRTC may write a newer header
        ptx = re.sub(rb"^\.version \d+\.\d+", f".version {int(m.group(1)) - 4}.{m.group(2)}".encode(), ptx,
                     count=1, flags=re.M)
    (work / "k.ptx").write_bytes(ptx)
    info = subprocess.run([tool, "-arch=sm_90", "-v", str(work / "k.ptx"), "-o", str(work / "k.cubin")],
                          capture_output=True, text=True).stderr
    out = {}
    for block in info.split("Compiling entry function")[1:]:
        if "_cuda_kernel_forward" not in block.split("\n", 1)[0]:
            continue
        st, ld = (int(x) for x in re.search(r"(\d+) bytes spill stores, (\d+) bytes spill loads", block).groups())
        out = dict(ptxas_registers=int(re.search(r"Used (\d+) registers", block).group(1)),
                   ptxas_stack=int(re.search(r"(\d+) bytes stack frame", block).group(1)),
                   spill_store_bytes=st, spill_load_bytes=ld)
    if not out:
        raise SystemExit(f"ptxas gave no forward entry:\n{info[-2000:]}")
    return out


def probe(kernel, wp, tmp: Path, dump: Path | None, label: str) -> dict:
    """kernel_sass.probe's registers, stack and SASS counts at BLOCK, and ptxas -v's spill bytes
    from the same module's PTX (with `dump`: its CUDA source, PTX and SASS there)."""
    work = tmp / label
    work.mkdir()
    if dump:
        dump.mkdir(parents=True, exist_ok=True)
    row = kernel_sass.probe(kernel, BLOCK, cuobjdump(), wp, str(work / "cubin"),
                            str(dump / f"{label}.sass") if dump else None)
    wp.compile_aot_module(kernel.module, arch=90, module_dir=work / "ptx", use_ptx=True)
    ptx = next(work.rglob("*.ptx")).read_bytes().replace(b"\0", b"")
    tool = ptxas()
    if tool:
        row.update(ptxas_info(tool, ptx, work))
    if dump:
        for src in work.rglob("*.cu"):
            shutil.copy(src, dump / f"{label}.cu")
        (dump / f"{label}.ptx").write_bytes(ptx)
    return row


def by_function(kernel, wp, tmp: Path, top: int) -> None:
    """Instructions, STL and LDL by the fovray functions and lines they were inlined from
    (nvdisasm --print-line-info-inline: each instruction's chain of inlined frames)."""
    module = kernel.module
    wp.set_module_options({"block_dim": BLOCK, "lineinfo": True}, module=module)
    work = tmp / "lines"
    wp.compile_aot_module(module, arch=90, module_dir=work, use_ptx=False)
    cubin = next(work.rglob("*.cubin"))
    entry = next(k for k in kernel_resources(cubin) if k.startswith(kernel.get_mangled_name()))
    nvdisasm = os.path.join(os.path.dirname(cuobjdump()), "nvdisasm")
    text = subprocess.run([nvdisasm, "--print-line-info-inline", str(cubin)], capture_output=True, text=True).stdout
    root = str(Path(__file__).resolve().parents[1] / "src" / "fovray")
    sources: dict[str, list[str]] = {}

    def func_of(path: str, n: int) -> str:
        lines = sources.setdefault(path, Path(path).read_text().splitlines())
        d = next((lines[j] for j in range(n - 1, -1, -1) if lines[j].startswith("def ")), "def ?(")
        return d.split("(")[0].removeprefix("def ")

    funcs = collections.defaultdict(collections.Counter)
    lines = collections.defaultdict(collections.Counter)
    section, group, done = False, [], False
    for line in text.splitlines():
        if line.startswith("//----") and ".text." in line:
            section = line.split(".text.", 1)[1].split()[0] == entry
        elif section and "//## File" in line:
            if done:
                group, done = [], False
            group.append(line)
        elif section and SASS_OP.match(line) and not PADDING.search(line):
            done = True
            op = SASS_OP.match(line).group(1).split(".")[0]
            frames = [(m.group(1), int(m.group(2))) for m in (SOURCE_LINE.search(g) for g in group) if m]
            mine = [(f, n) for f, n in frames if os.path.realpath(f).startswith(root)]
            for name in {func_of(f, n) for f, n in mine} or {"(outside fovray)"}:
                funcs[name].update(("all", op))
            at = mine[0] if mine else ("(outside fovray)", 0)
            lines[at].update(("all", op))
    print("| function (inclusive) | SASS | STL | LDL |\n| --- | --- | --- | --- |")
    for name, c in sorted(funcs.items(), key=lambda kv: -kv[1]["all"]):
        print(f"| {name} | {c['all']} | {c['STL']} | {c['LDL']} |")
    print(f"\nthe {top} lines with the most instructions (innermost fovray frame):")
    for (f, n), c in sorted(lines.items(), key=lambda kv: -kv[1]["all"])[:top]:
        src = sources.get(f, [""] * n)[n - 1].strip() if n else ""
        print(f"  {c['all']:5d} (STL {c['STL']}, LDL {c['LDL']})  {os.path.basename(f)}:{n}: {src}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--caps", type=int, nargs="+", default=[0, 64, 80, 96, 128])
    ap.add_argument("--fused", action="store_true", help="the trace + path launch (path_fused) instead")
    ap.add_argument("--json")
    ap.add_argument("--dump")
    ap.add_argument("--lines", type=int, default=0)
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="path_sass_"))
    os.environ["WARP_CACHE_PATH"] = str(tmp / "cache")  # a scratch cache: nothing shared is touched
    import warp as wp

    from fovray.render.device import init_warp
    from fovray.render.path import path_kernel, trace_path_kernel

    init_warp()
    factory = trace_path_kernel if a.fused else path_kernel
    rows = {}
    try:
        for cap in a.caps:
            label = f"cap{cap or 'none'}"
            rows[label] = probe(factory(cap or None), wp, tmp, Path(a.dump) if a.dump else None, label)
        if a.lines:
            by_function(factory(a.caps[0] or None), wp, tmp, a.lines)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"| {'trace + path' if a.fused else 'path_trace'} cap | registers | stack B | spill st / ld B (ptxas) "
          f"| STL | LDL | LDG | SASS | warps/SM |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for label, r in rows.items():
        spill = f"{r['spill_store_bytes']} / {r['spill_load_bytes']}" if "spill_store_bytes" in r else "-"
        print(f"| {label[3:]} | {r['registers']} | {r['stack']} | {spill} | {r['stl']} | {r['ldl']} | {r['ldg']} "
              f"| {r['sass']} | {r['warps']} |")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
