"""--denoise on|off: the path tracer's denoiser from the command line (on by default with path
shading), refused with direct shading in one line, and carried by a sweep's RendererSpec."""

from __future__ import annotations

import json

from fovray.cli import main


def test_denoise_follows_the_flag_and_defaults_on_with_path(tmp_path):
    seen = {}
    for flag in ([], ["--denoise", "off"]):
        out = tmp_path / f"d{len(flag)}.png"
        assert main(["render", "--width", "16", "--device", "cpu", "-q", "--shading", "path", *flag,
                     "--out", str(out)]) == 0
        seen[len(flag)] = json.loads(out.with_suffix(".json").read_text())["passes"]
    assert "denoise" in " ".join(seen[0]) and "denoise" not in " ".join(seen[2])


def test_denoise_on_with_direct_shading_is_one_line(tmp_path, capsys):
    rc = main(["render", "--width", "16", "--device", "cpu", "--denoise", "on", "--out", str(tmp_path / "x.png")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--denoise on is not usable with --shading direct" in err[0]
    assert not any(tmp_path.iterdir())


def test_a_bad_buffer_iteration_count_is_one_line(tmp_path, capsys):
    rc = main(["render", "--width", "16", "--device", "cpu", "--shading", "path", "--denoise-buffer-iterations", "9",
               "--out", str(tmp_path / "x.png")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert "--denoise-buffer-iterations 9 is not usable: allowed an integer 1..8" in err[0]
    assert not any(tmp_path.iterdir())
