"""Property-based fuzzing of the scene loaders (see scene_fuzz.py for the property).

A fixed, derandomised example budget keeps this short in CI; benchmarks/fuzz_loaders.py runs
the same strategies for as long as asked."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis", reason="hypothesis is in the 'test' extra")
from hypothesis import HealthCheck, given, settings  # noqa: E402

from scene_fuzz import check_load, gltf_case, obj_case, obj_lines, ply_case, scene_json_case  # noqa: E402

CI = settings(max_examples=120, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


def _run(case) -> None:
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        check_load(case(root), root)


@pytest.mark.slow
@CI
@given(gltf_case())
def test_fuzz_gltf(case):
    _run(case)


@CI
@given(obj_case())
def test_fuzz_obj(case):
    _run(case)


@CI
@given(ply_case())
def test_fuzz_ply(case):
    _run(case)


@CI
@given(scene_json_case())
def test_fuzz_scene_json(case):
    _run(case)


@CI
@given(obj_lines())
def test_obj_fast_check_passes_only_what_the_line_check_passes(lines):
    from fovray.errors import FovrayError
    from fovray.scene.trimesh_formats import check_obj_lines, normalise_lines, obj_fast_check

    lines = normalise_lines("\n".join(lines))
    ok, mtllib = obj_fast_check(lines)
    if ok:
        try:
            assert check_obj_lines(lines, "x.obj") == mtllib
        except FovrayError as e:
            raise AssertionError(f"the fast check passed what the line check refuses: {e}") from None
