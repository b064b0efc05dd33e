"""`fovray bench --shading path`: the table's first line and --json's header name the shading."""

from __future__ import annotations

import json

FAST = ["--width", "16", "--height", "16", "--device", "cpu", "--frames", "1", "--warmup", "0", "--ratios", "0.5"]


def test_bench_says_its_shading(capsys):
    from fovray.cli import main

    assert main(["bench", "--shading", "path", "--bounces", "1", *FAST, "--json"]) == 0
    header = json.loads(capsys.readouterr().out)["header"]
    assert (header["shading"], header["bounces"], header["spp"]) == ("path", 1, 1)
    assert main(["bench", "--shading", "path", "--bounces", "3", *FAST]) == 0
    assert "| shading path, 3 bounces, 1 spp" in capsys.readouterr().out.splitlines()[0]
    assert main(["bench", *FAST, "--json"]) == 0
    header = json.loads(capsys.readouterr().out)["header"]
    assert (header["shading"], header["bounces"]) == ("direct", None)
