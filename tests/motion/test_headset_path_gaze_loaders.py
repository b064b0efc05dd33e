"""Property-based fuzzing of the small files a user hands fovray besides scenes: a headset JSON
(`--preset FILE.json`), a head path JSON (`--path FILE`) and a gaze trace CSV (`--gaze-trace`).
Each case starts from a valid file and breaks it: a value replaced by one of another kind or out
of range, a key dropped or added, the text cut short or a byte changed. The property: the loader
returns an object that then works (poses, gaze and pixel masks come out finite), or raises one
FovrayError of one line; never another exception or a numeric overflow, and the file is left as
it was.
FOVRAY_INPUT_FUZZ_EXAMPLES=N runs more examples (CI keeps a short budget)."""

from __future__ import annotations

import copy
import json
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fovray.display.camera import HeadPose, headset_eyes
from fovray.errors import FovrayError
from fovray.display.headset import hidden_area_mask
from fovray.display.headset_file import load_headset
from fovray.motion import read_path, read_trace

# an overflow on the way (a velocity over a vanishing time step, a radius over a vanishing extent)
# is a value the loader should have refused
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")
EXAMPLES = int(os.environ.get("FOVRAY_INPUT_FUZZ_EXAMPLES", "60"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
ODD_VALUES = st.sampled_from([None, True, False, 0, -1, 1, 2, 1e308, -1e308, 1e-320, 0.5, "x", "", "NaN", [], {},
                              [0.0], [1, 2, 3], [[0, 0], [1, 0], [0, 1]], {"a": 1}, "inf", 3.5e4, 17, -0.7])


def _paths(doc, prefix=()):
    """Every place in a JSON tree (key paths), the root excluded."""
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for k, v in items:
        yield prefix + (k,)
        yield from _paths(v, prefix + (k,))


def _parent(doc, path):
    for k in path[:-1]:
        doc = doc[k]
    return doc


@st.composite
def broken_json(draw, base: dict):
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        places = list(_paths(doc))
        if not places:
            break
        path = draw(st.sampled_from(places))
        parent, key = _parent(doc, path), path[-1]
        action = draw(st.sampled_from(["replace", "replace", "drop", "add"]))
        if action == "replace":
            parent[key] = copy.deepcopy(draw(ODD_VALUES))  # a fresh object: no shared, cyclic trees
        elif action == "drop":
            del parent[key]
        elif isinstance(parent, dict):
            parent["unexpected_key"] = copy.deepcopy(draw(ODD_VALUES))
        else:
            parent.append(copy.deepcopy(draw(ODD_VALUES)))
    text = json.dumps(doc, indent=1)
    return _broken_text(draw, text)


def _broken_text(draw, text: str) -> bytes:
    data = text.encode()
    edit = draw(st.sampled_from(["none", "none", "cut", "byte"]))
    if edit == "cut":
        data = data[:draw(st.integers(0, len(data)))]
    elif edit == "byte" and data:
        i = draw(st.integers(0, len(data) - 1))
        data = data[:i] + bytes([draw(st.integers(0, 255))]) + data[i + 1:]
    return data


def _loads_or_one_line(load, path, data: bytes):
    path.write_bytes(data)
    try:
        obj = load(path)
    except FovrayError as e:
        assert "\n" not in str(e) and str(e), str(e)
        obj = None
    assert path.read_bytes() == data  # read, never changed
    return obj


with open(os.path.join(os.path.dirname(__file__), "..", "..", "src", "fovray", "data", "headsets.json")) as _f:
    HEADSET = json.load(_f)["headsets"]["quest3"]
HEADSET_MESH = copy.deepcopy(HEADSET)
for _side in ("left", "right"):  # an explicit mesh, as a runtime reports it
    HEADSET_MESH["eyes"][_side]["hidden_area"] = {"convention": "target_y_down",
                                                  "triangles": [[[0, 0], [0.2, 0], [0, 0.2]], [[1, 1], [0.8, 1], [1, 0.8]]]}


@FUZZ
@given(data=st.one_of(broken_json(HEADSET), broken_json(HEADSET_MESH)))
def test_a_broken_headset_file_loads_and_works_or_is_one_line(data, tmp_path_factory):
    f = tmp_path_factory.mktemp("headset") / "mine.json"
    hs = _loads_or_one_line(load_headset, f, data)
    if hs is None:
        return
    head = HeadPose(np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]))
    for eye in headset_eyes(head, hs, 16, 16):
        assert np.all(np.isfinite(eye.position))
    for view in hs.eyes:
        m = hidden_area_mask(view.with_size(16, 16))
        assert m.shape == (16, 16) and m.dtype == bool


PATH = {"keys": [{"t": 0.0, "position": [0, 1.6, 2], "target": [0, 1.5, 0], "up": [0, 1, 0]},
                 {"t": 0.5, "position": [0.3, 1.6, 2], "target": [0, 1.5, 0], "up": [0, 1, 0]},
                 {"t": 1.0, "position": [0.5, 1.7, 1.8], "target": [0.1, 1.5, 0], "up": [0, 1, 0]}]}


@FUZZ
@given(data=broken_json(PATH))
def test_a_broken_head_path_loads_and_moves_or_is_one_line(data, tmp_path_factory):
    f = tmp_path_factory.mktemp("path") / "path.json"
    path = _loads_or_one_line(read_path, f, data)
    if path is None:
        return
    poses = [path.at(float(t)) for t in np.linspace(-0.5, path.duration + 0.5, 7)]
    assert all(np.all(np.isfinite([p.position, p.target, p.up])) for p in poses)


TRACE = "t,xl,yl,xr,yr\n0.0,0.5,0.5,0.5,0.5\n0.011,0.52,0.5,0.51,0.5\n0.022,0.6,0.45,0.59,0.45\n"
CELLS = st.sampled_from(["0", "1", "0.5", "-0.1", "1.2", "nan", "inf", "1e309", "", "x", "0.011", "2", "#", " ", "0,5"])


@st.composite
def broken_trace(draw):
    rows = [r.split(",") for r in TRACE.strip().splitlines()]
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(rows) - 1))
        action = draw(st.sampled_from(["cell", "cell", "drop_row", "drop_cell", "add_cell", "dup_row"]))
        if action == "cell" and rows[i]:
            rows[i][draw(st.integers(0, len(rows[i]) - 1))] = draw(CELLS)
        elif action == "drop_row" and len(rows) > 1:
            del rows[i]
        elif action == "drop_cell" and rows[i]:
            del rows[i][-1]
        elif action == "add_cell":
            rows[i].append(draw(CELLS))
        elif action == "dup_row":
            rows.insert(i, list(rows[i]))
    return _broken_text(draw, "\n".join(",".join(r) for r in rows) + "\n")


@FUZZ
@given(data=broken_trace())
def test_a_broken_gaze_trace_loads_and_gives_gaze_or_is_one_line(data, tmp_path_factory):
    f = tmp_path_factory.mktemp("trace") / "gaze.csv"
    trace = _loads_or_one_line(read_trace, f, data)
    if trace is None:
        return
    gaze = np.array([trace.at(float(t)) for t in np.linspace(-0.1, trace.duration + 0.1, 5)])
    assert np.all(np.isfinite(gaze)) and gaze.min() >= 0.0 and gaze.max() <= 1.0
