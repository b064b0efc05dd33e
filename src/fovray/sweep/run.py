"""Running a sweep's tasks: in this process, in order (the default), or on a Dask cluster.

On Dask every task is submitted at once with its reference's future as an argument, so the
scheduler runs a reference before its settings and moves its image to where they run. Finished
tasks come back through `as_completed`; each row is written as a Parquet part right away (the
`--resume` state). A task whose worker dies is rerun by the scheduler (its `allowed-failures`);
one that raises is retried `retries` times; bad input (FovrayError) comes back once, as one line.
"""

from __future__ import annotations

import contextlib
import sys
import uuid
import warnings
from pathlib import Path

from ..errors import FovrayError
from ..progress import Progress
from . import parts as P
from .settings import DEFAULT_BINS, DEFAULT_FOVEA_DEG, BUILTIN, available_optional, chosen_metrics
from .tasks import (RendererCache, RendererSpec, Task, check_sampling, check_task_numbers, plan_tasks, remote_task,
                    run_task)

CLUSTER_INSTALL = "pip install 'fovray[cluster]'"
WORKER_HELP = "dask worker tcp://SCHEDULER:8786 --nthreads 1 --resources GPU=1"


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


# ---------------------------------------------------------------------------------------------
# Connecting
# ---------------------------------------------------------------------------------------------


@contextlib.contextmanager
def connect(scheduler: str | None = None, workers: int | None = None, *, timeout: float = 10.0,
            gpu: bool = False, notice="stderr", gpus=None):
    """A dask.distributed Client for the sweep, or None (in-process) when none is given.
    `scheduler`: address of a running scheduler ('tcp://HOST:PORT'); `workers`: start a local
    cluster of that many processes, one thread each (with a GPU resource each when `gpu`);
    `gpus` ('all' or N): a local cluster of one worker per visible GPU, each pinned to its own
    (sweep.gpus). A local cluster prints its dashboard address. Closed (and the local cluster
    stopped) on leaving the block."""
    notice = sys.stderr if notice == "stderr" else notice
    given = [name for name, v in (("--scheduler", scheduler), ("--workers", workers), ("--gpus", gpus)) if v is not None]
    if len(given) > 1:
        raise FovrayError(f"{' and '.join(given)} are given together: allowed one (a running cluster, or a local one)")
    if not (isinstance(timeout, (int, float)) and 0 < timeout <= 3600):  # checked unused too: a typo either way
        raise FovrayError(f"connect timeout {timeout!r} s is out of range: allowed 0 < s <= 3600")
    if not given:
        yield None
        return
    devices = None
    if gpus is not None:
        from .gpus import pick_gpus

        devices = pick_gpus(gpus)  # checked before Dask is imported: a bad value is the user's line
    if workers is not None and not (isinstance(workers, int) and 1 <= workers <= 1024):
        raise FovrayError(f"--workers {workers!r} is out of range: allowed 1..1024 processes")
    try:
        import logging

        import distributed
    except ImportError:
        raise FovrayError(f"--scheduler / --workers need Dask, which is not installed: {CLUSTER_INSTALL}") from None
    cluster = None
    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise FovrayError(f"scheduler address {scheduler!r} is not usable: allowed tcp://HOST:PORT")
        try:
            client = distributed.Client(scheduler, timeout=timeout)
        except Exception as exc:  # refused, unresolvable, timed out, not a scheduler: all one line
            raise FovrayError(f"scheduler {scheduler!r} is not reachable ({_one_line(exc)}): allowed the "
                              f"tcp://HOST:PORT of a running dask scheduler") from None
    else:
        if devices is not None:
            from .gpus import gpu_cluster

            cluster, workers = gpu_cluster(devices, silence_logs=logging.CRITICAL), len(devices)
        else:
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                               dashboard_address=":0", resources={"GPU": 1} if gpu else None,
                                               silence_logs=logging.CRITICAL, preload=["fovray.sweep.worker"])
        client = distributed.Client(cluster)
        if notice is not None:
            import importlib.util

            plural = "es" if workers != 1 else ""
            pinned = f", one per GPU ({','.join(devices)})" if devices is not None else ""
            bokeh = "" if importlib.util.find_spec("bokeh") else f" (its pages need bokeh: {CLUSTER_INSTALL})"
            print(f"fovray: local Dask cluster of {workers} worker process{plural}{pinned}; dashboard "
                  f"{client.dashboard_link}{bokeh}", file=notice)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _check_cluster(client, tasks: list[Task], timeout: float) -> None:
    if any(t.local is not None for t in tasks):
        raise FovrayError("a Renderer object runs in-process only: give RendererSpecs to run on a cluster")
    try:
        client.wait_for_workers(1, timeout=timeout)
    except Exception:
        raise FovrayError(f"the Dask cluster at {client.scheduler.address} has no worker after {timeout:g} s: "
                          f"start some with `{WORKER_HELP}`") from None
    if any(t.spec.wants_gpu for t in tasks):
        workers = client.scheduler_info().get("workers", {}).values()
        if not any(w.get("resources", {}).get("GPU", 0) >= 1 for w in workers):
            raise FovrayError(f"device 'cuda' asks for workers with a GPU resource, and no worker of the cluster has "
                              f"one: start them with `{WORKER_HELP}` (one per GPU, CUDA_VISIBLE_DEVICES set)")


# ---------------------------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------------------------


def run_tasks(tasks: list[Task], *, client=None, cache: RendererCache | None = None, parts: Path | None = None,
              resume: bool = False, progress: bool = True, have: dict | None = None, retries: int = 2,
              timeout: float = 10.0, on_done=None) -> dict:
    """Run `tasks` (from plan_tasks) and gather the result {"header", "groups", "settings", ...}.
    `client`: a dask.distributed Client, or None to run them here in order. `parts`: a folder for
    one Parquet part per finished task; with `resume`, tasks whose parts are there are skipped.
    `on_done(task)` is called after each finished task (its part written)."""
    if not (isinstance(retries, int) and 0 <= retries <= 100):
        raise FovrayError(f"retries {retries!r} is out of range: allowed 0..100")
    have = have if have is not None else available_optional(None, progress)
    if resume and parts is None:
        raise FovrayError("resume needs the parts folder of the earlier run (prepare_out)")
    parts = Path(parts) if parts is not None else None
    by_key = {t.key: t for t in tasks}
    rows, refs = P.read_parts(parts, tasks) if (resume and parts is not None) else ({}, {})
    for k in [k for k in rows if by_key[k].is_reference and k not in refs]:
        del rows[k]  # a reference whose image is gone runs again
    todo = [t for t in tasks if t.key not in rows]
    headers = {k: ref["header"] for k, ref in refs.items()}
    waiting: dict = {}  # settings still to run, per reference: its image is dropped after the last
    for t in todo:
        if not t.is_reference:
            waiting[t.ref_key] = waiting.get(t.ref_key, 0) + 1
    refs = {k: ref for k, ref in refs.items() if waiting.get(k)}
    bar = Progress(len(tasks), "sweep", "task", initial=len(tasks) - len(todo),
                   enabled=progress and have.get("progress", False), plain=False)

    def finish(res: dict) -> None:
        if "error" in res:
            raise FovrayError(res["error"])
        task = by_key[res["key"]]
        if parts is not None:
            P.write_part(parts, res)
        rows[task.key] = res["row"]
        if task.is_reference:
            headers[task.key] = res["ref"]["header"]
            if waiting.get(task.key):
                refs[task.key] = res["ref"]
        elif task.ref_key in waiting:
            waiting[task.ref_key] -= 1
            if not waiting[task.ref_key]:
                refs.pop(task.ref_key, None)
        bar.step(res["row"]["label"])
        if on_done is not None:
            on_done(task)

    try:
        if client is None:
            cache = cache if cache is not None else RendererCache()
            for t in todo:
                finish(run_task(t, None if t.is_reference else refs[t.ref_key], cache))
        else:
            _check_cluster(client, todo, timeout)
            _run_on_dask(client, todo, refs, finish, retries)
    except BaseException:
        _drop_if_empty(parts)  # a run that failed before its first task finished leaves nothing behind
        raise
    finally:
        bar.close()
    return _gather(tasks, rows, headers, have)


def _drop_if_empty(parts: Path | None) -> None:
    if parts is not None:
        for d in (parts, parts.parent):  # the parts folder, then <out>.partial if nothing else is there
            if d is parts.parent and not d.name.endswith(".partial"):
                return
            try:
                d.rmdir()
            except OSError:
                return


def _run_on_dask(client, todo: list[Task], refs: dict, finish, retries: int) -> None:
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]  # a key per run: a cluster shared by several sweeps never mixes them up
    futures: dict = {}
    for t in todo:
        if t.is_reference:
            dep = None
        elif t.ref_key in futures:
            dep = futures[t.ref_key]
        else:  # its reference finished in an earlier run: its payload, as a task (rerun if its worker dies)
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=".*[Ll]arge object")
                dep = futures[t.ref_key] = client.submit(_given, {"ref": refs[t.ref_key]}, pure=False,
                                                         key=f"fovray-{t.ref_key}-{token}-given")
        futures[t.key] = client.submit(remote_task, t, dep, key=f"fovray-{t.key}-{token}", pure=False,
                                       retries=retries, resources={"GPU": 1} if t.spec.wants_gpu else None)
    by_future = {futures[t.key].key: t.key for t in todo}
    pending = as_completed([futures[t.key] for t in todo])
    try:
        for fut in pending:
            try:
                res = fut.result()
            except Exception as exc:
                if type(exc).__name__ in ("KilledWorker", "CancelledError", "FutureCancelledError"):
                    raise FovrayError(f"task {by_future[fut.key]} did not finish on the cluster ({_one_line(exc)}): "
                                      "its workers died each time it ran") from None
                raise
            finish(res)
            # drop our handle: the cluster keeps a reference's image only while its settings need it
            del futures[by_future[fut.key]], fut
    finally:
        client.cancel(list(futures.values()))


def _given(payload):
    return payload


def _gather(tasks: list[Task], rows: dict, headers: dict, have: dict) -> dict:
    skipped = [k for k in ("flip", "jod", "plots") if not have.get(k)]
    groups = [{**headers[t.key], "skipped": skipped} for t in tasks if t.is_reference]
    ordered = [rows[k] for k in sorted(rows)]
    return {"header": groups[0], "groups": groups, "settings": ordered, "plots_available": have.get("plots", False)}


def run_sweep(target, settings, *, gaze=None, fixate=None, frames: int = 10, warmup: int = 2,
              fovea_deg: float = DEFAULT_FOVEA_DEG, bins: int = DEFAULT_BINS, metrics: tuple[str, ...] | None = None,
              progress: bool = True, notice="stderr", client=None, parts=None, resume: bool = False,
              retries: int = 2, scenes=None, on_done=None, ref_spp: int | None = None, history: int = 0) -> dict:
    """Time and compare the full-resolution frame and every setting, per scene. Returns
    {"header" (the first scene's), "groups" (a header per scene and gaze), "settings" (every row,
    sorted by task key), "plots_available"}.

    `target`: a Renderer (in-process only), a RendererSpec, or a list of them (several scenes).
    `gaze` / `fixate` are as for Renderer.render, the same for every setting; `gaze` may also be a
    list of such gazes, `fixate` a list of points, one per target. The renderer's own foveation
    (lens; inset, map, shape and filter unless the setting has a method) is kept; ratio, alpha and
    blur come from each setting. The iso-quality table is `iso_table(result, targets)`. `metrics`: a subset of
    psnr, ssim, flip, jod (None: every installed one). `scenes`: Scenes already loaded here, by
    spec scene name (the in-process run reuses them).

    Path shading: every frame is compared with a converged full-resolution reference of `ref_spp`
    path samples per pixel (None: DEFAULT_REF_SPP), rendered once per (scene, gaze); the "full"
    row is then the full-resolution 1-spp frame against it. `history`: frames drawn at the gaze,
    from an empty history, before each compared frame (what a temporal accumulator needs).
    """
    from ..render import Renderer

    targets = list(target) if isinstance(target, (list, tuple)) else [target]
    check_task_numbers(frames, warmup, fovea_deg, bins)  # before the notices of what is not installed
    check_sampling(ref_spp, history, "path")
    have = available_optional(notice, progress, metrics)
    groups, local_keys, local = [], [], {}
    for i, x in enumerate(targets):
        g = gaze[i] if isinstance(gaze, list) else gaze
        fx = fixate[i] if isinstance(fixate, list) else fixate
        if isinstance(x, Renderer):
            key = f"renderer-{id(x)}"
            local[key] = x
            spec = RendererSpec(scene=x.scene.path or BUILTIN, width=x.width, height=x.height, preset=x.preset,
                                vfov_deg=x.vfov_deg, ipd=x.ipd, device=x.device, bvh=x.bvh["builder"],
                                foveation=x.foveation, shading=x.shading, bounces=x.bounces)
            groups.append((spec, g, fx))
            local_keys.append(key)
        elif isinstance(x, RendererSpec):
            groups.append((x, g, fx))
            local_keys.append(None)
        else:
            raise FovrayError(f"sweep target {type(x).__name__} is not usable: allowed a Renderer or a RendererSpec")
    tasks = plan_tasks(groups, settings, frames=frames, warmup=warmup, fovea_deg=fovea_deg, bins=bins,
                       metrics=chosen_metrics(have, metrics), local_keys=local_keys if local else None,
                       ref_spp=ref_spp, history=history)
    cache = RendererCache(preloaded=scenes, local=local)
    try:
        return run_tasks(tasks, client=client, cache=cache, parts=parts, resume=resume, progress=progress,
                         have=have, retries=retries, on_done=on_done)
    finally:  # the caller's renderers get their own foveation back
        for key, r in local.items():
            if r.foveation is not cache.bases[key]:
                r.set_foveation(cache.bases[key])
