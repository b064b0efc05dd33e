"""The README's saccade example must show a saccade, at the time the README says (issue 34, item 8)."""

import re
from pathlib import Path

from fovray.motion import saccade_trace

README = Path(__file__).resolve().parents[2] / "README.md"
EXAMPLE = re.compile(r"fovray video --width (\d+) --path pan --saccades (\d+) --frames (\d+)")
WHEN = re.compile(r"the first saccade starts at t = ([0-9.]+) s \(frame (\d+) of (\d+)")


def test_the_readme_saccade_example_has_its_saccade_where_it_says():
    text = README.read_text()
    width, seed, frames = map(int, EXAMPLE.search(text).groups())
    t_said, frame_said, frames_said = WHEN.search(text).groups()
    fps = 90.0  # fovray video's default
    # the schedule's times do not depend on the display: the first fixation's length is the seed's first draw
    trace = saccade_trace(seed, frames / fps, vfov_deg=60.0, width=width, height=width * 3 // 4)
    first = next(e for e in trace.events if e["kind"] == "saccade")
    last_frame_t = (frames - 1) / fps
    assert first["t0"] < last_frame_t, "the example's first saccade comes after its last frame"
    assert first["t1"] <= last_frame_t, "the example ends inside its first saccade"
    assert first["amplitude_deg"] >= 2.0
    assert round(first["t0"], 3) == float(t_said)
    # the frame the README names is the first whose time is at or after the saccade's start
    assert int(frame_said) == next(i for i in range(frames) if i / fps >= first["t0"])
    assert int(frames_said) == frames
