"""--tonemap and --exposure on the command line, and sweep --gpus' refusals: one line, exit 2."""

from __future__ import annotations

import json

import pytest

from fovray.cli import main


def test_render_records_the_display_transform_it_applied(tmp_path):
    out = tmp_path / "c.png"
    assert main(["render", "--width", "16", "--device", "cpu", "-q", "--tonemap", "clip", "--exposure", "auto-1",
                 "--out", str(out)]) == 0
    d = json.loads(out.with_suffix(".json").read_text())["display_transform"]
    assert d["tonemap"] == "clip" and d["exposure"] == "auto" and d["exposure_compensation_ev"] == -1.0
    assert isinstance(d["measured_ev"], float)


@pytest.mark.parametrize("argv,needle", [
    (["render", "--tonemap", "agc"], "tone mapper 'agc' is not usable: allowed clip, pbr-neutral, aces, agx (did you mean agx?)"),
    (["render", "--exposure", "30"], "exposure '30' is not usable: allowed a number of EV in -20..20"),
    (["render", "--exposure", "autox"], "exposure 'autox' is not usable"),
    (["sweep", "--gpus", "two"], "--gpus 'two' is not usable: allowed 'all' or a whole number"),
    (["sweep", "--gpus", "1", "--workers", "2"], "--workers and --gpus are given together: allowed one"),
])
def test_bad_display_and_gpu_options_are_one_line(tmp_path, capsys, monkeypatch, argv, needle):
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "0")
    out = tmp_path / ("o.png" if argv[0] == "render" else "o")
    rc = main([*argv, "--width", "16", "--device", "cpu", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and needle in err[0], err
    assert not any(tmp_path.iterdir())
