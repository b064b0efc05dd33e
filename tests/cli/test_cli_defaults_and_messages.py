"""A new user's first hour (issue 14): presets with one size, bench on the CPU, missing scenes,
devices, the MAR message, refused options, first-frame time, --quiet/--verbose/--json, `fovray
scenes`, EXR AOVs and their documentation. CPU, tiny images."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from fovray.cli import build_parser, main
from fovray.commands.render import mar_message
from cli_checks import one_error as _one_error

PLANE_OBJ = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n"
PLANE_SCENE = {"mesh": "plane.obj", "camera": {"position": [0, 0, 3], "target": [0, 0, 0]},
               "gaze_targets": [{"name": "centre", "position": [0, 0, 0]}]}


@pytest.fixture
def plane(tmp_path):
    """A plane that fills part of the view: some pixels hit, some miss."""
    d = tmp_path / "plane"
    d.mkdir()
    (d / "plane.obj").write_text(PLANE_OBJ)
    (d / "scene.json").write_text(json.dumps(PLANE_SCENE))
    (d / "LICENSE.txt").write_text("CC0\n")
    return d


# ---------------------------------------------------------------- 1. a preset with one size


def test_preset_with_one_size_keeps_aspect_and_field_of_view():
    from fovray.display.headset_file import load_headset
    from fovray.options import display_size

    q = load_headset("quest3").left  # the runtime's render target, 2064 x 2240 per eye
    ns = argparse.Namespace(preset="quest3", width=320, height=None, vfov=None)
    lines = []

    class Sink:
        def write(self, s):
            lines.append(s)

    h = round(320 * q.height / q.width)  # 347
    assert display_size(ns, Sink()) == (320, h, None)
    text = "".join(lines).strip()
    assert len(text.splitlines()) == 1 and f"320x{h}" in text and "field of view" in text and "kept" in text
    ns = argparse.Namespace(preset="quest3", width=None, height=h, vfov=None)
    assert display_size(ns, None) == (320, h, None)


def test_preset_with_one_size_renders_that_size(tmp_path, capsys):
    out = tmp_path / "q.png"
    assert main(["render", "--preset", "quest3", "--width", "32", "--device", "cpu", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert [ln for ln in err.splitlines() if "preset quest3 at 32x35 per eye" in ln]  # 2064 x 2240 scaled
    side = json.loads(out.with_suffix(".json").read_text())
    assert all((e["width"], e["height"]) == (32, 35) for e in side["eyes"])
    assert all(e["vfov_deg"] == pytest.approx(99.0) for e in side["eyes"])  # the runtime's +44 / -55 deg


def test_preset_with_both_sizes_must_keep_its_aspect(tmp_path, capsys):
    code = main(["render", "--preset", "quest3", "--width", "32", "--height", "64", "--device", "cpu",
                 "--out", str(tmp_path / "q.png")])
    _one_error(code, capsys.readouterr().err, "32x64")
    assert not any(tmp_path.iterdir())
    out = tmp_path / "ok.png"  # 32 * 2208 / 2064 = 34.2: 35 is within a pixel
    assert main(["render", "--preset", "quest3", "--width", "32", "--height", "35", "--device", "cpu", "-q",
                 "--out", str(out)]) == 0
    assert json.loads(out.with_suffix(".json").read_text())["eyes"][0]["height"] == 35


# ---------------------------------------------------------------- 2. bench on the CPU, progress


def test_bench_on_the_cpu_picks_size_and_frames_and_says_so(capsys, monkeypatch):
    import fovray.commands.bench as bench

    monkeypatch.setattr(bench, "CPU_BENCH_WIDTH", 24)
    monkeypatch.setattr(bench, "BENCH_BUDGET_S", 0.5)
    assert main(["bench", "--device", "cpu", "--warmup", "0", "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    picked = [ln for ln in cap.err.splitlines() if ln.startswith("fovray: bench on the CPU: 24x18 per eye")]
    assert len(picked) == 1, cap.err
    frames = doc["header"]["frames"]
    assert f"{frames} frames per setting" in picked[0] and 2 <= frames <= 50
    assert doc["header"]["display"] == "2x24x18"
    # stderr is not a terminal here: plain progress lines, the last one at the end
    progress = [ln for ln in cap.err.splitlines() if ln.startswith("fovray: bench: ")]
    assert progress and progress[-1].startswith("fovray: bench: 2/2 settings")


def test_bench_keeps_what_it_is_told(capsys):
    assert main(["bench", "--device", "cpu", "--width", "16", "--frames", "3", "--warmup", "0", "--json", "-q"]) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    doc = json.loads(cap.out)
    assert doc["header"]["frames"] == 3 and doc["header"]["display"] == "2x16x12"


def test_progress_lines_are_sparse_and_estimate_the_rest():
    import io

    from fovray.progress import Progress

    t = [0.0]
    out = io.StringIO()
    p = Progress(4, "bench", "setting", file=out, every_s=10.0, clock=lambda: t[0])
    seen = []
    for k in p.wrap(range(4)):
        seen.append(k)
        t[0] += 6.0  # each step takes 6 s: a line after 12 s, then at the end
    lines = out.getvalue().splitlines()
    assert seen == [0, 1, 2, 3]
    assert lines == ["fovray: bench: 2/4 settings, 12 s, about 12 s left", "fovray: bench: 4/4 settings, 24 s"]


def test_bench_help_explains_its_columns():
    text = build_parser()._subparsers._group_actions[0].choices["bench"].format_help()
    for word in ("ideal", "share", "rays", "speedup"):
        assert f"  {word} " in text


# ---------------------------------------------------------------- 3. a missing shared scene


def test_missing_shared_scene_says_where_scenes_come_from(tmp_path, capsys):
    code = main(["render", "../shared/scenes/no_such_room", "--device", "cpu", "--out", str(tmp_path / "o.png")])
    err = capsys.readouterr().err
    _one_error(code, err, "no_such_room")
    assert "../shared/scenes" in err and "built-in room" in err and "fovray render" in err


# ---------------------------------------------------------------- 4. devices


def test_explicit_cuda_without_that_gpu_is_an_error(tmp_path, capsys):
    from fovray.render.device import cuda_device_count

    n = cuda_device_count()
    for dev in (["cuda", "cuda:3"] if n == 0 else [f"cuda:{n}"]):
        code = main(["render", "--width", "16", "--device", dev, "--out", str(tmp_path / "o.png")])
        _one_error(code, capsys.readouterr().err, repr(dev))
    assert not any(tmp_path.iterdir())


def test_auto_falls_back_with_one_notice(tmp_path, capsys):
    from fovray.render.device import cuda_device_count

    if cuda_device_count():
        pytest.skip("a CUDA GPU is here: auto does not fall back")
    assert main(["render", "--width", "16", "--out", str(tmp_path / "o.png")]) == 0
    err = capsys.readouterr().err
    assert len([ln for ln in err.splitlines() if "no CUDA GPU found" in ln]) == 1


# ---------------------------------------------------------------- 5. the MAR message


def test_mar_message_only_when_the_model_is_not_met():
    assert mar_message({"ratio": 0.25}) is None  # alpha given: no fit
    assert mar_message({"ratio": 0.25, "mar": {"min_ratio": 0.1, "violation": 0.9}}) is None
    words = mar_message({"ratio": 0.25, "mar": {"min_ratio": 1.0, "violation": 2.23}})
    assert "no ratio below 1 meets the acuity model" in words and "coarser than the eye resolves" in words
    raise_it = mar_message({"ratio": 0.1, "mar": {"min_ratio": 0.2, "violation": 1.4}})
    assert "--ratio 0.2 or more" in raise_it


def test_small_render_says_it_once_in_words(tmp_path, capsys):
    assert main(["render", "--width", "32", "--device", "cpu", "--out", str(tmp_path / "o.png")]) == 0
    err = capsys.readouterr().err
    assert len([ln for ln in err.splitlines() if "acuity model" in ln]) == 1
    assert "worst spacing" not in err  # the jargon is for --verbose
    assert main(["render", "--width", "32", "--device", "cpu", "-v", "--out", str(tmp_path / "v.png")]) == 0
    assert "worst spacing/allowed" in capsys.readouterr().err


# ---------------------------------------------------------------- 6. options a command does not use


@pytest.mark.parametrize("cmd,opt", [("bench", ["--full"]), ("bench", ["--buffer", "8x8"]),
                                     ("sweep", ["--full"]), ("sweep", ["--ratio", "0.5"]),
                                     ("sweep", ["--alpha", "2"]), ("sweep", ["--buffer", "8x8"])])
def test_bench_and_sweep_refuse_options_they_do_not_use(tmp_path, capsys, cmd, opt):
    code = main([cmd, "--width", "16", "--device", "cpu", "--frames", "1"] + opt
                + (["--out", str(tmp_path / "s")] if cmd == "sweep" else []))
    _one_error(code, capsys.readouterr().err, f"{cmd} does not use '{opt[0]}'")
    assert not any(tmp_path.iterdir())


def test_bench_ratio_means_its_one_foveated_row_and_excludes_ratios(capsys):
    assert main(["bench", "--width", "16", "--device", "cpu", "--frames", "1", "--warmup", "0", "--ratio", "0.5",
                 "--json", "-q"]) == 0
    assert [r["label"] for r in json.loads(capsys.readouterr().out)["rows"]] == ["full", "ratio 0.5"]
    code = main(["bench", "--width", "16", "--device", "cpu", "--ratio", "0.5", "--ratios", "0.25"])
    _one_error(code, capsys.readouterr().err, "--ratios")


# ---------------------------------------------------------------- 7-8. first frame, --json, --quiet


def test_render_reports_first_frame_apart_from_the_frame(tmp_path, capsys):
    out = tmp_path / "o.png"
    assert main(["render", "--width", "24", "--device", "cpu", "--json", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)  # stdout is the JSON and nothing else
    side = json.loads(out.with_suffix(".json").read_text())
    for d in (doc, side):
        assert d["first_frame_ms"] > 0 and d["frame_ms"] > 0
    assert side["frame_ms"] == pytest.approx(side["timings_ms"]["frame"])
    assert doc["written"] == [str(out), str(out.with_suffix(".json"))]
    assert doc["frame_ms"] == pytest.approx(side["frame_ms"]) and doc["rays"] == side["rays"]
    assert main(["render", "--width", "24", "--device", "cpu", "--out", str(tmp_path / "m.png")]) == 0
    msg = capsys.readouterr().out
    assert "first frame" in msg and " ms " in msg


def test_quiet_prints_nothing_and_verbose_more(tmp_path, capsys):
    assert main(["render", "--width", "24", "--quiet", "--out", str(tmp_path / "q.png")]) == 0
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err == ""
    assert main(["render", "--width", "24", "--device", "cpu", "--verbose", "--out", str(tmp_path / "v.png")]) == 0
    assert "fovray: passes " in capsys.readouterr().err


@pytest.mark.parametrize("cmd", ["render", "bench", "sweep", "view", "scenes"])
def test_every_command_takes_quiet_and_verbose(cmd):
    p = build_parser()
    for flag in ("--quiet", "--verbose", "-q", "-v"):
        args = p.parse_args([cmd, flag])
        assert args.quiet or args.verbose
    with pytest.raises(SystemExit):
        p.parse_args([cmd, "-q", "-v"])


# ---------------------------------------------------------------- 9. fovray scenes


def test_scenes_lists_name_triangles_targets_and_licence(plane, capsys):
    (plane.parent / "loose.obj").write_text(PLANE_OBJ)
    (plane.parent / "notes.txt").write_text("not a scene")
    assert main(["scenes", str(plane.parent), "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(rows) == {"plane", "loose"}
    assert rows["plane"]["triangles"] == 2 and rows["plane"]["gaze_targets"] == ["centre"]
    assert rows["plane"]["licence"] == "CC0" and rows["loose"]["licence"] is None
    assert rows["plane"]["licence_file"] == "LICENSE.txt"
    assert main(["scenes", str(plane.parent)]) == 0
    table = capsys.readouterr().out
    assert "plane" in table and "centre" in table and "CC0" in table


def test_scenes_of_a_missing_folder(tmp_path, capsys):
    _one_error(main(["scenes", str(tmp_path / "none")]), capsys.readouterr().err, "none")


def test_scenes_default_is_the_shared_folder(shared_scenes_dir, capsys, monkeypatch):
    monkeypatch.chdir(shared_scenes_dir.parent)  # from shared/ itself, ../shared/scenes is shared/scenes
    assert main(["scenes", "--json"]) == 0
    names = {r["name"] for r in json.loads(capsys.readouterr().out)}
    assert names == {p.name for p in shared_scenes_dir.iterdir() if p.is_dir()}


# ---------------------------------------------------------------- 10-11. EXR, AOV documentation

ALL_AOVS = "depth,normal,albedo,position,material,color"
EXR_NAMES = {"depth": ["Z"], "normal": ["normal.X", "normal.Y", "normal.Z"],
             "albedo": ["albedo.R", "albedo.G", "albedo.B"], "position": ["position.X", "position.Y", "position.Z"],
             "material": ["material"], "color": ["R", "G", "B"]}


def _read_exr(path):
    OpenEXR = pytest.importorskip("OpenEXR")
    with OpenEXR.File(str(path), separate_channels=True) as f:
        return {k: np.array(v.pixels) for k, v in f.channels().items()}


def test_exr_round_trip_of_every_aov(plane, tmp_path):
    pytest.importorskip("OpenEXR")
    argv = ["render", str(plane / "scene.json"), "--width", "32", "--height", "24", "--device", "cpu", "-q",
            "--aov", ALL_AOVS]
    assert main(argv + ["--out", str(tmp_path / "n.png")]) == 0
    assert main(argv + ["--aov-format", "exr", "--out", str(tmp_path / "e.png")]) == 0
    assert sorted(p.name for p in tmp_path.glob("e.*")) == ["e.exr", "e.json", "e.lp.exr", "e.png"]
    for layout in ("", ".lp"):
        ch = _read_exr(tmp_path / f"e{layout}.exr")
        assert set(ch) == {c for names in EXR_NAMES.values() for c in names}
        for name, names in EXR_NAMES.items():
            ref = np.load(tmp_path / f"n{layout}.{name}.npy").astype(np.float32)
            got = np.stack([ch[c] for c in names], axis=-1)
            assert got.dtype == np.float32 and got.shape == ref.shape, name
            np.testing.assert_array_equal(got, ref, err_msg=name)  # inf and NaN included
    miss = np.load(tmp_path / "n.material.npy")[..., 0] < 0
    assert miss.any() and (~miss).any()
    assert np.all(np.isinf(_read_exr(tmp_path / "e.exr")["Z"][miss]))


def test_exr_without_aovs_is_the_linear_colour(tmp_path):
    pytest.importorskip("OpenEXR")
    assert main(["render", "--width", "24", "--device", "cpu", "-q", "--aov-format", "exr", "--out",
                 str(tmp_path / "c.png")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.exr", "c.json", "c.png"]
    ch = _read_exr(tmp_path / "c.exr")
    assert set(ch) == {"R", "G", "B"}
    from PIL import Image

    from fovray.display.transform import DisplaySettings

    png = np.asarray(Image.open(tmp_path / "c.png")).astype(float)
    rgb = np.stack([ch["R"], ch["G"], ch["B"]], -1)  # linear, before the display transform the PNG went through
    assert rgb.min() >= 0 and np.abs(DisplaySettings().apply(rgb).astype(float) - png).max() <= 1.0


def test_sidecar_documents_every_aov_and_the_files_agree(plane, tmp_path):
    out = tmp_path / "d.png"
    assert main(["render", str(plane / "scene.json"), "--width", "32", "--height", "24", "--device", "cpu", "-q",
                 "--aov", ALL_AOVS, "--out", str(out)]) == 0
    doc = json.loads(out.with_suffix(".json").read_text())["aovs"]
    assert doc["format"] == "npy" and doc["written"] == ALL_AOVS.split(",")
    for name in ALL_AOVS.split(","):
        layer = doc["layers"][name]
        assert {"space", "units", "range", "miss", "channels", "exr"} <= set(layer), name
        assert layer["exr"] == EXR_NAMES[name]
    a = {n: np.load(tmp_path / f"d.{n}.npy") for n in ALL_AOVS.split(",")}
    miss = a["material"][..., 0] < 0
    assert np.all(a["material"][miss] == -1) and doc["layers"]["material"]["miss"] == "-1"
    assert np.all(np.isinf(a["depth"][miss])) and doc["layers"]["depth"]["miss"] == "inf"
    assert np.all(np.isnan(a["position"][miss])) and doc["layers"]["position"]["miss"] == "NaN"
    for n in ("normal", "albedo"):
        assert np.all(a[n][miss] == 0) and doc["layers"][n]["miss"] == "0, 0, 0"
    hit = ~miss
    assert np.allclose(np.linalg.norm(a["normal"][hit], axis=-1), 1, atol=1e-5)
    assert 0 <= a["albedo"].min() and a["albedo"].max() <= 1 and 0 <= a["color"].min() and a["color"].max() <= 1
    assert math.isfinite(float(a["depth"][hit].max())) and a["depth"][hit].min() > 0


def test_a_slow_first_frame_says_what_follows(tmp_path, capsys, monkeypatch):
    import fovray.commands.render as render

    monkeypatch.setattr(render, "SLOW_FRAME_MS", 0.0)  # every frame is "slow"
    assert main(["render", "--width", "16", "--device", "cpu", "--out", str(tmp_path / "o.png")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "the first frame took" in ln]
    assert len(lines) == 1 and "a frame itself takes" in lines[0] and "cached" in lines[0]


def test_version_is_one_line_with_fovray_warp_and_python(capsys):
    import sys

    import fovray

    assert main(["--version"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    assert out[0].startswith(f"fovray {fovray.__version__} (warp-lang ") and sys.version.split()[0] in out[0]


@pytest.mark.slow
def test_python_dash_m_fovray_is_the_command_line():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "fovray", "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith("fovray "), out.stderr
    bad = subprocess.run([sys.executable, "-m", "fovray", "render", "--ratio", "7"], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "ratio" in bad.stderr, bad.stderr


@pytest.mark.parametrize("argv,token", [(["render", "--ratio", "7"], "ratio 7"), (["render", "--blur", "-1"], "blur"),
                                        (["render", "--bvh", "zzz"], "bvh"), (["render", "--width", "100000"], "width"),
                                        (["render", "--tile", "3"], "'none'"), (["bench", "--blur", "-1"], "blur"),
                                        (["video", "--blur", "9", "--frames", "2"], "blur"),
                                        (["video", "--spp", "4", "--frames", "2"], "--taa off"),
                                        (["sweep", "--motion", "pan", "--gt-spp", "0"], "spp 0")])
def test_a_bad_setting_is_the_only_line_even_where_the_device_falls_back(tmp_path, capsys, argv, token):
    """The default device is auto: on a machine without a GPU the Renderer's fallback notice must not
    come before the error (every setting is checked before the device is chosen)."""
    ext = {"video": ".mp4", "render": ".png", "sweep": ""}.get(argv[0])
    out = [] if ext is None else ["--out", str(tmp_path / f"o{ext}")]
    code = main(argv + out)
    _one_error(code, capsys.readouterr().err, token)
