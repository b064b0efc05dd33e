"""Issue 34 (a newcomer's first hour, round two), points 3, 4, 5, 7, 9, 11 and 12; point 1 (Ctrl-C)
is test_interrupt_anywhere.py. CPU, tiny sizes."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from cli_checks import one_error
from fovray.cli import main

TINY = ["--width", "16", "--device", "cpu"]
PLANE_OBJ = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n"


# ---------------------------------------------------------------- 3. the first frame's message


@pytest.mark.parametrize("compiled", [True, False])
def test_a_slow_first_frame_is_said_to_be_compilation_and_cached(tmp_path, capsys, monkeypatch, compiled):
    import fovray.commands.render as render

    real = render.timed_first_frame
    monkeypatch.setattr(render, "SLOW_FRAME_MS", 0.0)
    monkeypatch.setattr(render, "timed_first_frame", lambda *a: (real(*a)[0], compiled))
    assert main(["render", *TINY, "--out", str(tmp_path / "o.png")]) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "first frame took" in ln]
    assert len(lines) == 1, err
    if compiled:
        assert "compiled its kernels" in lines[0] and "cached" in lines[0] and "next run" in lines[0]
    else:  # nothing new in the cache: not called compilation
        assert "compiled" not in lines[0] and "cached kernels" in lines[0]
    assert "about as long again" not in err  # the old claim: the timed frame took a fraction of it
    side = json.loads((tmp_path / "o.json").read_text())
    assert f"{side['frame_ms']:.3g} ms" in lines[0]  # the frame's own time, measured, beside it


def test_compilation_is_seen_in_warps_cache(monkeypatch):
    from fovray.commands import render

    counts = iter([5, 9])
    monkeypatch.setattr(render, "cache_entries", lambda: ("/cache", next(counts)))

    class R:
        device = "cpu"

        def render(self, **kw):
            pass

    ms, compiled = render.timed_first_frame(R(), None, None)
    assert compiled and ms >= 0


def test_a_fast_first_frame_says_nothing(tmp_path, capsys):
    assert main(["render", *TINY, "--out", str(tmp_path / "o.png")]) == 0
    assert "first frame took" not in capsys.readouterr().err


# ---------------------------------------------------------------- 4. defaults do not warn


def test_the_acuity_notice_is_only_for_what_the_user_chose():
    from fovray.commands.render import mar_message

    too_low = {"ratio": 0.25, "mar": {"min_ratio": 0.4, "violation": 1.3}}
    too_small = {"ratio": 0.25, "mar": {"min_ratio": 1.0, "violation": 2.0}}
    assert mar_message(too_low, ratio_chosen=False, size_chosen=False) is None
    assert mar_message(too_low, ratio_chosen=False, size_chosen=True) is None  # the ratio is the default's
    assert "--ratio 0.4 or more" in mar_message(too_low, ratio_chosen=True, size_chosen=False)
    assert mar_message(too_small, ratio_chosen=False, size_chosen=False) is None
    assert "at this size" in mar_message(too_small, ratio_chosen=False, size_chosen=True)


def test_the_default_command_does_not_warn_about_itself(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--device", "cpu"]) == 0  # the README's first command, as it is
    err = capsys.readouterr().err
    assert "acuity" not in err and "coarser" not in err, err
    assert (tmp_path / "fovray.png").is_file()


def test_a_ratio_the_user_chose_still_gets_the_notice(tmp_path, capsys):
    assert main(["render", "--width", "64", "--device", "cpu", "--ratio", "0.05", "--out", str(tmp_path / "o.png")]) == 0
    assert "acuity model" in capsys.readouterr().err


# ---------------------------------------------------------------- 5. typos get the nearest name


@pytest.mark.parametrize("argv,token", [
    (["render", "--widht", "32"], "did you mean --width?"),
    (["render", "--headset", "quest3"], "did you mean --preset NAME or --preset FILE.json?"),
    (["bench", "--ratoi", "0.5"], "did you mean --ratio?"),
    (["sweep", "--ratio", "0.5"], "did you mean --ratios?"),
    (["video", "--frams", "30"], "did you mean --frames?"),
    (["view", "--gaze-mod", "mouse"], "did you mean --gaze-mode?"),
    (["rendr"], "did you mean render?"),
    (["sweeep", "--width", "8"], "did you mean sweep?"),
])
def test_a_typo_gets_the_nearest_option_or_command(capsys, argv, token):
    one_error(main(argv), capsys.readouterr().err, token)


def test_an_option_of_another_command_says_which_take_it(capsys):
    err_code = main(["bench", "--out", "x.png"])
    one_error(err_code, capsys.readouterr().err, "bench does not use '--out' (render, sweep, video do)")


def test_no_suggestion_when_nothing_is_near(capsys):
    code = main(["render", "--zzzzqqq", "1"])
    err = capsys.readouterr().err
    one_error(code, err, "does not use '--zzzzqqq'")
    assert "did you mean" not in err


def test_a_preset_typo_names_the_nearest_preset(tmp_path, capsys):
    one_error(main(["render", "--preset", "quets3", *TINY, "--out", str(tmp_path / "o.png")]),
              capsys.readouterr().err, "did you mean quest3?")
    one_error(main(["sweep", "--preset", "vision_pro", "--out", str(tmp_path / "s")]), capsys.readouterr().err,
              "did you mean visionpro_class?")


def test_a_gaze_target_typo_names_the_nearest_target(tmp_path, capsys):
    one_error(main(["render", *TINY, "--fixate", "red_vase", "--out", str(tmp_path / "o.png")]),
              capsys.readouterr().err, "did you mean red_vase_top?")


# ---------------------------------------------------------------- 7. bench's passes add up


def test_bench_passes_sum_to_a_column_and_the_table_says_where_times_come_from(capsys):
    assert main(["bench", *TINY, "--frames", "2", "--warmup", "0", "--ratios", "0.5", "-q"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    head = lines[1].split()
    assert "=" in head and "passes" in head
    rows = [ln.split() for ln in lines[2:] if ln.startswith(("full", "ratio"))]
    assert len(rows) == 2
    k = lines[1].index("= passes")
    for row_line in lines[2:4]:
        cells = row_line[:k].split()
        passes = [float(c) for c in cells[-len([h for h in lines[1][:k].split()[3:]]):] if c != "-"]
        total = float(row_line[k:].split()[0])
        assert sum(passes) == pytest.approx(total, abs=0.002 * len(passes) + 1e-9)
    assert lines[-1].startswith("passes: median of") and "frame ms:" in lines[-1]


def test_bench_json_has_the_passes_sum(capsys):
    assert main(["bench", *TINY, "--frames", "2", "--warmup", "0", "--json", "-q"]) == 0
    for r in json.loads(capsys.readouterr().out)["rows"]:
        assert r["passes_sum_ms"] == pytest.approx(sum(r["passes_ms"].values()))


# ---------------------------------------------------------------- 9. licence names


def _scene(d, license_text=None, licence_file=None):
    d.mkdir()
    (d / "m.obj").write_text(PLANE_OBJ)
    doc = {"mesh": "m.obj", "camera": {"position": [0, 0, 3], "target": [0, 0, 0]}}
    if license_text is not None:
        doc["license"] = license_text
    (d / "scene.json").write_text(json.dumps(doc))
    if licence_file is not None:
        (d / "LICENSE.txt").write_text(licence_file)


def test_scenes_prints_the_licence_name_not_its_file(tmp_path, capsys):
    _scene(tmp_path / "a", "CC BY 3.0", "This is the Mitsuba version of ...\n")
    _scene(tmp_path / "b", "public domain (author's README: 'I hereby release it')")
    _scene(tmp_path / "c", None, "Creative Commons Legal Code\n\nCC0 1.0 Universal\n")
    _scene(tmp_path / "d", None, "Some words about where it came from.\n")
    _scene(tmp_path / "e")
    assert main(["scenes", str(tmp_path), "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert [rows[k]["licence"] for k in "abcde"] == ["CC BY 3.0", "public domain", "CC0", "see LICENSE.txt", None]
    assert rows["a"]["licence_file"] == "LICENSE.txt"
    assert main(["scenes", str(tmp_path)]) == 0
    table = capsys.readouterr().out
    a_line = next(ln for ln in table.splitlines() if ln.startswith("a "))
    assert "CC BY 3.0" in a_line and "LICENSE.txt" not in a_line


def test_the_shared_scenes_show_their_licences(shared_scenes_dir, capsys):
    assert main(["scenes", str(shared_scenes_dir), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert not any((r["licence"] or "").startswith("LICENSE") for r in rows)
    assert "CC BY 3.0" in {r["licence"] for r in rows}


# ---------------------------------------------------------------- 11. the fovea PSNR's inf


def test_fovea_psnr_inf_is_drawn_capped_with_a_note():
    from fovray.sweep.plots import quality_points

    rows = [{"ratio": 0.5, "psnr_fovea": math.inf}, {"ratio": 0.25, "psnr_fovea": 31.0},
            {"ratio": 0.1, "psnr_fovea": None}]
    pts, capped = quality_points(rows, "psnr_fovea")
    assert pts == [(0.25, 31.0)] and capped == [0.5]


def test_the_sweeps_plot_says_it_caps_alpha_1(tmp_path, capsys, monkeypatch):
    """At a headset's size alpha 1's fovea matches the reference exactly (inf dB); at this tiny size
    it does not, so the rows reaching the plot are given that inf, as the real ones carry it."""
    pytest.importorskip("matplotlib")
    from matplotlib.axes import Axes

    import fovray.sweep.plots as plots

    texts, seen = [], []
    real_text, real_plot = Axes.text, plots.plot_pngs

    def text(self, x, y, s, *a, **kw):
        texts.append(s)
        return real_text(self, x, y, s, *a, **kw)

    def plot_pngs(result):
        for r in result["settings"]:
            if r["foveated"] and r["alpha"] == 1:
                r["psnr_fovea"] = math.inf
                seen.append(r["ratio"])
        return real_plot(result)

    monkeypatch.setattr(Axes, "text", text)
    monkeypatch.setattr(plots, "plot_pngs", plot_pngs)
    assert main(["sweep", *TINY, "--frames", "1", "--warmup", "0", "--ratios", "0.5", "--alphas", "1,2",
                 "--metrics", "psnr,ssim", "--no-progress", "-q", "--out", str(tmp_path / "s")]) == 0
    capsys.readouterr()
    assert seen and plots.INF_NOTE in texts
    assert (tmp_path / "s" / "quality_vs_ratio.png").is_file()


# ---------------------------------------------------------------- 12. errors first, and named as given


@pytest.mark.parametrize("bad", [["--bins", "0"], ["--fovea-deg", "0"], ["--frames", "0"], ["--warmup", "-1"],
                                 ["--bvh", "zzz"], ["--ipd", "9"], ["--spp", "0"], ["--device", "zz"]])
def test_a_bad_sweep_option_is_the_only_line(tmp_path, capsys, bad):
    code = main(["sweep", "--preset", "quest3", "--width", "16", "--out", str(tmp_path / "s"), *bad])
    one_error(code, capsys.readouterr().err, bad[0].lstrip("-").split("-")[0])


@pytest.mark.parametrize("cmd,out", [("render", "o.png"), ("bench", None), ("video", "o.mp4")])
def test_a_bad_setting_comes_before_the_preset_notice(tmp_path, capsys, cmd, out):
    argv = [cmd, "--preset", "quest3", "--width", "24", "--device", "cpu", "--blur", "-1"]  # 24x26: even
    argv += ["--out", str(tmp_path / out)] if out else []
    if cmd == "video":
        argv += ["--frames", "2"]
    one_error(main(argv), capsys.readouterr().err, "blur")


def test_an_unwritable_output_names_the_users_path(tmp_path, capsys, monkeypatch):
    import tempfile

    def refuse(*a, **kw):
        raise PermissionError(13, "Permission denied", os.path.join(kw.get("dir", "."), ".o.png.x1y2.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    out = str(tmp_path / "o.png")
    code = main(["render", *TINY, "--out", out])
    err = capsys.readouterr().err
    one_error(code, err, out)
    assert ".tmp" not in err and "acuity" not in err


def test_write_atomic_names_the_output_not_its_temporary_file(tmp_path, monkeypatch):
    import tempfile

    from fovray.outputs import write_atomic

    monkeypatch.setattr(tempfile, "mkstemp", lambda **kw: (_ for _ in ()).throw(
        PermissionError(13, "Permission denied", str(tmp_path / ".o.png.abc.tmp"))))
    with pytest.raises(PermissionError) as e:
        write_atomic(tmp_path / "o.png", b"x")
    assert e.value.filename == str(tmp_path / "o.png")


@pytest.mark.skipif(not os.path.isdir("/sys") or os.access("/sys", os.W_OK) and os.geteuid() != 0,
                    reason="no read-only /sys to write into")
def test_render_into_sys_is_one_line_naming_the_path(tmp_path, capsys):
    code = main(["render", *TINY, "--out", "/sys/fovray-test.png"])
    err = capsys.readouterr().err
    one_error(code, err, "/sys/fovray-test.png")
    assert ".tmp" not in err
    assert not np.any([p.startswith(".fovray") for p in os.listdir("/sys")])
