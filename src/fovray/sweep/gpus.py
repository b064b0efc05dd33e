"""A local Dask cluster of one worker per GPU (`fovray sweep --gpus all|N`).

Each worker process is started with `CUDA_VISIBLE_DEVICES` set to its one GPU, so inside it that
GPU is `cuda:0`, and with `resources={"GPU": 1}`, so the scheduler gives it one task at a time;
each keeps its own renderer cache (sweep.tasks), so a scene's BVH is built once per GPU.

This is what dask-cuda's LocalCUDACluster does for a sweep's needs; it is built here on
distributed's SpecCluster because LocalCUDACluster asks NVML for the devices when it starts, so
its pinning could not be tested on a machine without a GPU, and its extras (memory spilling, UCX)
serve data frames, not renders. A multi-node cluster needs none of this: start one
`dask worker --resources GPU=1` per GPU with CUDA_VISIBLE_DEVICES set (docs/cluster.md) and pass
`--scheduler`.
"""

from __future__ import annotations

import os
import shutil
import subprocess

from ..errors import FovrayError

GPUS_ALLOWED = "'all' or a whole number 1..64 of the visible GPUs"


def visible_gpus(env: dict | None = None, probe=None) -> list[str]:
    """The GPUs this process may use, as CUDA_VISIBLE_DEVICES entries (ids or UUIDs): the
    variable's own list where it is set, else every GPU the driver lists. `probe()` -> the
    driver's list (nvidia-smi by default; tests pass a fake one)."""
    env = os.environ if env is None else env
    if "CUDA_VISIBLE_DEVICES" in env:
        return [d.strip() for d in env["CUDA_VISIBLE_DEVICES"].split(",") if d.strip() and d.strip() != "-1"]
    return list((probe or _nvidia_smi)())


def _nvidia_smi() -> list[str]:
    # Asked of the driver's tool, not of CUDA: initialising CUDA in the process that starts the
    # workers would hold a context on every GPU for the whole sweep.
    exe = shutil.which("nvidia-smi")
    if exe is None:
        return []
    try:
        out = subprocess.run([exe, "--query-gpu=index", "--format=csv,noheader"], capture_output=True,
                             text=True, timeout=20, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return []
    return [line.strip() for line in out.splitlines() if line.strip()]


def pick_gpus(gpus, env: dict | None = None, probe=None) -> list[str]:
    """`--gpus` ('all', or N: the first N visible) -> the CUDA_VISIBLE_DEVICES entry of each worker."""
    have = visible_gpus(env, probe)
    if gpus == "all":
        n = len(have)
    else:
        try:
            n = int(gpus)
        except (TypeError, ValueError):
            n = None
        if n is None or isinstance(gpus, bool) or not 1 <= n <= 64 or str(gpus).strip() != str(n):
            raise FovrayError(f"--gpus {gpus!r} is not usable: allowed {GPUS_ALLOWED}")
    if not have:
        raise FovrayError(f"--gpus {gpus} is not usable: no GPU is visible (CUDA_VISIBLE_DEVICES or nvidia-smi); "
                          "allowed --workers N for a CPU cluster")
    if n > len(have):
        raise FovrayError(f"--gpus {n} is not usable: {len(have)} GPU{'s' if len(have) != 1 else ''} visible "
                          f"({','.join(have)}); allowed 1..{len(have)} or 'all'")
    return have[:n]


def worker_specs(devices: list[str], preload: str = "fovray.sweep.worker") -> dict:
    """SpecCluster worker specs: one single-threaded Nanny per device, pinned to it."""
    from distributed import Nanny

    return {f"gpu-{d}": {"cls": Nanny, "options": {"nthreads": 1, "resources": {"GPU": 1},
                                                   "env": {"CUDA_VISIBLE_DEVICES": d}, "preload": [preload],
                                                   "name": f"gpu-{d}"}}
            for d in devices}


def gpu_cluster(devices: list[str], silence_logs: int):
    """A started local cluster of one worker per device (closed by the caller)."""
    from distributed import Scheduler, SpecCluster

    scheduler = {"cls": Scheduler, "options": {"dashboard_address": ":0"}}
    return SpecCluster(workers=worker_specs(devices), scheduler=scheduler, silence_logs=silence_logs)
