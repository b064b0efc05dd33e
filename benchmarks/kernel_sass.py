"""One kernel's registers, stack, spills and static SASS for an H100 (sm_90), without a GPU.

    PYTHONPATH=src:benchmarks python benchmarks/kernel_sass.py MODULE KERNEL [--cap N ...] [--block B] [--dump FILE]

e.g. `fovray.render.accumulate accumulate_kernel --cap 0 64 80`. KERNEL is a kernel of MODULE,
or a factory of kernels by register cap (device.capped_kernel's callers: called with each
`--cap`, 0 meaning None); a plain kernel with a cap is rebuilt in a module of its own at that cap.
Warp's NVRTC compiles it as sm_90 CUBIN into a scratch cache (its ahead-of-time API, as
benchmarks/kernel_cache.py does; `--block` is the launch's block size, part of a module's
options), the cubin's own records give registers and stack (kernel_resources.py), and
`cuobjdump -sass` the instructions (ptx_count.py finds it): in all, by kind, global loads and
stores, local loads and stores (spills, or a stack array), MUFU (reciprocals, square roots) and
branches. A static count (both sides of a branch, a loop once): the executed count per warp is
Nsight Compute's, but a change that removes instructions here removes them there. `--dump`
writes the kernel's SASS for reading. `--lines N` also builds it with line info (nvdisasm, from
the nvidia-cuda-nvdisasm wheel beside cuobjdump) and prints the N source lines of MODULE's file
holding the most instructions (each instruction counted at the innermost line of that file it was
inlined from), and the instructions of each of its functions.
"""

from __future__ import annotations

import argparse
import collections
import glob
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from kernel_resources import kernel_resources, warps_per_sm
from ptx_count import cuobjdump

# shared with path_sass.py: nvdisasm's source-line comments, an instruction's opcode, and the
# padding (NOPs, the trailing branch to itself) that no thread executes
SOURCE_LINE = re.compile(r'//## File "([^"]*)", line (\d+)')
SASS_OP = re.compile(r"^\s*/\*[0-9a-f]{4,}\*/\s+(?:@!?U?P\w+\s+)?([A-Z][A-Z0-9_.]*)")
PADDING = re.compile(r"\b(NOP|BRA `?\(\.L_x_\d+\)`?\s*;\s*$)")


def sass_of(sass: str, kernel: str) -> list[str]:
    """The instruction lines of one function of `cuobjdump -sass` output (padding NOPs and the
    trailing BRA-to-self left out)."""
    out, inside = [], False
    for line in sass.splitlines():
        if "Function : " in line:
            inside = line.split("Function : ", 1)[1].strip() == kernel
        elif inside and SASS_OP.match(line) and not PADDING.search(line):
            out.append(line)
    return out


def kinds(lines: list[str]) -> collections.Counter:
    return collections.Counter(SASS_OP.match(s).group(1).split(".")[0] for s in lines)


def probe(kernel, block: int, tool: str, wp, cache: str, dump: str | None = None) -> dict:
    module = kernel.module
    wp.set_module_options({"block_dim": block}, module=module)
    out = os.path.join(cache, f"{module.name}_b{block}")
    wp.compile_aot_module(module, arch=90, module_dir=out, use_ptx=False)
    paths = sorted(glob.glob(os.path.join(out, "**", "*.cubin"), recursive=True))
    env = dict(os.environ, PATH=os.pathsep.join((os.path.dirname(tool), os.environ.get("PATH", ""))))
    for path in paths:
        res = kernel_resources(Path(path))
        names = [k for k in res if k.startswith(kernel.get_mangled_name())]
        if not names:
            continue
        sass = subprocess.run([tool, "-sass", path], capture_output=True, text=True, env=env).stdout
        lines = sass_of(sass, names[0])
        if dump:
            Path(dump).write_text("\n".join(lines) + "\n")
        k = kinds(lines)
        r = res[names[0]]
        return dict(kernel=names[0], registers=r["registers"], stack=r["stack_bytes"], sass=len(lines),
                    ldg=k["LDG"], stg=k["STG"], ldl=k["LDL"], stl=k["STL"], mufu=k["MUFU"], bra=k["BRA"],
                    warps=warps_per_sm(r["registers"], block), top=k.most_common(8))
    raise SystemExit(f"no cubin of {kernel.key} in {cache}")


def by_line(kernel, block: int, tool: str, wp, cache: str, source: str, top: int) -> None:
    """Static SASS instructions by line of `source` (line info: nvdisasm --print-line-info-inline)."""
    module = kernel.module
    wp.set_module_options({"block_dim": block, "lineinfo": True}, module=module)
    out = os.path.join(cache, f"{module.name}_b{block}_lines")
    wp.compile_aot_module(module, arch=90, module_dir=out, use_ptx=False)
    nvdisasm = os.path.join(os.path.dirname(tool), "nvdisasm")
    source = os.path.realpath(source)
    text = Path(source).read_text().splitlines()
    for path in sorted(glob.glob(os.path.join(out, "**", "*.cubin"), recursive=True)):
        names = [k for k in kernel_resources(Path(path)) if k.startswith(kernel.get_mangled_name())]
        if not names:
            continue
        out = subprocess.run([nvdisasm, "--print-line-info-inline", path], capture_output=True, text=True).stdout
        section, lines, group, done = False, collections.Counter(), [], False
        for line in out.splitlines():
            if line.startswith("//----") and ".text." in line:
                section = line.split(".text.", 1)[1].split()[0] == names[0]
            elif section and "//## File" in line:
                if done:
                    group, done = [], False
                group.append(line)
            elif section and SASS_OP.match(line) and "NOP" not in line:
                done = True
                mine = [int(m.group(2)) for m in (SOURCE_LINE.search(g) for g in group) if m and m.group(1) == source]
                lines[mine[0] if mine else 0] += 1
        funcs = collections.Counter()
        for n, k in lines.items():
            d = next((text[j] for j in range(n - 1, -1, -1) if text[j].startswith("def ")), "?") if n else "(elsewhere)"
            funcs[d.split("(")[0].removeprefix("def ")] += k
        print(f"{sum(lines.values())} instructions with line info; by function of {os.path.basename(source)}:")
        for f, k in funcs.most_common():
            print(f"  {k:5d}  {f}")
        print(f"the {top} lines with most:")
        for n, k in lines.most_common(top):
            print(f"  {k:5d}  {n:4d}: {text[n - 1].strip() if n else '(no line of this file)'}")
        return


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("module")
    ap.add_argument("kernel")
    ap.add_argument("--cap", type=int, nargs="*", default=None, help="register caps (0: none)")
    ap.add_argument("--block", type=int, nargs="*", default=[256], help="threads a block (Warp's default 256)")
    ap.add_argument("--dump", help="write the (first) kernel's SASS here")
    ap.add_argument("--lines", type=int, default=0, help="also the N source lines with most instructions")
    a = ap.parse_args()
    cache = tempfile.mkdtemp(prefix="kernel_sass_")
    os.environ["WARP_CACHE_PATH"] = cache  # before Warp starts: nothing lands in the user's cache
    import importlib

    import warp as wp

    from fovray.render.device import capped_kernel, init_warp

    init_warp(silence_native=True)
    tool = cuobjdump()
    if tool is None:
        raise SystemExit("no cuobjdump here (pip install -e '.[kernels]')")
    target = getattr(importlib.import_module(a.module), a.kernel)
    caps = a.cap if a.cap is not None else [None]
    print("| kernel | cap | block | registers | stack B | warps an SM | SASS | LDG / STG | LDL / STL | MUFU | BRA |"
          " commonest |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    try:
        for cap in caps:
            cap = cap or None
            if isinstance(target, wp.Kernel):
                kernel = target if cap is None else capped_kernel(target.func, target.key, cap)
            else:
                kernel = target(cap)
            for block in a.block:
                r = probe(kernel, block, tool, wp, cache, a.dump)
                a.dump = None
                top = ", ".join(f"{k} {n}" for k, n in r["top"])
                print(f"| {a.kernel} | {cap} | {block} | {r['registers']} | {r['stack']} | {r['warps']} "
                      f"({100 * r['warps'] // 64} %) | {r['sass']} | {r['ldg']} / {r['stg']} | "
                      f"{r['ldl']} / {r['stl']} | "
                      f"{r['mufu']} | {r['bra']} | {top} |", flush=True)
        if a.lines:
            by_line(kernel, a.block[0], tool, wp, cache, importlib.import_module(a.module).__file__, a.lines)
    finally:
        shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
