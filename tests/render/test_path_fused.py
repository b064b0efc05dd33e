"""LaunchSettings.path_fused: the primary trace and the path tracer in one launch (TraceAndPathPass)
give the frame the two launches give, bit for bit: the image, every display AOV and every buffer
of the graph (the G-buffer, the colour, the accumulation's and the denoiser's histories), over
two frames so that the temporal passes read a history the fused launch wrote."""

from __future__ import annotations

import pytest

from fovray.render import Foveation, Renderer
from frame_records import assert_same_records, record
from fovray.scene import load_scene

WIDTH = 48  # per eye; the scenes' aspect sets the height
GAZES = ((0.45, 0.55), (0.52, 0.47))  # the second frame's gaze moves: the history is reprojected
CASES = {
    "denoised": {},
    "no_denoise": dict(denoise=False),
    "taa": dict(taa=True),
    "classic_fill": dict(foveation=Foveation(map="classic")),  # the inset under the buffer: InsetFill
    "full": dict(foveation=Foveation(enabled=False), bounces=1),
    "persistent": dict(persistent=True),  # resident threads drawing texels from a counter
}


@pytest.fixture(scope="module", params=("cornell_box", "modern_living_room_wig42"))
def scene(request, shared_scenes_dir):
    return load_scene(shared_scenes_dir / request.param)


def frames(scene, path_fused: bool, **kw):
    r = Renderer(scene, width=WIDTH, device="cpu", notice=None, shading="path", path_fused=path_fused, **kw)
    return r.pass_names, record(r, GAZES)


@pytest.mark.parametrize("case", CASES)
def test_the_fused_path_launch_gives_the_same_frame(scene, case):
    names, two = frames(scene, False, **CASES[case])
    fused_names, one = frames(scene, True, **CASES[case])
    assert names[:2] == ("gbuffer", "path") and fused_names[0] == "gbuffer+path"
    assert fused_names[1:] == names[2:]  # the rest of the frame is untouched
    assert_same_records(two, one)
