"""benchmarks/kernel_sass.py: one kernel's registers, spills and static SASS for sm_90, built here
with no GPU. Closed-form oracles: a kernel that doubles one float loads once and stores once from
global memory and touches no local memory; one whose 32-float vector is indexed at run time keeps
it in local memory (LDL / STL)."""

from __future__ import annotations

import pytest
import warp as wp
from benchmark_scripts import load
from kernel_oracles import oracle_local_vector, oracle_module, oracle_plain


def _probe(kernel, where):
    script = load("kernel_sass")
    tool = load("ptx_count").cuobjdump()
    if tool is None:
        pytest.skip("no cuobjdump here: pip install -e '.[kernels]'")
    oracle_module()
    return script.probe(kernel, 256, tool, wp, str(where))


def test_a_plain_kernel_loads_and_stores_once_and_spills_nothing(tmp_path):
    r = _probe(oracle_plain, tmp_path)
    assert (r["ldg"], r["stg"], r["ldl"], r["stl"], r["stack"]) == (1, 1, 0, 0, 0)
    assert 1 <= r["registers"] <= 32 and r["sass"] > 2


def test_a_vector_indexed_at_run_time_lives_in_local_memory(tmp_path):
    r = _probe(oracle_local_vector, tmp_path)
    assert r["stack"] == 128 and r["ldl"] >= 1 and r["stl"] >= 1


def test_the_sass_listing_is_read_by_function():
    script = load("kernel_sass")
    text = """
        Function : k_a
        /*0000*/                   LDG.E R2, desc[UR4][R2.64] ;
        /*0010*/              @!P0 STG.E desc[UR4][R2.64], R5 ;
        /*0020*/                   EXIT ;
        /*0030*/                   BRA 0x30;
        /*0040*/                   NOP;
        Function : k_b
        /*0000*/                   MUFU.RCP R4, R4 ;
"""
    lines = script.sass_of(text, "k_a")
    assert dict(script.kinds(lines)) == {"LDG": 1, "STG": 1, "EXIT": 1, "BRA": 1}
    assert dict(script.kinds(script.sass_of(text, "k_b"))) == {"MUFU": 1}
