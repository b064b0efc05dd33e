"""fovray's path tracer against Mitsuba 3 on the shared Cornell box, at a tiny size
(benchmarks/mitsuba_agreement.py measures it at full size). Slow: skipped unless mitsuba is
installed (the peers extra) and ../shared is present."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytest.importorskip("mitsuba")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))


@pytest.mark.slow
def test_cornell_box_agrees_with_mitsuba(shared_scenes_dir):
    spec = importlib.util.spec_from_file_location("mitsuba_agreement", Path(__file__).resolve().parents[2]
                                                  / "benchmarks" / "mitsuba_agreement.py")
    ma = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ma)
    from fovray.scene import load_scene

    scene = ma.lambertian(load_scene(str(shared_scenes_dir / "cornell_box")))
    lt = scene.lights[0]
    lt.position = (lt.position[0], lt.position[1] - 0.1, lt.position[2])  # off the ceiling: a tame variance
    f = ma.fovray_render(scene, 16, 1024, 1)
    m = ma.mitsuba_render(scene, 16, 1024, 1)
    # 16 x 16 at 1,024 spp measured 2.1 % against a 2.0 % noise floor (run 15); the box filter's
    # absence read 8 % and more
    assert abs(f.mean() / m.mean() - 1.0) < 0.02
    assert ma.rel_rmse(f, m, f[..., 0] >= 0.0) < 0.05
