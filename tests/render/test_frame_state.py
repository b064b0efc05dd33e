"""The Renderer's jobs apart: typed frame state instead of a scratch dict, graph.output instead of
another pass's buffer names, only the per-frame parts uploaded, TemporalState's decisions, gaze
to pixels as a plain function, the sidecar as the plan's and the frame's own."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
import warp as wp

from fovray.display.camera import HeadPose, gaze_pixels, stereo_eyes
from fovray.errors import FovrayError
from fovray.foveation import log_max_radius
from fovray.render import Foveation, Renderer
from fovray.render.plan import FoveationPlan
from fovray.render.structs import EyeCamera, MapParams, TemporalParams, map_params
from fovray.render.taa import TaaSettings, TemporalFrame, TemporalState, jitter_sequence
from fovray.scene import default_scene

SRC = Path(__file__).resolve().parents[2] / "src" / "fovray"
HEAD = HeadPose(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]))


@pytest.fixture(scope="module")
def scene():
    return default_scene()


def _names(path: Path):
    for n in ast.walk(ast.parse(path.read_text())):
        if isinstance(n, ast.Name):
            yield n.id, n.lineno
        elif isinstance(n, ast.Attribute):
            yield n.attr, n.lineno
        elif isinstance(n, ast.Constant) and isinstance(n.value, str):
            yield n.value, n.lineno


def test_no_pass_state_travels_in_a_scratch_dict_and_only_taa_names_its_history():
    scratch = [f"{p.relative_to(SRC)}:{ln}" for p in SRC.rglob("*.py") for name, ln in _names(p) if name == "scratch"]
    assert not scratch
    history = [f"{p.relative_to(SRC)}:{ln}" for p in SRC.rglob("*.py") if p.name != "taa.py"
               for name, ln in _names(p) if "taa_history" in name or "taa_depth_" in name]
    assert not history


def test_the_accumulated_colour_is_asked_of_the_graph(scene):
    r = Renderer(scene, width=32, height=24, device="cpu", taa=True, notice=None)
    r.render(gaze=(0.5, 0.5))
    first = r.graph.output("display_linear")
    f = r.render(gaze=(0.5, 0.5))
    second = r.graph.output("display_linear")
    assert first.ptr != second.ptr  # the two histories in turn
    assert second.ptr != r.graph.buffers["display_linear"].ptr  # not this frame's unaccumulated colour
    np.testing.assert_array_equal(f.aov("color"), second.numpy().astype(np.float32))
    with pytest.raises(FovrayError, match="output 'nope' is not usable"):
        r.graph.output("nope")


def test_only_the_per_frame_parts_are_uploaded(scene):
    r = Renderer(scene, width=32, height=24, device="cpu", notice=None)
    assert {n: a.dtype for n, a in r.uploads.arrays.items()} == {"eyes": EyeCamera, "temporal": TemporalParams}
    per_frame = set(EyeCamera.vars) | set(TemporalParams.vars)
    assert not per_frame & {"alpha", "inv_alpha", "bw", "bh", "k1", "k2", "lens_norm", "extra_reach", "width"}
    m = map_params(r.plan)
    assert set(MapParams.vars) >= {"bw", "bh", "alpha"} and (m.bw, m.bh) == (r.plan.cols, r.plan.rows)


def test_temporal_state_decides_jitter_history_and_parity():
    eyes = stereo_eyes(HEAD, 0.063, 60.0, 64, 48)
    cams = wp.zeros(2, dtype=EyeCamera, device="cpu")
    ts, g = TemporalState(TaaSettings(), "cpu"), [(32.0, 24.0)] * 2

    def frame(gaze, index, taa=True):
        tf = ts.begin(eyes, gaze, ts.next_sequence(), index, 64, 48, taa, cams)
        ts.end(eyes, gaze, taa)
        return tf

    f0, f1 = frame(g, 0), frame(g, 1)
    assert not f0.history and f1.history and (f0.parity, f1.parity) == (0, 1) and f1.fade < 1e-9
    np.testing.assert_allclose([f0.jitter, f1.jitter], jitter_sequence(16)[:2])
    assert not frame([(3.0, 3.0)] * 2, 2).history  # a saccade
    ts.reset()
    assert ts.sequence == 0 and not ts.history
    assert ts.begin(eyes, g, 0, 0, 64, 48, False, cams) == TemporalFrame()  # no TAA: nothing to decide


def test_gaze_pixels_is_a_plain_function_of_the_eyes_and_the_display():
    eyes = stereo_eyes(HEAD, 0.063, 60.0, 64, 48)
    assert gaze_pixels(eyes, 64, 48, (0.25, 0.5)) == [(16.0, 24.0)] * 2
    assert gaze_pixels(eyes, 64, 48) == [e.centre_px for e in eyes]
    with pytest.raises(FovrayError, match="off the display"):
        gaze_pixels(eyes, 64, 48, (1.5, 0.5))


@pytest.mark.parametrize("fov", [Foveation(), Foveation(map="classic"), Foveation(enabled=False)])
def test_a_frames_layout_enters_the_map_once_and_agrees_with_the_plans_parts(fov):
    plan = FoveationPlan.make(fov, 96, 72, 60.0)
    g = (40.0, 30.0)
    L = log_max_radius(96, 72, g)
    e = plan.eye_frame(g, 80.0)
    assert (e.L, e.log_r0, e.inset_r, e.inset_c0) == (L, *plan.layout_for(L))
    assert e.s_fovea == plan.s_fovea(80.0, L) and e.overlap == (plan.overlap if e.inset_r > 0 else 0.0)


def test_the_sidecar_is_the_plans_and_the_frames_own(scene):
    r = Renderer(scene, width=40, height=30, device="cpu", notice=None)
    f = r.render(gaze=(0.4, 0.6))
    d = f.to_json()
    assert d == f.sidecar() and d["foveation"] == r.plan.to_json(f)
    assert d["foveation"]["buffer"] == [r.plan.cols, r.plan.rows] and not hasattr(r, "foveation_json")
