"""benchmarks/kernel_resources.py reads registers and stack from cubins that NVRTC builds here,
with no GPU. Its oracle is a closed form: a 32-float local vector indexed at run time cannot live
in registers, so it sits on the stack, 32 x 4 = 128 bytes, while a kernel with no local array
has none."""

from __future__ import annotations

import json

import pytest
import warp as wp
from benchmark_scripts import load
from kernel_oracles import oracle_module


def _script():
    return load("kernel_resources")


def test_registers_and_stack_of_kernels_built_here(tmp_path, capsys):
    wp.compile_aot_module(oracle_module(), arch=90, module_dir=tmp_path / "m", use_ptx=False)
    out = tmp_path / "resources.json"
    assert _script().main([str(tmp_path), "--json", str(out)]) == 0
    table = json.loads(out.read_text())
    assert table["oracle_local_vector"]["stack_bytes"] == 128
    assert table["oracle_plain"]["stack_bytes"] == 0
    assert all(1 <= table[k]["registers"] <= 255 for k in ("oracle_plain", "oracle_local_vector"))
    assert "oracle_local_vector" in capsys.readouterr().out


def test_a_folder_without_cubins_is_one_line(tmp_path, capsys):
    assert _script().main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not usable" in err


def test_a_file_that_is_not_a_cubin_is_refused(tmp_path):
    (tmp_path / "x.cubin").write_bytes(b"not an elf")
    with pytest.raises(ValueError, match="is not usable"):
        _script().kernel_resources(tmp_path / "x.cubin")


def test_warps_a_sm_in_whole_blocks():
    """64 K registers an SM, allocated per warp in units of 256, at most 64 warps: at 80 registers
    a 128-thread block takes 4 x 2560, so 6 blocks fit (24 warps); at 108 (3,584 a warp) 4 do."""
    warps = _script().warps_per_sm
    assert [warps(r) for r in (32, 56, 80, 108, 255)] == [64, 36, 24, 16, 8]


def test_the_records_agree_with_cuobjdump(tmp_path):
    """An independent reader of the same cubin: cuobjdump -res-usage (the `kernels` extra)."""
    import re
    import subprocess

    tool = load("ptx_count").cuobjdump()
    if tool is None:
        pytest.skip("no cuobjdump here: pip install -e '.[kernels]'")
    wp.compile_aot_module(oracle_module(), arch=90, module_dir=tmp_path, use_ptx=False)
    (cubin,) = tmp_path.rglob("*.cubin")
    usage = subprocess.run([tool, "-res-usage", str(cubin)], capture_output=True, text=True).stdout
    rows = re.findall(r"Function (\w+_cuda_kernel_forward):\s*\n\s*REG:(\d+) STACK:(\d+)", usage)
    theirs = {k: (int(r), int(s)) for k, r, s in rows}
    ours = {k: (v["registers"], v["stack_bytes"]) for k, v in _script().kernel_resources(cubin).items()}
    assert len(ours) == 2 and ours == theirs
