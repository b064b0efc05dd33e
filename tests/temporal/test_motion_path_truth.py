"""The motion sweep in path mode: its ground truth's --gt-spp samples are path samples, and its
header says the shading. CPU, the built-in room at 16 px, two frames."""

from __future__ import annotations

from fovray.motion import FixedGaze, builtin_path


def test_path_ground_truth_is_gt_spp_path_samples():
    from fovray.render import Foveation, Renderer
    from fovray.scene import load_scene
    from fovray.temporal.motion_sweep import format_table, run_motion_sweep

    r = Renderer(load_scene(None), width=16, height=16, device="cpu", notice=None, shading="path", bounces=1,
                 foveation=Foveation(ratio=0.5))
    res = run_motion_sweep(r, builtin_path("pan", r.head), FixedGaze(None), ratios=(0.5,), frames=2, fps=30.0,
                           gt_spp=4, jod_eyes=())
    g, h = res["ground_truth"], res["header"]
    assert g["spp"] == 4 and g["shading"] == "path"
    assert h["shading"] == "path" and h["bounces"] == 1
    full = next(row for row in res["rows"] if row["setting"] == "full")
    assert g["rays_primary"] == 4 * full["rays_primary"]  # every sample traced, not one frame shown four times
    assert full["static_beyond_10"] > 0  # the 1-spp frame is not the ground truth
    assert "ground truth: 4 spp (path, 1 bounces)" in format_table(res)


def test_direct_ground_truth_says_no_path():
    from fovray.render import Renderer
    from fovray.scene import load_scene
    from fovray.temporal.motion_sweep import format_table, run_motion_sweep

    r = Renderer(load_scene(None), width=16, height=16, device="cpu", notice=None)
    res = run_motion_sweep(r, builtin_path("pan", r.head), FixedGaze(None), ratios=(), frames=2, fps=30.0,
                           gt_spp=2, jod_eyes=())
    assert res["header"]["shading"] == "direct" and res["header"]["bounces"] is None
    assert "ground truth: 2 spp," in format_table(res)
