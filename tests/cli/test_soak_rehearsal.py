"""benchmarks/soak.py (issue 32 item 4) rehearsed on the CPU at a few frames: it runs through every
foveation setting, reports memory at the end of each whole cycle (the same configuration each
time), calls flat what is flat and refuses to call flat what grew."""

from __future__ import annotations

import json

from benchmark_scripts import load


def _soak():
    return load("soak")


def test_soak_rehearses_on_the_cpu_with_a_headset(tmp_path, capsys):
    soak = _soak()
    out = tmp_path / "soak.json"
    frames = 2 * len(soak.SETTINGS) * 6
    assert soak.main(["--frames", str(frames), "--every", "6", "--preset", "quest3", "--width", "16",
                      "--device", "cpu", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["frames"] == frames and d["preset"] == "quest3" and d["device_name"] not in ("", "cpu")
    assert d["after_first_cycle"] is not None and d["memory_flat"] and d["repeat_identical"]
    # both at the end of a whole cycle: the same configuration's buffers
    assert d["growth_since_first_cycle"]["rss_mb"] == d["after_last_cycle"]["rss_mb"] - d["after_first_cycle"]["rss_mb"]
    assert [c["frame"] for c in d["cycle_ends"]] == [len(soak.SETTINGS) * 6, 2 * len(soak.SETTINGS) * 6]
    assert "soak: " in capsys.readouterr().err


def test_growth_beyond_the_slack_is_not_flat():
    soak = _soak()
    a = {"rss_mb": 100.0, "device_mb": {"pool_mb": 10.0, "used_mb": 500.0}}
    b = {"rss_mb": 101.0, "device_mb": {"pool_mb": 10.0, "used_mb": 540.0}}
    grew = soak.growth(a, b)
    assert grew == {"rss_mb": 1.0, "pool_mb": 0.0, "used_mb": 40.0}
    # the card's used memory (the pool's reserve) counts over the second half only; live
    # allocations (the pool in use) from the first cycle on
    assert not soak.is_flat(grew, grew, 16.0, 8.0) and soak.is_flat(grew, grew, 16.0, 64.0)
    assert soak.is_flat(grew, {"rss_mb": 0.0, "pool_mb": 0.0, "used_mb": 0.0}, 16.0, 8.0)
    leak = {"rss_mb": 0.0, "pool_mb": 40.0, "used_mb": 0.0}
    assert not soak.is_flat(leak, {"rss_mb": 0.0, "pool_mb": 0.0, "used_mb": 0.0}, 16.0, 8.0)
    assert not soak.is_flat({"rss_mb": 20.0}, {"rss_mb": 0.0}, 16.0, 8.0) and soak.is_flat({"rss_mb": 2.0}, {}, 16.0, 8.0)
    no_pool = {"rss_mb": 1.0, "device_mb": {"pool_mb": None, "used_mb": 1.0}}
    assert soak.growth(no_pool, no_pool)["pool_mb"] is None
