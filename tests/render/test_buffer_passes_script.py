"""benchmarks/buffer_passes_quality.py, rehearsed on the CPU at a tiny size: one reference a
scene, the pass counts scored against it, the JSON rewritten whole after each scene."""

from __future__ import annotations

import json

from benchmark_scripts import load


def test_one_reference_scores_every_count(shared_scenes_dir, tmp_path):
    out = tmp_path / "bp.json"
    scene = shared_scenes_dir / "cornell_box"
    m = load("buffer_passes_quality")
    assert m.main([str(out), str(scene), "--width", "64", "--ref-spp", "2", "--history", "1",
                   "--metrics", "psnr", "--iterations", "default,5,1"]) == 0
    d = json.loads(out.read_text())
    assert not out.with_suffix(".tmp").exists()
    rows = {r["label"]: r["psnr"] for r in d["scenes"][0]["rows"]}
    assert list(rows) == ["full", "0.25 buffer_iterations=default", "0.25 buffer_iterations=5",
                          "0.25 buffer_iterations=1"]
    # 5 is the default's own count: the same frame, scored against the same reference
    assert rows["0.25 buffer_iterations=default"] == rows["0.25 buffer_iterations=5"]
    # one pass leaves the buffer's noise: a different frame (the Cornell box's periphery has walls)
    assert rows["0.25 buffer_iterations=1"] != rows["0.25 buffer_iterations=5"]
    assert d["ref_spp"] == 2 and d["history"] == 1
