"""Measure it: speed and quality over a grid of foveation settings, each against the full-resolution frame.

    settings = sweep_settings([0.5, 0.25, 0.1], [1, 2, 4], blur=1.0, blur_off_too=True)
    result = run_sweep(renderer, settings, gaze=(0.5, 0.5))
    write_sweep(result, "out/")        # sweep.csv, sweep.json, rows.parquet, quality/time/eccentricity plots

Methods compared at equal ray budgets, and the rays each needs to reach a quality (iso.py):

    settings = sweep_settings([0.06, 0.12, 0.25], ["mar"], methods=["kfr", "shaped"])
    result = run_sweep(specs, settings, metrics=("psnr", "jod"))
    result["iso"] = iso_table(result, parse_iso_targets("jod=9.5,psnr=33"))
    write_sweep(result, "out/")        # + iso.csv, iso.json, iso_quality.png; format_iso(result["iso"]): Markdown

Several scenes, on a Dask cluster, resumable:

    specs = [RendererSpec("builtin", width=64, height=48), RendererSpec("../shared/scenes/cornell_box", ...)]
    parts = prepare_out("out/", resume=True)
    with connect(workers=2) as client:          # or connect(scheduler="tcp://host:8786")
        result = run_sweep(specs, settings, client=client, parts=parts, resume=True)
    write_sweep(result, "out/", parts=parts)

The sweep is tasks (tasks.py): a reference per (scene, gaze), rendered once at full resolution,
and a task per (scene, setting, gaze) that is handed the reference's image. Every setting is timed
as `fovray bench` times it (warm-up, then profiled and back-to-back frames) and its display image
compared, per eye, with the full-resolution frame (Foveation(enabled=False): same renderer, camera,
gaze and lights; DESIGN.md "Measuring quality"). The reference's own row is that frame against
itself, a built-in sanity check (PSNR inf, FLIP 0, JOD 10). Rows are sorted by task key; every
column but the timings (`time_columns()`) is the same on one process and on N workers.

FLIP (flip-evaluator), FovVideoVDP (pyfvvdp on torch), the plots (matplotlib), the progress bar
(tqdm), the Parquet table (pyarrow) and the cluster (dask, distributed) are optional: without
them their columns stay empty or the file is not written, with one line saying what to install.
"""

from __future__ import annotations

from .iso import DEFAULT_TARGETS, IsoTarget, format_iso, iso_table, parse_iso_targets, rays_to_reach
from .measure import Reference, combine_eyes, eye_images, mean_psnr
from .plots import plot_pngs
from .results import (OUTPUT_NAMES, TABLE_NAME, check_out_dir, finite, format_table, output_paths, partial_dir,
                      prepare_out, write_sweep)
from .options import alphas_text, iso_targets_from_args, method_axis_from_args, methods_from_args
from .run import connect, run_sweep, run_tasks
from .settings import (BUILTIN, DEFAULT_BINS, DEFAULT_FOVEA_DEG, EYES, METHODS, METRIC_KEYS, METRICS, OPTIONAL,
                       SweepSetting, available_optional, chosen_metrics, csv_columns, method_fields, parse_alphas,
                       parse_methods, parse_metrics, parse_ratios, parse_scenes, pass_columns, sweep_settings,
                       time_columns)
from .tasks import RendererCache, RendererSpec, Task, plan_tasks, remote_task, run_task

__all__ = [
    "BUILTIN", "DEFAULT_BINS", "DEFAULT_FOVEA_DEG", "DEFAULT_TARGETS", "EYES", "METHODS", "METRICS", "METRIC_KEYS",
    "OPTIONAL", "OUTPUT_NAMES", "TABLE_NAME", "IsoTarget", "Reference", "RendererCache", "RendererSpec",
    "SweepSetting", "Task", "alphas_text", "available_optional", "check_out_dir", "chosen_metrics", "combine_eyes",
    "connect", "csv_columns", "eye_images", "finite", "format_iso", "format_table", "iso_table",
    "iso_targets_from_args", "mean_psnr", "method_axis_from_args", "method_fields", "methods_from_args", "output_paths", "parse_alphas",
    "parse_iso_targets", "parse_methods", "parse_metrics", "parse_ratios", "parse_scenes", "partial_dir",
    "pass_columns", "plan_tasks", "plot_pngs", "prepare_out", "rays_to_reach", "remote_task", "run_sweep",
    "run_task", "run_tasks", "sweep_settings", "time_columns", "write_sweep",
]
