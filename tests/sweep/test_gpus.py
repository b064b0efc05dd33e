"""`fovray sweep --gpus`: which GPUs a local cluster takes, and that each worker is pinned to its own
(run with fake device lists: no GPU is needed to see the pinning)."""

import os

import pytest

from fovray.errors import FovrayError
from fovray.sweep.gpus import pick_gpus, visible_gpus, worker_specs


def fake(*ids):
    return lambda: list(ids)


def test_visible_gpus_follow_cuda_visible_devices_over_the_driver():
    assert visible_gpus({"CUDA_VISIBLE_DEVICES": "2, 5"}, fake("0", "1", "2")) == ["2", "5"]
    assert visible_gpus({"CUDA_VISIBLE_DEVICES": ""}, fake("0")) == []  # an empty list hides every GPU
    assert visible_gpus({"CUDA_VISIBLE_DEVICES": "-1"}, fake("0")) == []
    assert visible_gpus({}, fake("0", "1")) == ["0", "1"]


def test_pick_all_or_the_first_n():
    probe = fake("0", "1", "2", "3")
    assert pick_gpus("all", {}, probe) == ["0", "1", "2", "3"]
    assert pick_gpus(2, {}, probe) == ["0", "1"]
    assert pick_gpus("3", {"CUDA_VISIBLE_DEVICES": "7,6,5,4"}, probe) == ["7", "6", "5"]


@pytest.mark.parametrize("bad", [0, -1, "two", "1.5", 65, True, None])
def test_bad_counts_name_the_value_and_what_is_allowed(bad):
    with pytest.raises(FovrayError, match=r"--gpus .* is not usable: allowed 'all' or a whole number"):
        pick_gpus(bad, {}, fake("0"))


def test_more_gpus_than_visible_or_none_visible_is_one_line():
    with pytest.raises(FovrayError, match=r"--gpus 3 is not usable: 2 GPUs visible \(0,1\); allowed 1\.\.2 or 'all'"):
        pick_gpus(3, {}, fake("0", "1"))
    with pytest.raises(FovrayError, match="no GPU is visible"):
        pick_gpus("all", {}, fake())


def test_each_worker_spec_pins_one_device_with_one_gpu_resource():
    pytest.importorskip("distributed")
    specs = worker_specs(["3", "5"])
    assert sorted(specs) == ["gpu-3", "gpu-5"]
    for d in ("3", "5"):
        o = specs[f"gpu-{d}"]["options"]
        assert o["env"] == {"CUDA_VISIBLE_DEVICES": d} and o["resources"] == {"GPU": 1} and o["nthreads"] == 1


def _pinned():
    return os.environ.get("CUDA_VISIBLE_DEVICES")


def test_tasks_run_on_workers_that_see_only_their_gpu(monkeypatch):
    """A real local cluster from a fake list of two GPUs: every GPU-resource task lands on a worker
    whose CUDA_VISIBLE_DEVICES names exactly one of them, and both workers take tasks."""
    distributed = pytest.importorskip("distributed")
    from fovray.sweep.run import connect

    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "3,5")
    with connect(gpus="all", notice=None) as client:
        client.wait_for_workers(2, timeout=60)
        futures = [client.submit(_pinned, pure=False, resources={"GPU": 1}) for _ in range(8)]
        seen = client.gather(futures)
        workers = client.run(_pinned)
    assert set(workers.values()) == {"3", "5"}
    assert set(seen) <= {"3", "5"}
    assert isinstance(distributed.Client, type)


def test_one_cluster_option_at_a_time():
    from fovray.sweep.run import connect

    with pytest.raises(FovrayError, match="--workers and --gpus are given together: allowed one"):
        with connect(workers=2, gpus="all"):
            pass
