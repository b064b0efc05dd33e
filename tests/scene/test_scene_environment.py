"""scene.json's "environment": uniform radiance, an .exr or .hdr map scaled, and bad values refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fovray.errors import FovrayError
from fovray.scene import load_scene

OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def _scene(tmp_path, env):
    (tmp_path / "m.obj").write_text(OBJ)
    (tmp_path / "scene.json").write_text(json.dumps({"mesh": "m.obj", "environment": env}))
    return load_scene(str(tmp_path / "scene.json"))


def _write_hdr(path, rgb):
    """A flat (uncompressed) Radiance RGBE file of a (h, w, 3) image."""
    h, w = rgb.shape[:2]
    m = rgb.max(axis=2)
    e = np.where(m > 0, np.floor(np.log2(np.maximum(m, 1e-30))) + 1, 0)
    mant = np.where(m[..., None] > 0, rgb / np.ldexp(1.0, e.astype(int) - 8)[..., None], 0)
    px = np.concatenate([np.clip(mant, 0, 255), np.where(m > 0, e + 128, 0)[..., None]], axis=2).astype(np.uint8)
    path.write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n" + f"-Y {h} +X {w}\n".encode() + px.tobytes())


def test_uniform_radiance(tmp_path):
    s = _scene(tmp_path, {"radiance": [1.0, 0.5, 0.25]})
    assert s.environment.radiance == (1.0, 0.5, 0.25) and s.environment.map is None


def test_hdr_map_scaled(tmp_path):
    img = np.array([[[1.0, 2.0, 4.0], [0.5, 0.25, 0.125]]], np.float32)
    _write_hdr(tmp_path / "sky.hdr", img)
    s = _scene(tmp_path, {"map": "sky.hdr", "radiance": 2.0})
    assert s.environment.radiance == (2.0, 2.0, 2.0)
    np.testing.assert_allclose(s.environment.map, img, rtol=0.02)
    assert any(p.endswith("sky.hdr") for p in s.input_files)


def test_exr_map(tmp_path):
    import OpenEXR

    img = np.random.default_rng(0).random((3, 6, 3)).astype(np.float32)
    with OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, {"RGB": img}) as f:
        f.write(str(tmp_path / "sky.exr"))
    s = _scene(tmp_path, {"map": "sky.exr"})
    np.testing.assert_array_equal(s.environment.map, img)


@pytest.mark.parametrize("env", [{"radiance": [1, -1, 0]}, {"map": "sky.png"}, {"colour": [1, 1, 1]}, [1, 1, 1], {}])
def test_bad_environment_is_one_error(tmp_path, env):
    with pytest.raises(FovrayError):
        _scene(tmp_path, env)
