"""One door into the package: `import fovray` lists its API without importing Warp, each name
comes from the module that defines it, and on a machine without a GPU the only device message is
fovray's own (issue 34 item 6)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

API = ("Renderer", "Foveation", "Frame", "select_device", "load_scene", "Scene", "HeadPose", "load_headset",
       "Headset", "FovrayError")
SRC = str(Path(__file__).resolve().parents[2] / "src")


def _python(code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=SRC)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)


def test_dir_lists_the_api_and_importing_fovray_loads_no_warp():
    out = _python("import json, sys, fovray\n"
                  "print(json.dumps({'dir': dir(fovray), 'warp': 'warp' in sys.modules}))")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert set(API) <= set(got["dir"]) and not got["warp"]


def test_every_listed_name_resolves_to_its_defining_module():
    import fovray

    for name in API:
        obj = getattr(fovray, name)
        assert obj.__module__.startswith("fovray."), (name, obj.__module__)
    with pytest.raises(AttributeError, match="no attribute 'pipeline'"):
        fovray.pipeline  # noqa: B018 -- the old second door is gone


def test_no_gpu_prints_fovrays_notice_and_not_warps():
    out = _python("import fovray\nprint(fovray.select_device('auto'))")
    assert out.returncode == 0, out.stderr
    assert "Warp CUDA warning" not in out.stderr and "Could not find or load" not in out.stderr
    from fovray.render.device import cuda_driver_present

    if cuda_driver_present():
        pytest.skip("a CUDA driver loads here: Warp has no missing-driver warning to print")
    assert out.stdout.strip() == "cpu"
    assert out.stderr.strip().splitlines() == ["fovray: no CUDA GPU found; rendering on the CPU (slow: keep "
                                               "resolutions small)"]


def test_device_cpu_prints_nothing():
    out = _python("import fovray\nprint(fovray.select_device('cpu'))")
    assert out.returncode == 0 and out.stdout.strip() == "cpu" and out.stderr == "", out.stderr
