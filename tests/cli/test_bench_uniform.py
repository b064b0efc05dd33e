"""Issue 32 item 1: `bench --uniform` times each foveated row's uniform twin (the display scaled to
the same primary rays, same field of view, hidden area and settings), `bench --diagnose` splits the
gap to it by cause, and the json header names the device as its driver reports it. CPU, tiny."""

from __future__ import annotations

import json

import pytest

from cli_checks import one_error
from fovray.bench import twin_size, uniform_rays
from fovray.bench_diagnosis import CAUSES, attribute
from fovray.cli import main
from fovray.display.transform import DisplaySettings
from fovray.render import Foveation, Renderer
from fovray.render.device import cpu_model
from fovray.scene import default_scene

TINY = ["--width", "32", "--frames", "2", "--warmup", "0", "--device", "cpu", "-q"]


@pytest.fixture(scope="module")
def quest3(tmp_path_factory):
    """One bench of the Quest 3 preset at 32 px per eye, three ratios, diagnosed, as json."""
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "--preset", "quest3", "--ratios", "0.5,0.25,0.1", "--diagnose", "--json", *TINY]) == 0
    return json.loads(out.getvalue())


def test_each_foveated_row_has_a_twin_with_its_rays(quest3):
    rows = [r for r in quest3["rows"] if r["foveated"]]
    assert len(rows) == 3 and "uniform" not in quest3["rows"][0]
    for r in rows:
        u = r["uniform"]
        assert 0.95 <= u["rays"]["primary"] / r["rays"]["primary"] <= 1.05, (r["label"], u["rays"], r["rays"])
        assert u["ray_match"] == pytest.approx(u["rays"]["primary"] / r["rays"]["primary"])
        assert r["uniform_ms"] == u["frame_ms"] > 0
        assert r["overhead"] == pytest.approx(r["frame_ms"] / r["uniform_ms"])
        assert u["size"][0] < 32  # a smaller display, not the same one


def test_the_twin_keeps_the_presets_field_of_view_and_hidden_area(quest3):
    h = quest3["header"]
    full = quest3["rows"][0]
    w, hh = (int(v) for v in h["display"].split("x")[1:])
    hidden_share = 1 - full["rays"]["primary"] / (2 * w * hh)
    assert h["preset"] == "quest3" and hidden_share > 0.05  # the headset hides part of each eye
    for r in quest3["rows"][1:]:
        u = r["uniform"]
        assert u["preset"] == "quest3" and u["vfov_deg"] == pytest.approx(h["vfov_deg"])
        assert u["hidden_pixels"] > 0
        # the same share of the (smaller) display hidden, up to its rasterisation at a few pixels
        assert u["hidden_pixels"] / (2 * u["size"][0] * u["size"][1]) == pytest.approx(hidden_share, abs=0.06)


def test_the_json_has_the_diagnosis_and_names_the_device(quest3):
    h = quest3["header"]
    assert h["device"] == "cpu" and h["device_name"] == cpu_model() and h["device_name"] not in ("", "cpu", "CPU")
    assert h["warp_version"]
    for r in quest3["rows"][1:]:
        d = r["diagnosis"]
        assert set(d["ms"]) == {*CAUSES, "other"}
        assert sum(d["ms"].values()) == pytest.approx(d["gap_ms"])
        assert d["gap_ms"] == pytest.approx(r["frame_ms"] - r["uniform_ms"])
        assert d["cause"] in (*CAUSES, None)
        assert d["floor"]["size"][0] <= 32 and "uniform_trace_ms" in d["floor"]


def test_the_table_shows_uniform_and_overhead(capsys):
    assert main(["bench", "--ratios", "0.25", "--uniform", *TINY]) == 0
    out = capsys.readouterr().out
    header = next(line for line in out.splitlines() if line.startswith("setting"))
    assert "uniform" in header and "overhead" in header
    assert "its twin:" in out and "diagnosis" not in out


def test_resized_keeps_every_setting_but_the_size():
    r = Renderer(default_scene(), width=24, height=16, vfov_deg=70.0, device="cpu", notice=None, tile=(8, 4),
                 fused=False, max_registers=None, bvh="median", display=DisplaySettings(tonemap="clip", ev=1.0),
                 foveation=Foveation(ratio=0.3, blur=0.5), ambient=0.2)
    r.set_ipd(0.07)
    t = r.resized(12, 8)
    assert (t.width, t.height, t.vfov_deg, t.ipd) == (12, 8, 70.0, 0.07)
    assert t.launch == r.launch and t.display == r.display and t.foveation == r.foveation
    assert t.bvh["builder"] == r.bvh["builder"] == "median" and t.ambient == r.ambient
    assert t.shading == r.shading and t.pass_names == r.pass_names
    assert t.head.position.tolist() == r.head.position.tolist()


def test_twin_size_matches_rays_with_the_hidden_area():
    r = Renderer(default_scene(), preset="quest3", width=40, device="cpu", notice=None)
    full = uniform_rays(r, r.width, r.height)
    assert full == 2 * r.width * r.height - r.hidden_pixels  # the count the frame's own agrees with
    for share in (0.5, 0.25, 0.1):
        w, h = twin_size(r, round(share * full))
        assert uniform_rays(r, w, h) == pytest.approx(share * full, rel=0.05)


def _row(frame, trace, other, rays):
    return {"frame_ms": frame, "passes_ms": {"gbuffer+shade": trace, "inverse": other}, "rays": {"primary": rays}}


def test_attribution_splits_a_made_up_gap_exactly():
    # twin: 1.0 ms trace for 1000 rays above a 0.2 ms floor; the foveated row: 0.3 ms more floor,
    # 0.2 ms more per-ray work and 0.4 ms more display passes, 0.1 ms more between launches
    row = _row(2.5, 1.5, 0.6, 1000)
    row["uniform"] = _row(1.5, 1.0, 0.2, 1000) | {"frame_ms": 1.5}
    d = attribute(row, {"foveated_trace_ms": 0.5, "uniform_trace_ms": 0.2})
    assert d["gap_ms"] == pytest.approx(1.0)
    assert d["ms"] == pytest.approx({"latency_floor": 0.3, "sparse_rays": 0.2, "display_passes": 0.4, "other": 0.1})
    assert d["cause"] == "display_passes" and d["share"]["display_passes"] == pytest.approx(0.4)
    none = attribute(row, {"size": [8, 8], "error": "x"})  # no floor measured: it is all per ray
    assert none["ms"]["latency_floor"] == 0 and none["ms"]["sparse_rays"] == pytest.approx(0.5)


@pytest.mark.parametrize("argv,token", [
    (["--uniform", "--spp", "2"], "spp 2 is not usable with --uniform"),
    (["--diagnose", "--spp", "4"], "spp 4 is not usable with --diagnose"),
    (["--uniform", "--peers"], "--peers is not usable with --uniform"),
])
def test_bad_combinations_are_one_line(capsys, argv, token):
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main(["bench", *argv, *TINY]))
    one_error(e.value.code, capsys.readouterr().err, token)
