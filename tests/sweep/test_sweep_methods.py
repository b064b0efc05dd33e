"""The sweep's method axis (--methods) and its iso-quality table (--iso-targets), on the CPU.

Tiny: the built-in room at 24 x 16 per eye, one timed frame, PSNR/SSIM only. The rays-to-target
interpolation is checked against closed forms: a metric linear in ln(rays) is interpolated exactly.
"""

from __future__ import annotations

import csv
import json
import math

import pytest

from fovray.errors import FovrayError

W, H = 24, 16
FAST = ["--width", str(W), "--height", str(H), "--device", "cpu", "--frames", "1", "--warmup", "0", "--no-progress"]


@pytest.fixture(scope="module")
def renderer(cpu_renderer):
    return cpu_renderer(W, H)


@pytest.fixture(scope="module")
def result(renderer):
    from fovray import sweep

    settings = sweep.sweep_settings([0.1, 0.5], ["mar"], methods=["kfr", "shaped"])
    return sweep.run_sweep(renderer, settings, frames=1, warmup=0, metrics=("psnr",), progress=False, notice=None)


# ---------------------------------------------------------------- the method axis


def test_each_method_sets_its_foveation_fields():
    from fovray.render import Foveation
    from fovray.sweep import METHODS, sweep_settings

    base = Foveation(lens="dk1", inset=False, shape="display", filter="gaussian")
    settings = sweep_settings([0.25, 0.1], [2.0], blur=0.5, methods=list(METHODS))
    assert [(s.method, s.ratio) for s in settings] == [(m, r) for m in METHODS for r in (0.25, 0.1)]
    want = {"kfr": (False, "classic", "display", "bilinear"), "classic": (True, "classic", "display", "bilinear"),
            "annular": (True, "annular", "display", "bilinear"), "shaped": (True, "annular", "isotropic", "bilinear"),
            "shaped+catmull-rom": (True, "annular", "isotropic", "catmull-rom"),
            "shaped+gaussian": (True, "annular", "isotropic", "gaussian")}
    assert set(want) == set(METHODS)
    for s in settings:
        f = s.foveation(base)
        assert (f.inset, f.map, f.shape, f.filter) == want[s.method]
        assert (f.enabled, f.ratio, f.alpha, f.blur, f.lens, f.buffer) == (True, s.ratio, 2.0, 0.5, "dk1", None)
        assert f.annular == (s.method not in ("kfr", "classic"))
    # no method: the sweep's own foveation keeps inset, map, shape and filter
    (plain,) = sweep_settings([0.25], [1.0])
    f = plain.foveation(base)
    assert plain.method is None and plain.label == "r0.25 a1 b1"
    assert (f.inset, f.map, f.shape, f.filter) == (False, "annular", "display", "gaussian")
    assert settings[0].label == "kfr r0.25 a2 b0.5"


def test_rows_are_what_the_renderer_traces_for_each_method(result, renderer):
    """Each row's buffer and rays are those of a frame rendered directly with the method's Foveation."""
    from fovray.render import Foveation
    from fovray.sweep import METHODS

    rows = [r for r in result["settings"] if r["foveated"]]
    assert [(r["method"], r["ratio"]) for r in rows] == [("kfr", 0.1), ("kfr", 0.5), ("shaped", 0.1), ("shaped", 0.5)]
    gaze = [(result["header"]["gaze"]["normalised"][0]), (result["header"]["gaze"]["normalised"][1])]
    for r in rows:
        assert (r["inset"], r["map"], r["shape"], r["filter"]) == tuple(METHODS[r["method"]][k] for k in
                                                                        ("inset", "map", "shape", "filter"))
        with renderer.settings(foveation=Foveation(ratio=r["ratio"], **METHODS[r["method"]])):
            frame = renderer.render(gaze=[tuple(g) for g in gaze])
            side = frame.sidecar()
        assert r["rays_primary"] == frame.rays["primary"]
        assert r["rays_per_pixel"] == pytest.approx(frame.rays["primary"] / (2 * W * H), rel=1e-12)
        assert [r["buffer_w"], r["buffer_h"]] == list(side["foveation"]["buffer"])
    kfr = next(r for r in rows if r["method"] == "kfr" and r["ratio"] == 0.5)
    assert kfr["buffer_w"] / kfr["buffer_h"] == pytest.approx(W / H, rel=0.15)  # display aspect
    full = result["settings"][0]
    assert full["method"] is None and full["rays_per_pixel"] == pytest.approx(full["rays_primary"] / (2 * W * H))


# ---------------------------------------------------------------- rays to reach a target


def test_rays_to_reach_is_exact_where_the_metric_is_linear_in_log_rays():
    from fovray.sweep.iso import AT_MOST, NOT_REACHED, REACHED, rays_to_reach

    a, b = 30.0, 2.5  # metric = a + b ln(rays): the interpolation is exact
    xs = [0.06, 0.09, 0.13, 0.18, 0.25, 0.35]
    pts = [(x, a + b * math.log(x)) for x in xs]
    for target in (a + b * math.log(0.07), a + b * math.log(0.2), a + b * math.log(0.34)):
        x, status = rays_to_reach(pts, target)
        assert status == REACHED and x == pytest.approx(math.exp((target - a) / b), rel=1e-12)
    # lower is better (FLIP): metric = c - d ln(rays)
    c, d = 0.02, 0.004
    x, status = rays_to_reach([(x, c - d * math.log(x)) for x in reversed(xs)], c - d * math.log(0.15), False)
    assert status == REACHED and x == pytest.approx(0.15, rel=1e-12)
    # at a swept budget exactly; below the fewest rays; beyond the most
    assert rays_to_reach(pts, a + b * math.log(0.13)) == (pytest.approx(0.13, rel=1e-12), REACHED)
    assert rays_to_reach(pts, pts[0][1]) == (0.06, REACHED)
    assert rays_to_reach(pts, pts[0][1] - 1.0) == (0.06, AT_MOST)
    assert rays_to_reach(pts, pts[-1][1] + 1e-9) == (None, NOT_REACHED)
    assert rays_to_reach([], 1.0) == (None, NOT_REACHED)
    # a frame identical to the reference (PSNR inf) right after a miss: reached by its rays, an upper bound
    assert rays_to_reach([(0.1, 30.0), (0.2, math.inf), (0.4, math.inf)], 40.0) == (0.2, AT_MOST)
    # missing values are left out; a dip after the first crossing does not move it
    x, _ = rays_to_reach([(0.1, 1.0), (0.2, None), (0.4, float("nan")), (0.8, 3.0), (1.6, 1.5)], 2.0)
    assert x == pytest.approx(math.sqrt(0.1 * 0.8), rel=1e-12)  # halfway in value: the geometric mean


def _fake_result(series):
    """A sweep result of two scenes: series {method: {group: [(rays, psnr), ...]}}."""
    rows = [{"foveated": False, "group": g} for g in ("s000-g000", "s001-g000")]
    for method, by_group in series.items():
        for g, pts in by_group.items():
            rows += [{"foveated": True, "group": g, "method": method, "alpha": 1.0, "alpha_source": "mar", "blur": 1.0,
                      "rays_per_pixel": x, "psnr": v, "jod": None} for x, v in pts]
    groups = [{"group": "s000-g000", "scene": {"name": "room"}}, {"group": "s001-g000", "scene": {"name": "cow"}}]
    return {"header": groups[0], "groups": groups, "settings": rows}


def test_iso_table_mean_worst_and_not_reached():
    from fovray.sweep.iso import AT_MOST, NOT_REACHED, REACHED, format_iso, iso_csv, iso_table, parse_iso_targets

    res = _fake_result({
        "kfr": {"s000-g000": [(0.1, 30.0), (0.4, 34.0)], "s001-g000": [(0.1, 28.0), (0.4, 31.0)]},
        "shaped": {"s000-g000": [(0.1, 32.0), (0.4, 36.0)], "s001-g000": [(0.1, 30.0), (0.4, 34.0)]},
    })
    iso = iso_table(res, parse_iso_targets("psnr=32,psnr=29"))
    assert iso["series"] == ["kfr", "shaped"] and iso["scenes"] == ["room", "cow"]
    by = {(r["series"], r["over"], r["scene"], r["target"]): r for r in iso["rows"]}
    # kfr, 32 dB: room halfway (geometric mean of 0.1 and 0.4 = 0.2), cow never
    assert by["kfr", "scene", "room", 32.0]["rays_per_pixel"] == pytest.approx(0.2, rel=1e-12)
    assert by["kfr", "scene", "cow", 32.0]["status"] == NOT_REACHED
    assert by["kfr", "mean", "", 32.0]["rays_per_pixel"] is None
    assert (by["kfr", "worst", "cow", 32.0]["status"], by["kfr", "worst", "cow", 32.0]["rays_per_pixel"]) == (NOT_REACHED, None)
    # kfr, 29 dB: room below the fewest rays (an upper bound), cow a third of the way in value
    cow = 0.1 * 4 ** (1 / 3)
    assert by["kfr", "scene", "room", 29.0]["status"] == AT_MOST
    assert by["kfr", "scene", "cow", 29.0]["rays_per_pixel"] == pytest.approx(cow, rel=1e-12)
    assert by["kfr", "mean", "", 29.0]["rays_per_pixel"] == pytest.approx((0.1 + cow) / 2, rel=1e-12)
    assert by["kfr", "mean", "", 29.0]["status"] == AT_MOST
    assert by["kfr", "worst", "cow", 29.0]["status"] == REACHED
    # shaped, 32 dB: room at its fewest rays exactly, cow halfway
    assert by["shaped", "scene", "room", 32.0]["rays_per_pixel"] == pytest.approx(0.1)
    assert by["shaped", "mean", "", 32.0]["rays_per_pixel"] == pytest.approx(0.15, rel=1e-12)
    assert by["shaped", "worst", "cow", 32.0]["rays_per_pixel"] == pytest.approx(0.2, rel=1e-12)
    md = format_iso(iso).splitlines()
    assert "| kfr | - (1/2) | - (cow) | <=0.129 | 0.159 (cow) |" in md
    assert any(line.startswith("| shaped | 0.150 | 0.200 (cow) |") for line in md)
    text = iso_csv(iso).decode().splitlines()
    assert text[0] == "series,method,over,scene,group,metric,target,rays_per_pixel,status,reached,of"
    assert len(text) == 1 + len(iso["rows"]) == 1 + 2 * 2 * (2 + 2)


# ---------------------------------------------------------------- bad input


def test_parsers():
    from fovray.sweep import IsoTarget, parse_iso_targets, parse_methods

    assert parse_methods(" KFR,shaped+Catmull-Rom ") == ["kfr", "shaped+catmull-rom"]
    assert parse_iso_targets("jod=9.5, JOD=9.7,psnr=33,flip=0.1") == [
        IsoTarget("jod", 9.5), IsoTarget("jod", 9.7), IsoTarget("psnr", 33.0), IsoTarget("flip", 0.1)]
    for text, needle in (("kfr,kfr", "appears twice"), ("kfr,foo", "method 'foo' in --methods is not usable: "
                                                                      "allowed kfr, classic, annular, shaped"),
                         ("kfr,", "empty item")):
        with pytest.raises(FovrayError, match=needle.replace("+", r"\+")):
            parse_methods(text)
    for text, needle in (("jod9.5", "METRIC=VALUE"), ("vmaf=90", "metric 'vmaf'"), ("jod=high", "not a number"),
                         ("jod=11", "out of range: allowed 0 < jod <= 10"), ("psnr=nan", "out of range"),
                         ("jod=9.5,jod=9.50", "appears twice")):
        with pytest.raises(FovrayError, match=needle):
            parse_iso_targets(text)


@pytest.mark.parametrize("args, needle", [
    (["--methods", "kfr,bogus"], "method 'bogus' in --methods is not usable: allowed kfr, classic, annular"),
    (["--methods", "shaped", "--iso-targets", "jod=12"], "iso target value '12' of jod"),
    (["--iso-targets", "ssim>0.9"], "iso target 'ssim>0.9'"),
    (["--methods", "shaped", "--iso-targets", "flip=0.1", "--metrics", "psnr"], "does not measure flip"),
    (["--methods", "kfr,shaped", "--shape", "display"], "--shape display is not usable with --methods"),
    (["--methods", "kfr", "--no-inset"], "--no-inset is not usable with --methods"),
    (["--methods", "kfr", "--motion", "pan"], "--motion is not usable with"),
])
def test_bad_methods_and_targets_are_one_line_errors(args, needle, tmp_path, capsys):
    from fovray.cli import main

    assert main(["sweep", *FAST, "--ratios", "0.5", *args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fovray: error:") and needle in err[0], err
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------- end to end


def test_cli_sweep_with_two_methods_writes_the_iso_table(tmp_path, capsys):
    from fovray.cli import main

    out = tmp_path / "o"
    assert main(["sweep", *FAST, "--methods", "kfr,shaped", "--ratios", "0.1,0.5", "--metrics", "psnr",
                 "--iso-targets", "psnr=1,psnr=150", "-q", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| series | PSNR 1 dB mean | PSNR 1 dB worst | PSNR 150 dB mean | PSNR 150 dB worst |" in printed
    assert "| kfr | <=" in printed and "| - | - (default) |" in printed
    for name in ("sweep.csv", "sweep.json", "iso.csv", "iso.json"):
        assert (out / name).is_file()
    assert not list(tmp_path.glob("*.partial"))
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["label"] for r in rows] == ["full", "kfr r0.1 mar b1", "kfr r0.5 mar b1", "shaped r0.1 mar b1",
                                          "shaped r0.5 mar b1"]
    assert [r["method"] for r in rows] == ["", "kfr", "kfr", "shaped", "shaped"]
    with open(out / "iso.csv", newline="") as f:
        iso_rows = list(csv.DictReader(f))
    doc = json.loads((out / "iso.json").read_text())
    assert len(iso_rows) == len(doc["rows"]) == 2 * 2 * 3  # series x targets x (scene, mean, worst)
    fewest = {m: min(float(r["rays_per_pixel"]) for r in rows if r["method"] == m) for m in ("kfr", "shaped")}
    for r in iso_rows:
        if r["target"] == "1.0":  # every budget reaches 1 dB: the fewest rays swept, an upper bound
            assert r["status"] == "at most" and float(r["rays_per_pixel"]) == pytest.approx(fewest[r["series"]])
        else:
            assert r["status"] == "not reached" and r["rays_per_pixel"] == ""


def test_iso_table_of_a_real_sweep_interpolates_between_its_rows(result):
    """Halfway (in value) between a series' two budgets, the rays needed are their geometric mean."""
    from fovray.sweep import iso_table
    from fovray.sweep.iso import IsoTarget

    checked = 0
    for method in ("kfr", "shaped"):
        lo, hi = sorted((r for r in result["settings"] if r["method"] == method), key=lambda r: r["rays_per_pixel"])
        if not hi["psnr"] > lo["psnr"]:
            continue  # not monotone at this size: nothing to interpolate
        iso = iso_table(result, [IsoTarget("psnr", (lo["psnr"] + hi["psnr"]) / 2)])
        row = next(r for r in iso["rows"] if r["series"] == method and r["over"] == "scene")
        assert row["rays_per_pixel"] == pytest.approx(math.sqrt(lo["rays_per_pixel"] * hi["rays_per_pixel"]), rel=1e-9)
        checked += 1
    assert checked >= 1
