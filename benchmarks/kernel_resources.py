"""Registers and stack of every CUDA kernel in a kernel cache, read here, with no GPU.

    python benchmarks/kernel_cache.py DIR --arch 90 --defaults    # build the cache (minutes)
    python benchmarks/kernel_resources.py DIR [--json OUT]

Registers decide how many warps an SM keeps in flight to hide the BVH's latency, and a kernel at
its cap that spills shows it as stack. Both are fixed when NVRTC compiles the module, so a change
to a kernel's code can be checked against main's before any GPU lease: build both trees' caches
and compare the two listings. The figures come from each cubin's `.nv.info` section
(EIATTR_REGCOUNT, and EIATTR_MIN_STACK_SIZE for the stack): the REG and STACK columns that
`cuobjdump --dump-resource-usage` prints on a machine with the CUDA toolkit.
The warps an SM keeps at that count (128-thread blocks) follow. benchmarks/kernel_registers.py
asks ptxas -v instead (a downloaded ptxas), for the trace and shade variants' spill counts.
"""

from __future__ import annotations

import argparse
import math
import re
import struct
import sys
from pathlib import Path

EIATTR_MIN_STACK_SIZE = 0x12
EIATTR_REGCOUNT = 0x2F
EIFMT_HVAL, EIFMT_SVAL = 3, 4
BLOCK = 128  # threads a block, the renderer's launches
FORWARD = "_cuda_kernel_forward"  # Warp's suffix of a kernel's forward entry


def _sections(b: bytes):
    shoff = struct.unpack_from("<Q", b, 0x28)[0]
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", b, 0x3A)
    heads = [struct.unpack_from("<IIQQQQIIQQ", b, shoff + i * shentsize) for i in range(shnum)]
    names = heads[shstrndx][4]

    def name(h):
        return b[names + h[0]:b.index(b"\0", names + h[0])].decode()
    return [(name(h), h) for h in heads]


def _symbols(b: bytes, sections) -> list[str]:
    for name, h in sections:
        if name == ".symtab":
            strings = sections[h[6]][1][4]
            offsets = [struct.unpack_from("<I", b, h[4] + i * 24)[0] for i in range(h[5] // 24)]
            return [b[strings + o:b.index(b"\0", strings + o)].decode() for o in offsets]
    return []


def _attributes(b: bytes, offset: int, size: int):
    i = offset
    while i < offset + size:
        fmt, attr = b[i], b[i + 1]
        if fmt == EIFMT_SVAL:
            n = struct.unpack_from("<H", b, i + 2)[0]
            yield attr, b[i + 4:i + 4 + n]
            i += 4 + n
        elif fmt == EIFMT_HVAL:
            yield attr, b[i + 2:i + 4]
            i += 4
        else:
            i += 2


def kernel_resources(cubin: Path) -> dict[str, dict[str, int]]:
    """{forward kernel's symbol: {"registers": n, "stack_bytes": n}} of one cubin."""
    b = cubin.read_bytes()
    if b[:4] != b"\x7fELF":
        raise ValueError(f"{cubin} is not usable: allowed an ELF cubin")
    sections = _sections(b)
    symbols = _symbols(b, sections)
    out: dict[str, dict[str, int]] = {}
    for name, h in sections:
        if name != ".nv.info":
            continue
        for attr, data in _attributes(b, h[4], h[5]):
            if attr in (EIATTR_REGCOUNT, EIATTR_MIN_STACK_SIZE) and len(data) >= 8:
                sym, value = struct.unpack_from("<II", data)
                if symbols[sym].endswith(FORWARD):
                    key = "registers" if attr == EIATTR_REGCOUNT else "stack_bytes"
                    out.setdefault(symbols[sym], {})[key] = value
    return out


def base_name(symbol: str) -> str:
    """A forward kernel's name without Warp's hash of its code: the same kernel of two trees lines up."""
    return re.sub(r"_[0-9a-f]{8}$", "", symbol.removesuffix(FORWARD))


def warps_per_sm(registers: int, block: int = BLOCK) -> int:
    """Warps an sm_90 SM keeps resident at this many registers a thread, in whole blocks: 64 K
    registers, allocated per warp in units of 256, and at most 64 warps."""
    per_warp = 256 * math.ceil(32 * registers / 256)
    warps_per_block = block // 32
    return min(64 // warps_per_block, 65536 // (per_warp * warps_per_block)) * warps_per_block


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="kernel_resources.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("cache", type=Path, help="a kernel cache (benchmarks/kernel_cache.py DIR)")
    ap.add_argument("--json", type=Path, help="also write the listing here")
    a = ap.parse_args(argv)
    cubins = sorted(a.cache.rglob("*.cubin"))
    if not cubins:
        print(f"kernel cache {a.cache} is not usable: allowed a folder that kernel_cache.py --arch filled",
              file=sys.stderr)
        return 2
    table = {}
    for c in cubins:
        for symbol, r in kernel_resources(c).items():
            table[base_name(symbol)] = r
    try:
        for kernel, r in sorted(table.items()):
            n = r.get("registers")
            warps = f"{warps_per_sm(n):>3} warps a SM" if n else ""
            print(f"{kernel:<40} {n or '-':>4} registers {r.get('stack_bytes', 0):>6} B stack {warps}")
        sys.stdout.flush()
    except BrokenPipeError:  # `| head`: the reader has what it wanted
        sys.stdout = None
    if a.json:
        from fovray.outputs import json_bytes, write_atomic
        write_atomic(a.json, json_bytes(table))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
