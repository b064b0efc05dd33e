"""Misuse found by probing the less-trodden commands: a headset file, gaze trace or head path a
run reads is never one of its outputs; a clip too long or too big for memory, a trace spanning
1e308 s, a display 1000 times taller than wide, motion options without --motion and an empty
scheduler address are one line each; PNG frames of an interrupted clip are not left behind."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fovray.cli import main
from fovray.errors import FovrayError
from fovray.foveation import sampling_violation
from fovray.display.headset_file import load_headset
from fovray.motion import GazeTrace
from fovray.motion.paths import HeadPath, Key
from fovray.temporal.motion_sweep import check_clip_memory, clip_length
from fovray.commands.video import FrameFiles
from cli_checks import one_error

TINY = ["--width", "24", "--device", "cpu"]
SMALL_PRESET = ["--width", "32", "--device", "cpu"]


def _preset(path):
    path.write_text(json.dumps(load_headset("quest3").to_json()))
    return path.read_bytes()


def test_render_refuses_a_sidecar_onto_its_preset(tmp_path, capsys):
    preset = tmp_path / "h.json"
    before = _preset(preset)
    code = main(["render", *SMALL_PRESET, "--preset", str(preset), "--out", str(tmp_path / "h.png")])
    one_error(code, capsys.readouterr().err, "input")
    assert preset.read_bytes() == before and not (tmp_path / "h.png").exists()


def test_sweep_refuses_an_out_folder_holding_its_preset(tmp_path, capsys):
    out = tmp_path / "sw"
    out.mkdir()
    preset = out / "sweep.json"
    before = _preset(preset)
    code = main(["sweep", *SMALL_PRESET, "-q", "--preset", str(preset), "--ratios", "0.5", "--alphas", "1", "--frames", "1",
                 "--warmup", "0", "--out", str(out)])
    one_error(code, capsys.readouterr().err, "input")
    assert preset.read_bytes() == before


def test_motion_module_refuses_to_overwrite_its_gaze_trace(tmp_path, capsys):
    from fovray.temporal.__main__ import main as temporal_main

    out = tmp_path / "mo"
    out.mkdir()
    trace = out / "motion_sweep.csv"
    trace.write_text("t,x,y\n0,0.5,0.5\n0.02,0.6,0.5\n")
    before = trace.read_bytes()
    code = temporal_main(["default", "--width", "24", "--device", "cpu", "--ratios", "0.5", "--motion-frames", "2",
                          "--gt-spp", "1", "--jod-eyes", "none", "--motion", "still", "--gaze-trace", str(trace),
                          "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "input" in err and len(err.strip().splitlines()) == 1, err
    assert trace.read_bytes() == before


def _path(t_end):
    up = np.array([0.0, 1.0, 0.0])
    return HeadPath([Key(0.0, np.zeros(3), np.array([0.0, 0.0, -1.0]), up),
                     Key(t_end, np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, -1.0]), up)], "long")


def test_a_path_too_long_for_a_clip_names_motion_frames():
    assert clip_length(_path(1.0), 90.0) == 90
    assert clip_length(_path(1e7), 90.0, frames=4) == 4
    with pytest.raises(FovrayError, match="--motion-frames"):
        clip_length(_path(1e7), 90.0)


def test_a_clip_set_beyond_half_the_memory_is_refused():
    check_clip_memory(10, 64, 64, memory=10**9)
    with pytest.raises(FovrayError, match="fewer --motion-frames"):
        check_clip_memory(100000, 2064, 2240, memory=64 * 2**30)


def test_trace_times_are_bounded_like_a_head_paths():
    GazeTrace([-1e7, 1e7], [[0.5, 0.5], [0.5, 0.5]])
    with pytest.raises(FovrayError, match="1e\\+07"):
        GazeTrace([-1e308, 1e308], [[0.5, 0.5], [0.5, 0.5]])


def test_video_with_a_trace_spanning_1e308_s_is_one_line(tmp_path, capsys):
    pytest.importorskip("imageio_ffmpeg")
    trace = tmp_path / "t.csv"
    trace.write_text("t,x,y\n-1e308,0.5,0.5\n1e308,0.5,0.5\n")
    code = main(["video", *TINY, "--gaze-trace", str(trace), "--out", str(tmp_path / "c.mp4")])
    one_error(code, capsys.readouterr().err, "gaze trace times")


@pytest.mark.parametrize("w, h", [(8, 8000), (16384, 8)])
def test_sampling_check_of_a_sliver_display_is_finite(w, h):
    v = sampling_violation(w, h, 90.0, 0.25, 1.0, (w / 2, h / 2))
    assert np.isfinite(v) and v > 0


@pytest.mark.parametrize("flag, value", [("--gt-spp", "0"), ("--fps", "nan"), ("--jod-eyes", "bogus"),
                                         ("--saccades", "3"), ("--motion-frames", "4"), ("--motion-out", "x")])
def test_motion_options_without_motion_are_refused(tmp_path, capsys, flag, value):
    code = main(["sweep", *TINY, "--ratios", "0.5", "--alphas", "1", "--frames", "1", "--warmup", "0",
                 flag, value, "--out", str(tmp_path / "o")])
    one_error(code, capsys.readouterr().err, flag)
    assert not (tmp_path / "o").exists()


def test_an_empty_scheduler_address_is_refused(tmp_path, capsys):
    pytest.importorskip("distributed")
    code = main(["sweep", *TINY, "--ratios", "0.5", "--alphas", "1", "--frames", "1", "--warmup", "0",
                 "--scheduler", "", "--out", str(tmp_path / "o")])
    one_error(code, capsys.readouterr().err, "scheduler address ''")


def test_frame_files_appear_only_as_a_whole_set(tmp_path):
    targets = [tmp_path / f"frame_{i:04d}.png" for i in range(3)]
    kept = FrameFiles(targets)
    for i in range(3):
        kept.write(i, b"png %d" % i)
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == []
    kept.commit()
    assert [p.read_bytes() for p in targets] == [b"png 0", b"png 1", b"png 2"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [p.name for p in targets]  # no staging folder left

    other = tmp_path / "other"
    other.mkdir()
    dropped = FrameFiles([other / "frame_0000.png", other / "frame_0001.png"])
    dropped.write(0, b"png")
    dropped.discard()
    assert list(other.iterdir()) == []


@pytest.fixture
def sigint_restored():
    import signal

    from fovray import interrupts

    old = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)  # a suite run as a background job ignores SIGINT
    yield interrupts
    signal.signal(signal.SIGINT, signal.default_int_handler)
    interrupts.install()  # clears the record
    signal.signal(signal.SIGINT, old)


def _ctrl_c():
    import os
    import signal
    import time

    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.05)  # the handler runs at the next bytecode


def test_a_swallowed_ctrl_c_still_stops_every_output(tmp_path, sigint_restored):
    from fovray.outputs import write_atomic

    sigint_restored.install()
    try:
        _ctrl_c()
    except BaseException:  # noqa: BLE001  (what trimesh's optional imports and __del__ do with it)
        pass
    with pytest.raises(KeyboardInterrupt):
        write_atomic(tmp_path / "out.png", b"data")
    assert list(tmp_path.iterdir()) == []


def test_a_handled_ctrl_c_is_forgotten_by_the_next_run(tmp_path, sigint_restored):
    """The record outlives handled() (the interrupted command writes nothing more), and forget()
    ends it, so that the process's next run (a test, a notebook cell) may write again."""
    from fovray.outputs import write_atomic

    sigint_restored.install()
    with pytest.raises(KeyboardInterrupt):
        _ctrl_c()
    sigint_restored.handled()
    with pytest.raises(KeyboardInterrupt):
        write_atomic(tmp_path / "out.png", b"data")
    sigint_restored.forget()
    write_atomic(tmp_path / "out.png", b"data")
    assert (tmp_path / "out.png").read_bytes() == b"data"


def test_ctrl_c_held_during_imports_arrives_after_them(sigint_restored):
    sigint_restored.install()
    reached_end = False
    with pytest.raises(KeyboardInterrupt):
        with sigint_restored.held():
            _ctrl_c()
            reached_end = True  # the import block is not cut short (nor can it swallow the interrupt)
    assert reached_end


@pytest.mark.parametrize("position", [[0, 1, 3, 4], np.array(["a", "b", "c"]), [0, None, 3], [0, float("nan"), 3]])
def test_head_pose_takes_three_finite_numbers(position):
    from fovray.display.camera import HeadPose

    with pytest.raises(FovrayError, match="head pose position"):
        HeadPose(position, [0, 1, 0], [0, 1, 0])
    assert HeadPose([0, 1, 3], (0, 1, 0), np.array([0, 1, 0])).position.dtype == np.float64  # lists work too


def test_renderer_refuses_passes_that_leave_out_the_frame_and_a_notice_that_cannot_write():
    from fovray.render import Renderer
    from fovray.scene import load_scene

    scene = load_scene(None)
    with pytest.raises(FovrayError, match="write no 'display'"):
        Renderer(scene, width=24, device="cpu", passes=(), notice=None)
    with pytest.raises(FovrayError, match="notice 5 is not usable"):
        Renderer(scene, width=24, device="cpu", notice=5)
    r = Renderer(scene, width=24, device="cpu", notice=None)
    with pytest.raises(FovrayError, match="eyes None is not usable"):
        r.gaze_pixels(None, gaze=(0.5, 0.5))


# ---------------------------------------------------------------- the second probe's findings


def test_a_sweep_out_named_like_a_working_folder_is_refused(tmp_path, capsys):
    code = main(["sweep", *TINY, "--ratios", "0.5", "--alphas", "1", "--frames", "1", "--warmup", "0",
                 "--out", str(tmp_path / "s.partial")])
    one_error(code, capsys.readouterr().err, ".partial")


def test_a_linked_parts_folder_is_refused(tmp_path, capsys):
    pytest.importorskip("pyarrow")
    other = tmp_path / "other_parts"
    other.mkdir()
    (other / "keep.txt").write_text("another sweep's")
    (tmp_path / "t.partial").mkdir()
    (tmp_path / "t.partial" / "parts").symlink_to(other)
    code = main(["sweep", *TINY, "--ratios", "0.5", "--alphas", "1", "--frames", "1", "--warmup", "0",
                 "--resume", "--out", str(tmp_path / "t")])
    one_error(code, capsys.readouterr().err, "symbolic link")
    assert [p.name for p in other.iterdir()] == ["keep.txt"]


def test_render_checks_its_whole_output_set_before_writing(tmp_path, capsys):
    (tmp_path / "c.json").mkdir()  # the sidecar's name is taken by a folder
    code = main(["render", *TINY, "--aov", "depth", "--out", str(tmp_path / "c.png")])
    one_error(code, capsys.readouterr().err, "c.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.json"]


def test_output_names_near_the_limit_work_and_beyond_it_are_one_line(tmp_path, capsys):
    ok = tmp_path / ("b" * 245 + ".png")  # the sidecar's name is 250 bytes: legal, its temp file's was not
    assert main(["render", *TINY, "-q", "--out", str(ok)]) == 0
    assert ok.exists() and ok.with_suffix(".json").exists()
    code = main(["render", *TINY, "--out", str(tmp_path / ("b" * 252 + ".png"))])
    one_error(code, capsys.readouterr().err, "at most 255")


@pytest.mark.parametrize("args, kw", [((None,), {}), ((b"x.png",), {}), (("a.png",), {"aovs": None}),
                                      (("a.png",), {"aovs": "depth"}), (("a.png",), {"protect": [3]}),
                                      (("a\0b.png",), {}), (("d.png",), {})])
def test_frame_save_refuses_odd_arguments(tmp_path, monkeypatch, args, kw):
    from fovray.render import Renderer
    from fovray.scene import load_scene

    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.png").mkdir()
    f = Renderer(load_scene(None), width=24, device="cpu", notice=None).render()
    with pytest.raises(FovrayError, match="is not usable|is a folder"):
        f.save(*args, **kw)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.png"]


def test_a_frame_is_stale_once_its_renderer_changes_settings():
    from fovray.render import Foveation
    from fovray.render import Renderer
    from fovray.scene import load_scene

    r = Renderer(load_scene(None), width=24, device="cpu", notice=None)
    f = r.render()
    f.sidecar()
    r.set_foveation(Foveation(enabled=False))
    with pytest.raises(FovrayError, match="changed its settings"):
        f.sidecar()
    g = r.render()
    r.set_ipd(0.07)
    with pytest.raises(FovrayError, match="changed its settings"):
        g.aov("depth")
    h = r.render()
    with r.settings(ipd=0.05):
        pass  # restored: the same settings, but they moved in between
    with pytest.raises(FovrayError, match="changed its settings"):
        h.image


@pytest.mark.parametrize("targets, token", [
    ([{"name": "top\nTraceback", "position": [0, 0, 0]}], "printable"),
    ([{"name": "dup", "position": [0, 0, 0]}, {"name": "dup", "position": [1, 0, 0]}], "another gaze target"),
    ([{"name": "0,0,0", "position": [0, 0, 0]}], "point x,y,z"),
    ([{"name": "n" * 65, "position": [0, 0, 0]}], "1..64"),
])
def test_gaze_target_names_are_unique_printable_and_not_points(tmp_path, targets, token):
    from fovray.scene import load_scene

    (tmp_path / "plane.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nf 1 2 3\n")
    (tmp_path / "scene.json").write_text(json.dumps({"mesh": "plane.obj", "gaze_targets": targets}))
    with pytest.raises(FovrayError, match=token):
        load_scene(str(tmp_path))


@pytest.mark.slow
def test_a_hand_edited_part_or_reference_is_run_again(tmp_path, capsys):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    args = ["sweep", *TINY, "-q", "--ratios", "0.5,0.25", "--alphas", "1", "--frames", "1", "--warmup", "0"]
    out = tmp_path / "s"
    assert main([*args, "--out", str(out)]) == 0
    before = json.loads((out / "sweep.json").read_text())
    part = next(p for p in sorted((out / "parts").glob("*.parquet")) if "ratio" in json.dumps(pq.read_table(p).to_pylist()))
    t = pq.read_table(part)
    i = t.schema.get_field_index("ms")
    edited = t.set_column(i, "ms", pa.array([None], pa.float64())).replace_schema_metadata(t.schema.metadata)
    pq.write_table(edited, part)  # its digest kept, its content changed
    ref = next((out / "parts").glob("*.ref.npz"))
    with np.load(ref) as z:
        meta = json.loads(z["meta"].tobytes().decode())
        keep = {k: z[k] for k in z.files}
    meta["header"] = {}
    keep["meta"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    np.savez(ref, **keep)
    capsys.readouterr()
    assert main([*args, "--resume", "--out", str(out)]) == 0, capsys.readouterr().err
    after = json.loads((out / "sweep.json").read_text())
    assert [r["label"] for r in after["settings"]] == [r["label"] for r in before["settings"]]
    assert all(r["ms"] is not None and r["ms"] > 0 for r in after["settings"])


@pytest.mark.parametrize("value", ["", ",", "depth,,normal"])
def test_an_aov_list_with_an_empty_item_is_refused(tmp_path, capsys, value):
    code = main(["render", *TINY, "--aov", value, "--out", str(tmp_path / "a.png")])
    one_error(code, capsys.readouterr().err, "--aov")
    assert list(tmp_path.iterdir()) == []


def test_scenes_of_a_file_says_it_is_a_file(tmp_path, capsys):
    f = tmp_path / "f.txt"
    f.write_text("x")
    one_error(main(["scenes", str(f)]), capsys.readouterr().err, "is a file")


def test_a_scene_json_given_from_inside_its_folder_is_named_after_the_folder(tmp_path, monkeypatch):
    from fovray.scene import load_scene

    d = tmp_path / "my_room"
    d.mkdir()
    (d / "plane.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nf 1 2 3\n")
    (d / "scene.json").write_text(json.dumps({"mesh": "plane.obj"}))
    monkeypatch.chdir(d)
    assert load_scene("scene.json").name == "my_room"


def test_a_first_row_with_a_typo_is_an_error_not_a_header(tmp_path):
    from fovray.motion import read_trace

    f = tmp_path / "t.csv"
    f.write_text("0,0.5,x\n0.1,0.5,0.5\n0.2,0.6,0.5\n")
    with pytest.raises(FovrayError, match="line 1: 'x' is not a number"):
        read_trace(f)
    f.write_text("time,gaze_x,gaze_y\n0.1,0.5,0.5\n0.2,0.6,0.5\n")  # another tool's header names
    assert read_trace(f).times.tolist() == [0.1, 0.2]
