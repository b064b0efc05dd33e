"""fovray sweep as tasks: on a local Dask cluster, through a worker crash, resumed after an interrupt.

Tiny on purpose: 24 x 16 per eye on the CPU, 2 scenes (the built-in room and a box-and-floor OBJ
written here), 2 ratios x 2 alphas, one timed frame, PSNR/SSIM only. One cluster of 2 worker
processes is shared by the module (starting workers is most of the time).
"""

from __future__ import annotations

import json
import os
import signal
import time

import pytest

pytest.importorskip("distributed", reason="dask.distributed not installed (pip install 'fovray[cluster]')")
pytest.importorskip("pyarrow", reason="pyarrow not installed (pip install 'fovray[cluster]')")

from fovray.cli import main  # noqa: E402
from fovray.sweep import time_columns  # noqa: E402

FAST = ["--width", "24", "--height", "16", "--device", "cpu", "--frames", "1", "--warmup", "0",
        "--metrics", "psnr,ssim", "--no-progress"]
GRID = ["--ratios", "0.5,0.25", "--alphas", "1,2"]
N_TASKS = 2 * (1 + 2 * 2)  # per scene: the reference and 4 settings

OBJ = """# a floor and two boxes
v -2 0 -2
v 2 0 -2
v 2 0 2
v -2 0 2
f 1 3 2
f 1 4 3
""" + "".join(
    "".join(f"v {x0 + dx} {dy} {z0 + dz}\n" for dx in (0, s) for dy in (0, s) for dz in (0, s))
    + "".join(f"f {' '.join(str(b + i) for i in tri)}\n"
              for tri in ((1, 2, 4), (1, 4, 3), (5, 7, 8), (5, 8, 6), (1, 5, 6), (1, 6, 2),
                          (3, 4, 8), (3, 8, 7), (1, 3, 7), (1, 7, 5), (2, 6, 8), (2, 8, 4)))
    for b, (x0, z0, s) in ((4, (-1.0, -0.5, 0.8)), (12, (0.4, 0.3, 0.5)))
)


def _settings(out) -> list[dict]:
    return json.loads((out / "sweep.json").read_text())["settings"]


def _untimed(rows, drop=()) -> list[dict]:
    """Rows without the columns a clock measured (and `drop`): what must match to the last digit."""
    skip = set(time_columns()) | set(drop)
    return [{k: v for k, v in r.items() if k not in skip} for r in rows]


@pytest.fixture(scope="module")
def scenes(tmp_path_factory) -> str:
    p = tmp_path_factory.mktemp("scenes") / "boxes.obj"
    p.write_text(OBJ)
    return f"builtin,{p}"


@pytest.fixture(scope="module")
def in_process(scenes, tmp_path_factory):
    """The reference run: the same sweep in this process, in order."""
    out = tmp_path_factory.mktemp("local") / "out"
    assert main(["sweep", scenes, *FAST, *GRID, "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def cluster():
    import logging

    from distributed import LocalCluster

    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                     silence_logs=logging.ERROR)
    yield c.scheduler_address
    c.close()


def test_in_process_run_writes_every_output(in_process, scenes):
    rows = _settings(in_process)
    assert len(rows) == N_TASKS and [r["task"] for r in rows] == sorted(r["task"] for r in rows)
    assert [r["scene"] for r in rows] == ["default"] * 5 + ["boxes"] * 5
    assert [r["label"] for r in rows[:5]] == ["full", "r0.5 a1 b1", "r0.5 a2 b1", "r0.25 a1 b1", "r0.25 a2 b1"]
    doc = json.loads((in_process / "sweep.json").read_text())
    assert [g["scene"]["name"] for g in doc["groups"]] == ["default", "boxes"]
    assert doc["header"] == doc["groups"][0] and doc["header"]["metrics"] == ["psnr", "ssim"]
    names = {p.name for p in in_process.iterdir()}
    assert {"sweep.csv", "sweep.json", "rows.parquet", "parts", "s000-g000-default", "s001-g000-boxes"} == names
    assert (in_process / "s001-g000-boxes" / "quality_vs_ratio.png").is_file() or "plots" in doc["header"]["skipped"]
    assert len(list((in_process / "parts").glob("*.parquet"))) == N_TASKS
    assert not in_process.with_name("out.partial").exists()  # swapped in, nothing left beside it
    from fovray.sweep.parts import read_table

    table = read_table(in_process / "rows.parquet")
    assert [r["task"] for r in table] == [r["task"] for r in rows]
    assert table[1]["psnr"] == rows[1]["psnr"] and table[1]["rays_primary"] == rows[1]["rays_primary"]


@pytest.mark.slow
def test_cluster_rows_equal_in_process_rows(cluster, in_process, scenes, tmp_path):
    out = tmp_path / "out"
    assert main(["sweep", scenes, *FAST, *GRID, "--scheduler", cluster, "--out", str(out)]) == 0
    assert _untimed(_settings(out)) == _untimed(_settings(in_process))  # same keys, same metrics to the digit
    from distributed import Client

    from fovray.sweep.tasks import worker_cache

    with Client(cluster) as client:
        built = client.run(lambda: worker_cache().built)
    assert 2 <= sum(built.values()) <= 2 * 2  # a renderer per scene and worker at most, not one per task


def test_bad_input_met_on_a_worker_is_one_line_and_not_retried(cluster, tmp_path, capsys):
    out = tmp_path / "out"
    t = time.perf_counter()
    assert main(["sweep", "builtin", *FAST, "--width", "3", *GRID, "--scheduler", cluster, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fovray: error: width 3"), err
    assert time.perf_counter() - t < 30
    assert not out.exists() and not (tmp_path / "out.partial").exists()


def test_a_killed_worker_does_not_stop_the_sweep(cluster, in_process, tmp_path):
    """SIGKILL the worker that holds tasks once the first task is back: the scheduler reruns them."""
    from distributed import Client

    from fovray import sweep

    killed = []
    with Client(cluster) as client:
        client.wait_for_workers(2, timeout=60)
        pids = client.run(os.getpid)

        def kill_one(task):
            if killed:
                return
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                killed.append((busy[0], client.processing()[busy[0]]))
                os.kill(pids[busy[0]], signal.SIGKILL)

        specs = [sweep.RendererSpec(sweep.BUILTIN, width=24, height=16, device="cpu")]
        settings = sweep.sweep_settings([0.5, 0.25], [1, 2])
        # more frames: tasks long enough that the killed worker is mid-task
        result = sweep.run_sweep(specs, settings, frames=40, warmup=0, metrics=("psnr", "ssim"), progress=False,
                                 notice=None, client=client, on_done=kill_one)
        client.wait_for_workers(2, timeout=60)  # the nanny restarts it for the tests after this one
    assert killed and killed[0][1], "no worker was busy when the first task finished"
    local = [r for r in _settings(in_process) if r["scene"] == "default"]
    got = sweep.finite(result["settings"])
    assert _untimed(got, drop=("task",)) == _untimed(local, drop=("task",))


@pytest.mark.slow
def test_resume_runs_only_the_missing_tasks(scenes, in_process, tmp_path, monkeypatch, capsys):
    import fovray.sweep.run as run

    out = tmp_path / "out"
    assert main(["sweep", scenes, *FAST, "--ratios", "0.5", "--alphas", "4", "--out", str(out)]) == 0
    capsys.readouterr()
    before = (out / "sweep.csv").read_bytes()  # an earlier sweep's results: untouched by the interrupt

    ran, real = [], run.run_task

    def counting(task, ref=None, cache=None):
        if len(ran) == 3 and not resuming:
            raise KeyboardInterrupt  # Ctrl-C during the 4th task
        ran.append(task.key)
        return real(task, ref, cache)

    monkeypatch.setattr(run, "run_task", counting)
    resuming = False
    assert main(["sweep", scenes, *FAST, *GRID, "--out", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fovray: interrupted; the 3 tasks it finished are kept: rerun with --resume"]
    assert (out / "sweep.csv").read_bytes() == before
    first = list(ran)
    assert len(list((tmp_path / "out.partial" / "parts").glob("*.parquet"))) == 3

    ran.clear()
    resuming = True
    assert main(["sweep", scenes, *FAST, *GRID, "--out", str(out), "--resume"]) == 0
    # the 3 finished here, and the second scene's reference, which the earlier sweep (same scene,
    # gaze and frames) had finished: neither is rendered again
    assert not set(ran) & set(first)
    assert len(ran) == N_TASKS - 3 - 1
    assert all(k.startswith("s000") for k in first) and not any(k.startswith("s001-g000-0000") for k in ran)
    assert _untimed(_settings(out)) == _untimed(_settings(in_process))
    assert len(list((out / "parts").glob("*.parquet"))) == N_TASKS  # the earlier sweep's own parts pruned
    assert not (tmp_path / "out.partial").exists()


@pytest.mark.slow
def test_an_interrupted_run_resumes_on_the_cluster(cluster, scenes, in_process, tmp_path):
    """Interrupted here after 3 tasks, resumed on the cluster: the finished reference's image is
    handed to its remaining settings there; only the missing tasks run."""
    from distributed import Client

    from fovray import sweep

    specs = [sweep.RendererSpec(s, width=24, height=16, device="cpu") for s in scenes.split(",")]
    settings = sweep.sweep_settings([0.5, 0.25], [1, 2])
    kw = dict(frames=1, warmup=0, metrics=("psnr", "ssim"), progress=False, notice=None)
    out, first, second = tmp_path / "out", [], []

    def stop(task):
        first.append(task.key)
        if len(first) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(specs, settings, parts=sweep.prepare_out(out), on_done=stop, **kw)
    parts = sweep.prepare_out(out, resume=True)
    with Client(cluster) as client:
        result = sweep.run_sweep(specs, settings, client=client, parts=parts, resume=True,
                                 on_done=lambda t: second.append(t.key), **kw)
    assert len(second) == N_TASKS - 3 and not set(first) & set(second)
    sweep.write_sweep(result, out, parts=parts)
    assert _untimed(_settings(out), drop=("task",)) == _untimed(_settings(in_process), drop=("task",))


def test_a_fresh_run_does_not_discard_an_interrupted_one(scenes, tmp_path, capsys):
    out = tmp_path / "out"
    (tmp_path / "out.partial" / "parts").mkdir(parents=True)
    (tmp_path / "out.partial" / "parts" / "s000-g000-0000-0123456789.parquet").write_bytes(b"x")
    assert main(["sweep", scenes, *FAST, *GRID, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted sweep" in err[0] and "--resume" in err[0]


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:9", "localhost"])
def test_bad_scheduler_address_is_one_line(address, scenes, tmp_path, capsys):
    t = time.perf_counter()
    out = tmp_path / "out"
    assert main(["sweep", scenes, *FAST, *GRID, "--scheduler", address, "--connect-timeout", "2",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fovray: error:") and repr(address) in err[0], err
    assert time.perf_counter() - t < 30
    assert not out.exists() and not (tmp_path / "out.partial").exists()


def test_output_folder_holding_other_files_is_refused(scenes, tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert main(["sweep", scenes, *FAST, *GRID, "--out", str(out)]) == 2
    assert "not a sweep's" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "keep me"


@pytest.mark.slow
def test_workers_flag_starts_a_local_cluster_and_prints_its_dashboard(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", "builtin", *FAST, "--ratios", "0.5", "--alphas", "1", "--workers", "1",
                 "--out", str(out)]) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "local Dask cluster of 1 worker process;" in ln]
    assert len(lines) == 1 and "dashboard http" in lines[0], err
    assert "Traceback" not in err
    assert len(_settings(out)) == 2


def test_workers_must_be_positive(tmp_path, capsys):
    assert main(["sweep", "builtin", *FAST, "--workers", "0", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--workers 0" in err[0]


def test_several_gazes_of_one_scene_are_groups_of_one_scene():
    """The same spec twice with two gazes: one scene (s000), two groups, each row at its own gaze."""
    from fovray import sweep

    spec = sweep.RendererSpec(sweep.BUILTIN, width=24, height=16, device="cpu")
    result = sweep.run_sweep([spec, spec], sweep.sweep_settings([0.5], [2]), gaze=[(0.5, 0.5), (0.25, 0.5)],
                             frames=1, warmup=0, metrics=("psnr", "ssim"), progress=False, notice=None)
    assert [g["group"] for g in result["groups"]] == ["s000-g000", "s000-g001"]
    assert [(r["group"], r["label"], r["gaze_lx"]) for r in result["settings"]] == [
        ("s000-g000", "full", 0.5), ("s000-g000", "r0.5 a2 b1", 0.5),
        ("s000-g001", "full", 0.25), ("s000-g001", "r0.5 a2 b1", 0.25)]
    assert result["groups"][1]["gaze"]["px"][0] == [0.25 * 24, 0.5 * 16]
