"""fovray sweep (quality and speed over ratio x alpha) and fovray bench --peers, on the CPU.

Tiny on purpose: the built-in room at 32 x 32 per eye, 2 ratios x 2 alphas, 2 timed frames each.
FLIP / JOD / plot checks skip when their optional packages are not installed; missing packages are
also simulated (sys.modules entries set to None) to check the one-line message.
"""

from __future__ import annotations

import csv
import json
import math
import sys

import pytest

from fovray.errors import FovrayError

W = H = 32
RATIOS = (0.5, 0.1)
ALPHAS = (1.0, 4.0)
FAST = ["--width", str(W), "--height", str(H), "--device", "cpu", "--frames", "2", "--warmup", "1"]


def _have(*modules) -> bool:
    import importlib

    try:
        for m in modules:
            importlib.import_module(m)
    except Exception:
        return False
    return True


@pytest.fixture(scope="module")
def renderer(cpu_renderer):
    return cpu_renderer(W, H)


@pytest.fixture(scope="module")
def result(renderer):
    from fovray import sweep

    settings = sweep.sweep_settings(RATIOS, ALPHAS, blur=1.0)
    return sweep.run_sweep(renderer, settings, frames=2, warmup=1, progress=False, notice=None)


@pytest.fixture(scope="module")
def written(result, tmp_path_factory):
    from fovray import sweep

    out = tmp_path_factory.mktemp("sweep")
    return out, sweep.write_sweep(result, out)


# ---------------------------------------------------------------- outputs


def test_csv_has_one_row_per_setting_and_named_columns(written):
    out, _ = written
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    want = {"ratio", "alpha", "blur", "buffer_w", "buffer_h", "rays_primary", "rays_shadow", "ms", "speedup",
            "psnr_fovea", "psnr", "ssim_fovea", "ssim", "flip", "jod", "psnr_left", "psnr_right"}
    assert want <= set(rows[0])
    assert len(rows) == 1 + len(RATIOS) * len(ALPHAS)  # the full-resolution row first
    assert rows[0]["label"] == "full" and float(rows[0]["ratio"]) == 1.0
    grid = {(float(r["ratio"]), float(r["alpha"])) for r in rows[1:]}
    assert grid == {(r, a) for r in RATIOS for a in ALPHAS}
    for r in rows[1:]:
        # ratio is the ray budget (inset + buffer), gaze at the centre: the buffer follows from it
        assert int(r["rays_primary"]) == pytest.approx(float(r["ratio"]) * 2 * W * H, rel=0.15)
        assert int(r["rays_primary"]) > 0 and float(r["ms"]) > 0 and float(r["speedup"]) > 0


def test_json_header_and_eccentricity_curves(written):
    out, _ = written
    doc = json.loads((out / "sweep.json").read_text())  # strict JSON: no Infinity / NaN tokens
    h = doc["header"]
    assert h["scene"]["name"] == "default" and h["device"] == "cpu"
    assert h["display"]["per_eye"] == [W, H]
    assert h["fov_deg"]["vertical"] == pytest.approx(50.0)
    assert h["gaze"]["px"] == [[W / 2, H / 2], [W / 2, H / 2]]
    assert h["fovea_deg"] == 5.0
    n_bins = len(h["eccentricity_bins_deg"]["centres"])
    assert len(h["eccentricity_bins_deg"]["edges"]) == n_bins + 1
    assert len(doc["settings"]) == 1 + len(RATIOS) * len(ALPHAS)
    for s in doc["settings"]:
        curve = s["error_vs_eccentricity"]
        assert len(curve["rmse"]) == len(curve["rmse_left"]) == len(curve["rmse_right"]) == n_bins
    assert doc["settings"][0]["psnr"] is None  # inf (identical) is written as null in strict JSON
    assert all(v in (0.0, None) for v in doc["settings"][0]["error_vs_eccentricity"]["rmse"])


@pytest.mark.skipif(not _have("matplotlib"), reason="matplotlib not installed")
def test_plots_are_png(written):
    out, paths = written
    for name in ("quality_vs_ratio.png", "time_vs_ratio.png", "error_vs_eccentricity.png"):
        assert out / name in paths
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))  # written through temp files, none left behind


# ---------------------------------------------------------------- metric sanity


def test_full_row_is_identical_to_itself(result):
    full = result["settings"][0]
    assert full["psnr"] == math.inf and full["psnr_fovea"] == math.inf
    assert full["ssim"] == pytest.approx(1.0) and full["ssim_fovea"] == pytest.approx(1.0)
    assert full["speedup"] == 1.0
    if full["flip"] is not None:
        assert full["flip"] == 0.0
    if full["jod"] is not None:
        assert full["jod"] == pytest.approx(10.0, abs=1e-3)


def test_foveated_rows_are_worse_and_fewer_rays_is_worse(result):
    rows = {(r["ratio"], r["alpha"]): r for r in result["settings"][1:]}
    full = result["settings"][0]
    for r in rows.values():
        assert 5.0 < r["psnr"] < 60.0 and r["ssim"] < 1.0
        assert r["rays_primary"] < full["rays_primary"]
        if r["flip"] is not None:
            assert 0.0 < r["flip"] < 1.0
        if r["jod"] is not None:
            assert 0.0 < r["jod"] < 10.0
    for a in ALPHAS:
        hi, lo = rows[(max(RATIOS), a)], rows[(min(RATIOS), a)]
        assert hi["psnr"] > lo["psnr"] or hi["psnr_fovea"] > lo["psnr_fovea"], (a, hi, lo)


def test_eye_average(result):
    from fovray.sweep import mean_psnr as _mean_psnr

    r = result["settings"][1]
    assert min(r["psnr_left"], r["psnr_right"]) <= r["psnr"] <= max(r["psnr_left"], r["psnr_right"])
    assert _mean_psnr([math.inf, math.inf]) == math.inf
    assert _mean_psnr([math.inf, 20.0]) == pytest.approx(20.0 + 10 * math.log10(2))


# ---------------------------------------------------------------- CLI, validation, missing packages


@pytest.mark.parametrize("flag, value, needle", [
    ("--ratios", "0.5,abc", "ratio 'abc'"),
    ("--ratios", "0.5,1.5", "ratio '1.5'"),
    ("--ratios", "0.5,,0.1", "empty item"),
    ("--alphas", "1,0.5", "alpha '0.5'"),
    ("--alphas", "1,x", "alpha 'x'"),
])
def test_bad_lists_are_one_line_errors(flag, value, needle, tmp_path, capsys):
    from fovray.cli import main

    assert main(["sweep", *FAST, flag, value, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fovray: error:") and needle in err[0]
    assert not (tmp_path / "o").exists()


def test_parsers():
    from fovray.sweep import parse_alphas, parse_ratios, sweep_settings

    assert parse_ratios("0.5, 0.25,0.1") == [0.5, 0.25, 0.1]
    assert parse_alphas("1,2,MAR") == [1.0, 2.0, "mar"]
    with pytest.raises(FovrayError, match="twice"):
        parse_ratios("0.5,0.5")
    assert len(sweep_settings([0.5], [1, 2], blur=1.0, blur_off_too=True)) == 4
    assert len(sweep_settings([0.5], [1, 2], blur=0.0, blur_off_too=True)) == 2  # blur already off


def test_out_must_be_a_folder(tmp_path, capsys):
    from fovray.cli import main

    f = tmp_path / "file"
    f.write_text("keep me")
    assert main(["sweep", *FAST, "--ratios", "0.5", "--alphas", "1", "--out", str(f)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert f.read_text() == "keep me"


def test_cli_without_optional_packages(tmp_path, capsys, monkeypatch):
    """No flip-evaluator, pyfvvdp, matplotlib, tqdm, pyarrow: one line each, empty columns, no plots, exit 0."""
    from fovray.cli import main

    for m in ("flip_evaluator", "pyfvvdp", "matplotlib", "tqdm", "pyarrow"):
        monkeypatch.setitem(sys.modules, m, None)
    out = tmp_path / "o"
    assert main(["sweep", *FAST, "--ratios", "0.5", "--alphas", "2", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    for what, hint in (("FLIP skipped", "fovray[metrics]"), ("JOD skipped", "fovray[jod]"),
                       ("plots skipped", "fovray[metrics]"), ("progress bar off", "fovray[metrics]"),
                       ("rows.parquet and --resume off", "fovray[cluster]")):
        lines = [ln for ln in err.splitlines() if what in ln]
        assert len(lines) == 1 and lines[0].startswith("fovray: ") and hint in lines[0], err
    assert sorted(p.name for p in out.iterdir()) == ["sweep.csv", "sweep.json"]
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["flip"] for r in rows] == ["", ""] and [r["jod"] for r in rows] == ["", ""]
    assert rows[1]["psnr"] not in ("", "inf")


# ---------------------------------------------------------------- peers


@pytest.mark.skipif(not _have("embreex"), reason="embreex not installed (pip install 'fovray[peers]')")
def test_embree_peer_agrees_with_fovray(renderer):
    from fovray.peers import run_peers

    rows = run_peers(renderer, peers=("embree",), frames=1, warmup=0, notice=None)
    assert len(rows) == 1
    r = rows[0]
    assert r["rays"]["primary"] == 2 * W * H
    assert r["hit_mismatch"] < 0.01
    assert r["depth_rel_err_median"] < 1e-4
    assert r["shadow_rays_vs_fovray"] == pytest.approx(1.0, abs=0.01)


@pytest.mark.skipif(not _have("embreex"), reason="embreex not installed (pip install 'fovray[peers]')")
def test_bench_peers_json_and_skip_message(capsys, monkeypatch):
    from fovray.cli import main

    monkeypatch.setitem(sys.modules, "mitsuba", None)  # one peer missing: a line, not a failure
    assert main(["bench", *FAST, "--peers", "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    assert [p["peer"] for p in doc["peers"]] == ["embree"]
    assert doc["peers"][0]["hit_mismatch"] < 0.01
    lines = [ln for ln in cap.err.splitlines() if "peer mitsuba skipped" in ln]
    assert len(lines) == 1 and "fovray[peers]" in lines[0] and "Traceback" not in cap.err


def test_the_renderer_gets_its_foveation_back(renderer):
    from fovray import sweep

    before = renderer.foveation
    result = sweep.run_sweep(renderer, sweep.sweep_settings([0.5], [2]), frames=1, warmup=0, progress=False,
                             notice=None, metrics=("psnr", "ssim"))
    assert renderer.foveation is before
    assert [r["label"] for r in result["settings"]] == ["full", "r0.5 a2 b1"]
