"""`fovray render` / `fovray bench` from the command line (CPU, tiny images).

Most cases call fovray.cli.main([...]) in-process with capsys; two run the real entry point in a
subprocess to see that nothing (a traceback, Warp's banner) reaches the terminal beside the one line.
"""

from __future__ import annotations

import json
import math
import os
import stat
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import fovray
from fovray.cli import main
from fovray.foveation import log_max_radius

EYE_KEYS = {"name", "position", "forward", "up", "right", "vfov_deg", "width", "height"}
FOVEATION_KEYS = {"ratio", "alpha", "buffer", "L", "gaze_px", "lens", "blur", "inset"}


@pytest.fixture(scope="module")
def default_render(tmp_path_factory):
    """`fovray render --width 64 --out x.png` on the built-in scene (no scene argument, device auto)."""
    out = tmp_path_factory.mktemp("default") / "x.png"
    proc = subprocess.run([sys.executable, "-m", "fovray.cli", "render", "--width", "64", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    return out, proc


def test_default_scene_renders_png_and_sidecar(default_render):
    out, proc = default_render
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert out.is_file() and out.with_suffix(".json").is_file()
    img = Image.open(out)
    assert img.format == "PNG" and img.mode == "RGB"
    # 64 wide per eye; the default camera has no aspect: 4:3 -> 48 high; both eyes side by side
    assert img.size == (128, 48)
    a = np.asarray(img)
    assert a.std() > 10, "the default room should not render flat"
    assert not np.array_equal(a[:, :64], a[:, 64:]), "the two eyes see the room from different places"
    assert str(out) in proc.stdout


def test_sidecar_has_the_documented_fields(default_render):
    out, proc = default_render
    side = json.loads(out.with_suffix(".json").read_text())
    for key in ("eyes", "scene", "lights", "device", "bvh", "rays", "timings_ms", "fovray", "foveation"):
        assert key in side, key
    assert side["fovray"] == fovray.__version__
    assert side["device"] == "cpu"  # no GPU here: auto falls back to the CPU

    eyes = side["eyes"]
    assert [e["name"] for e in eyes] == ["left", "right"]
    for e in eyes:
        assert EYE_KEYS <= set(e)
        assert (e["width"], e["height"]) == (64, 48)
        for k in ("forward", "up", "right"):
            assert np.linalg.norm(e[k]) == pytest.approx(1.0)
        assert np.dot(e["forward"], e["up"]) == pytest.approx(0.0, abs=1e-12)
        assert e["vfov_deg"] == pytest.approx(50.0)  # the built-in camera's
    sep = np.subtract(eyes[1]["position"], eyes[0]["position"])
    np.testing.assert_allclose(sep, 0.063 * np.asarray(eyes[0]["right"]), atol=1e-12)

    sc = side["scene"]
    assert {"path", "triangles", "bounds"} <= set(sc)
    assert sc["path"] is None and sc["triangles"] > 100
    lo, hi = np.asarray(sc["bounds"])
    assert lo.shape == (3,) and np.all(lo < hi)

    assert len(side["lights"]) == 2 and {lt["type"] for lt in side["lights"]} == {"point", "directional"}
    assert isinstance(side["bvh"], dict)

    fov = side["foveation"]
    assert FOVEATION_KEYS <= set(fov)
    w, h = fov["buffer"]  # solved from the ray budget (foveation.solve_buffer)
    assert fov["ratio"] == fov["budget"] == 0.25
    assert fov["buffer_ratio"] == pytest.approx(w * h / (64 * 48))
    assert fov["rays_per_display_pixel"] == pytest.approx(side["rays"]["primary"] / (2 * 64 * 48))
    assert fov["gaze_px"] == [[32.0, 24.0], [32.0, 24.0]]
    assert fov["L"] == [pytest.approx(log_max_radius(64, 48, (32.0, 24.0)))] * 2
    assert fov["alpha"] >= 1.0
    assert fov["blur"] == 1.0
    assert fov["lens"]["name"] == "none"

    rays = side["rays"]
    assert set(rays) >= {"primary", "shadow"}
    # buffer + inset: at most every texel and every pixel centre within two pixels of the inset's radius
    ys, xs = np.mgrid[0:48, 0:64] + 0.5
    gx, gy = fov["gaze_px"][0]
    near = int(((xs - gx) ** 2 + (ys - gy) ** 2 < (max(fov["inset"]["radius_px"]) + 2) ** 2).sum())
    assert 0 < rays["primary"] <= 2 * (w * h + near)
    assert 0 <= rays["shadow"] <= 2 * rays["primary"]  # two lights: at most two shadow rays per hit
    assert side["timings_ms"]["frame"] > 0
    assert all(v >= 0 for v in side["timings_ms"].values())


def test_cli_image_equals_the_python_api_render(default_render):
    from fovray.render import Foveation, Renderer
    from fovray.scene import default_scene

    out, _ = default_render
    r = Renderer(default_scene(), width=64, device="cpu", notice=None, foveation=Foveation())
    assert np.array_equal(np.asarray(Image.open(out)), r.render().image)


def test_output_files_follow_the_umask(default_render):
    # written through a temporary file, then renamed: the result must still be an ordinary file
    # (readable by others under the usual 022 umask), not the temporary file's private 0600
    out, _ = default_render
    umask = os.umask(0)
    os.umask(umask)
    for p in (out, out.with_suffix(".json")):
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask, p


def test_no_inset_traces_every_texel(tmp_path):
    sides = {}
    for flag in ([], ["--no-inset"]):
        out = tmp_path / f"i{len(flag)}.png"
        assert main(["render", "--width", "64", "--height", "48", "--device", "cpu", "--alpha", "1",
                     "--buffer", "32x24", "--map", "classic", "--out", str(out)] + flag) == 0
        sides[bool(flag)] = json.loads(out.with_suffix(".json").read_text())
    on, off = sides[False], sides[True]
    assert on["foveation"]["inset"]["enabled"] and not off["foveation"]["inset"]["enabled"]
    assert all(r > 2 for r in on["foveation"]["inset"]["radius_px"])
    assert off["foveation"]["inset"]["radius_px"] == [0.0, 0.0]
    w, h = off["foveation"]["buffer"]
    assert on["rays"]["primary"] < off["rays"]["primary"] <= 2 * w * h


@pytest.mark.parametrize("full", [False, True])
def test_aov_files_have_display_and_buffer_shapes(tmp_path, capsys, full):
    out = tmp_path / "a.png"
    argv = ["render", "--width", "32", "--height", "24", "--device", "cpu", "--out", str(out),
            "--aov", "depth,normal,albedo,position,material,color", "--alpha", "2"]
    assert main(argv + (["--full"] if full else [])) == 0
    side = json.loads(out.with_suffix(".json").read_text())
    channels = {"depth": 1, "normal": 3, "albedo": 3, "position": 3, "material": 1, "color": 3}
    aov = {}
    for name, c in channels.items():
        aov[name] = np.load(tmp_path / f"a.{name}.npy")
        assert aov[name].shape == (24, 64, c), name
        lp = tmp_path / f"a.lp.{name}.npy"
        if full:
            assert not lp.exists()
        else:
            w, h = side["foveation"]["buffer"]
            assert np.load(lp).shape == (h, 2 * w, c), name
    assert aov["material"].dtype == np.int32
    # the files agree with each other and with the sidecar's eyes
    hit = aov["material"][..., 0] >= 0
    assert np.all(np.isinf(aov["depth"][~hit, 0])) and np.all(np.isnan(aov["position"][~hit]))
    for k, e in enumerate(side["eyes"]):
        half = slice(k * 32, (k + 1) * 32)
        hk = hit[:, half]
        d = np.linalg.norm(aov["position"][:, half][hk] - np.asarray(e["position"]), axis=-1)
        np.testing.assert_allclose(aov["depth"][:, half][hk][:, 0], d, rtol=1e-4)
    # colour is the linear radiance the PNG shows, before exposure and tone mapping: through the
    # display transform the sidecar records (its numpy twin), it is the PNG
    assert aov["color"].dtype == np.float32 and aov["color"].min() >= 0.0
    from fovray.display.transform import DisplaySettings

    png = np.asarray(Image.open(out)).astype(np.float64)
    shown = DisplaySettings(side["display_transform"]["tonemap"], side["display_transform"]["exposure"])
    assert np.abs(shown.apply(aov["color"]).astype(np.float64) - png).max() <= 1.0
    assert side["foveation"]["alpha"] == (None if full else 2.0)


# ---------------------------------------------------------------------------------------------
# Bad input: exit code 2, one line on stderr naming the value, no traceback
# ---------------------------------------------------------------------------------------------


def _run_bad(capsys, argv):
    code = main(argv)
    cap = capsys.readouterr()
    return code, cap.err, cap.out


def _assert_one_line_error(code, err, token):
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("fovray: error: "), lines[0]
    assert token.lower() in lines[0].lower(), (token, lines[0])


BAD = [
    (["--width", "0"], "width 0"),
    (["--width", "100000"], "100000"),
    (["--height", "3"], "height 3"),
    (["--ipd", "-0.01"], "-0.01"),
    (["--ratio", "0"], "ratio 0"),
    (["--ratio", "1.5"], "1.5"),
    (["--ratio", "nan"], "nan"),
    (["--alpha", "0.5"], "0.5"),
    (["--alpha", "sharp"], "sharp"),
    (["--gaze", "1.5,0.5"], "1.5"),
    (["--gaze", "0.5"], "0.5"),
    (["--gaze-right", "0.5,-1"], "-1"),
    (["--lens", "fisheye"], "fisheye"),
    (["--lens", "0.1,x"], "0.1,x"),
    (["--buffer", "1x1"], "(1, 1)"),
    (["--blur", "-1"], "-1"),
    (["--preset", "vive"], "vive"),
    (["--vfov", "0"], "0"),
    (["--bvh", "kd"], "kd"),
    (["--fixate", "0,0,5"], "0.0, 0.0, 5.0"),
    (["--fixate", "nowhere"], "nowhere"),
    (["--camera", "1,2,3"], "1,2,3"),
    (["--aov", "shadows"], "shadows"),
]


@pytest.mark.parametrize("args,token", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_render_input_is_one_line_and_exit_2(tmp_path, capsys, args, token):
    out = tmp_path / "o.png"
    code, err, _ = _run_bad(capsys, ["render", "--width", "16", "--device", "cpu", "--out", str(out)] + args)
    _assert_one_line_error(code, err, token)
    assert not any(tmp_path.iterdir()), "nothing may be written for bad input"


def test_unknown_device(tmp_path, capsys):
    code, err, _ = _run_bad(capsys, ["render", "--width", "16", "--device", "tpu", "--out", str(tmp_path / "o.png")])
    _assert_one_line_error(code, err, "'tpu'")


def test_nonexistent_scene(tmp_path, capsys):
    missing = tmp_path / "missing.glb"
    code, err, _ = _run_bad(capsys, ["render", str(missing), "--device", "cpu", "--out", str(tmp_path / "o.png")])
    _assert_one_line_error(code, err, "missing.glb")


@pytest.mark.parametrize("content", [b"this is not a glb file at all\n" * 4, b"glTF\x02\x00\x00\x00\xff\xff\xff\x7fJSON",
                                     bytes(range(256))])
def test_corrupt_scene_file(tmp_path, capsys, content):
    bad = tmp_path / "garbage.glb"
    bad.write_bytes(content)
    code, err, _ = _run_bad(capsys, ["render", str(bad), "--device", "cpu", "--out", str(tmp_path / "o.png")])
    _assert_one_line_error(code, err, "garbage.glb")


def test_bad_output_paths(tmp_path, capsys):
    code, err, _ = _run_bad(capsys, ["render", "--width", "16", "--device", "cpu", "--out", str(tmp_path / "o.jpg")])
    _assert_one_line_error(code, err, "o.jpg")
    code, err, _ = _run_bad(capsys, ["render", "--width", "16", "--device", "cpu", "--out", str(tmp_path / "no" / "o.png")])
    _assert_one_line_error(code, err, "no")


PLANE_OBJ = """v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
f 1 2 3
f 1 3 4
"""


@pytest.mark.parametrize("out_name,victim", [("scene.png", "scene.json"), ("wood.png", "wood.png"),
                                             ("plane.png", "plane.json")])
def test_output_that_would_overwrite_an_input_file(tmp_path, capsys, out_name, victim):
    """scene.json + plane.obj (+ a texture-like wood.png beside them): none may be overwritten by
    the PNG, its sidecar or the AOVs, and nothing at all is written when one would be."""
    (tmp_path / "plane.obj").write_text(PLANE_OBJ)
    (tmp_path / "scene.json").write_text(json.dumps({"mesh": "plane.obj", "camera": {"position": [0, 0, 3],
                                                                                      "target": [0, 0, 0]}}))
    (tmp_path / "wood.png").write_bytes(b"\x89PNG not really")
    (tmp_path / "plane.json").write_text("{}")  # any json beside the scene counts as an input
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    code, err, _ = _run_bad(capsys, ["render", str(tmp_path / "scene.json"), "--width", "16", "--device", "cpu",
                                     "--out", str(tmp_path / out_name)])
    _assert_one_line_error(code, err, victim)
    assert "overwrite" in err
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert after == before
    # the same scene renders fine to a fresh name beside it
    assert main(["render", str(tmp_path / "scene.json"), "--width", "16", "--device", "cpu",
                 "--out", str(tmp_path / "render.png")]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("args,token", [(["--ratios", "0.5,x"], "'x' in --ratios"), (["--ratios", "1.5"], "1.5"),
                                        (["--frames", "0"], "frames 0")])
def test_bad_bench_input(capsys, args, token):
    code, err, _ = _run_bad(capsys, ["bench", "--width", "16", "--device", "cpu", "--frames", "1", "--warmup", "0"] + args)
    _assert_one_line_error(code, err, token)


@pytest.mark.parametrize("args,token", [(["missing_scene.glb"], "missing_scene.glb"), (["--ratio", "nan"], "nan")])
def test_bad_input_in_a_real_process(tmp_path, args, token):
    """The installed entry point: exit status 2, exactly one line on stderr, nothing on stdout."""
    proc = subprocess.run([sys.executable, "-m", "fovray.cli", "render", "--device", "cpu",
                           "--out", str(tmp_path / "o.png")] + args,
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    _assert_one_line_error(proc.returncode, proc.stderr, token)
    assert proc.stdout == ""


# ---------------------------------------------------------------------------------------------
# bench
# ---------------------------------------------------------------------------------------------


def test_bench_json_full_and_one_ratio(capsys):
    argv = ["bench", "--width", "48", "--height", "48", "--frames", "2", "--warmup", "1", "--ratios", "0.5", "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    rows = {r["label"]: r for r in doc["rows"]}
    assert set(rows) == {"full", "ratio 0.5"}
    full, fov = rows["full"], rows["ratio 0.5"]
    assert not full["foveated"] and fov["foveated"]
    assert full["rays"]["primary"] == 2 * 48 * 48
    w, h = fov["buffer"]
    assert fov["ratio"] == 0.5  # the ray budget; the buffer follows from it
    # the inset's pixels and the buffer's texels on the display: the budget, within a row of each eye
    frac = fov["rays"]["primary"] / full["rays"]["primary"]
    assert abs(frac - 0.5) <= 2 * w / full["rays"]["primary"], frac
    assert fov["inset_px"][0] > 0
    assert fov["ray_fraction"] == pytest.approx(frac)
    for r in doc["rows"]:
        assert r["frame_ms"] > 0 and math.isfinite(r["fps"])
    assert doc["header"]["device"] == "cpu" and doc["header"]["display"] == "2x48x48"
