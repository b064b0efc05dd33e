"""Property-based CLI fuzzing: generated argument vectors for `fovray render` (values of every kind:
negative, huge, NaN, words, empty). The property: exit 0 with its PNG and sidecar written, or exit
2 with one line `fovray: error: ...`; never a traceback, never another exit code, never a file
outside the output folder. A fixed example budget keeps CI short (FOVRAY_CLI_FUZZ_EXAMPLES=N for longer)."""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fovray.cli import main

NUMBERS = st.sampled_from(["-1", "0", "0.25", "1", "2.5", "8", "17", "-0.1", "1e9", "nan", "inf", "x", "", "3,4"])
VECTORS = st.sampled_from(["0.5,0.5", "-0.1,0.5", "1.2,0.3", "0,0,-1", "-1.1,0.5,-1.2", "nan,1", "a,b", "0.5"])
OPTIONS = {
    "--ratio": NUMBERS, "--alpha": st.sampled_from(["mar", "1", "2", "0.5", "17", "nan", "x"]),
    "--blur": NUMBERS, "--ipd": NUMBERS, "--vfov": NUMBERS, "--gaze": VECTORS, "--fixate": VECTORS,
    "--lens": st.sampled_from(["none", "dk1", "cardboard-v1", "0.2,0.1", "-1,0", "fisheye"]),
    "--buffer": st.sampled_from(["16x12", "1x1", "0x5", "axb", "99999x2"]),
    "--tile": st.sampled_from(["8x4", "none", "0x4", "65x1", "4"]), "--spp": NUMBERS,
    "--map": st.sampled_from(["annular", "classic", "polar"]), "--bvh": st.sampled_from(["auto", "sah", "kd"]),
    "--camera": st.sampled_from(["0,1,3:0,1,0", "-1,1.4,0.6:0,1,-0.5", "0,0,0:0,0,0", "1,2:3,4"]),
}
FLAGS = ["--full", "--no-inset", "--quiet", "--json"]


@st.composite
def command_lines(draw, command, widths, options, flags, fixed=()):
    """`command` on the CPU at one of `widths`, then up to four of `options` with drawn values and up
    to two of `flags`."""
    argv = [command, "--device", "cpu", "--width", draw(st.sampled_from(widths)), *fixed]
    for name in draw(st.lists(st.sampled_from(sorted(options)), max_size=4, unique=True)):
        argv += [name, draw(options[name])]
    argv += draw(st.lists(st.sampled_from(flags), max_size=2, unique=True))
    return argv


@settings(max_examples=int(os.environ.get("FOVRAY_CLI_FUZZ_EXAMPLES", "40")), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(argv=command_lines("render", ["16", "24", "7", "-3", "x"], OPTIONS, FLAGS))
def test_any_render_command_line_succeeds_or_is_one_line(argv, tmp_path_factory, capsys):
    _succeeds_or_is_one_line(argv, tmp_path_factory.mktemp("fuzz"), "x.png", ("x.png", "x.json"), capsys)


def _succeeds_or_is_one_line(argv, out_dir, out_name, outputs, capsys):
    before = set(os.listdir("."))
    code = main(argv + ["--out", str(out_dir / out_name)])
    err = capsys.readouterr().err
    assert "Traceback" not in err, (argv, err)
    assert code in (0, 2), (argv, code, err)
    if code == 0:
        assert all((out_dir / name).is_file() for name in outputs), argv
    else:
        errors = [ln for ln in err.strip().splitlines() if ln.startswith("fovray: error: ")]
        assert len(errors) == 1, (argv, err)
        assert not any(out_dir.iterdir()), argv  # nothing half-written
    assert set(os.listdir(".")) == before  # nothing written beside the run


VIDEO_OPTIONS = {
    "--path": st.sampled_from(["still", "pan", "orbit", "walk", "spin", "", "missing.json"]),
    "--fps": st.sampled_from(["90", "1", "0", "-30", "1e9", "nan", "x"]),
    "--frames": st.sampled_from(["2", "1", "0", "-1", "x", "3"]),
    "--saccades": st.sampled_from(["0", "7", "-1", "x"]),
    "--gaze": VECTORS, "--fixate": VECTORS, "--ratio": NUMBERS,
    "--taa": st.sampled_from(["on", "off", "maybe"]), "--crf": st.sampled_from(["18", "0", "51", "52", "-1"]),
    "--spp": st.sampled_from(["1", "2", "0"]),
}
VIDEO_FLAGS = ["--full", "--reference", "--quiet", "--no-progress"]


@pytest.mark.slow
@settings(max_examples=int(os.environ.get("FOVRAY_CLI_FUZZ_EXAMPLES", "25")), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(argv=command_lines("video", ["16", "24", "7", "x"], VIDEO_OPTIONS, VIDEO_FLAGS, fixed=("--frames", "2")))
def test_any_video_command_line_succeeds_or_is_one_line(argv, tmp_path_factory, capsys):
    _succeeds_or_is_one_line(argv, tmp_path_factory.mktemp("fuzz_video"), "c.mp4", ("c.mp4", "c.jsonl"), capsys)
