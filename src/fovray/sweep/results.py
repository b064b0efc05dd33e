"""The sweep's output folder, written as a set: sweep.csv, sweep.json, rows.parquet, plots, parts/.

Everything is written into `<out>.partial/` beside the output folder (the running sweep's parts
too: that folder is what `--resume` picks up), then swapped with the output folder in one rename
(renameat2 RENAME_EXCHANGE where the system has it). An interrupt leaves either the old results
or the new ones, never a mix.
"""

from __future__ import annotations

import csv
import ctypes
import errno
import io
import json
import math
import os
import re
import shutil
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from ..outputs import TEMP_STEM, write_atomic
from . import parts as P
from .settings import csv_columns

OUTPUT_NAMES = ("sweep.csv", "sweep.json", "quality_vs_ratio.png", "time_vs_ratio.png", "error_vs_eccentricity.png")
PLOT_NAMES = OUTPUT_NAMES[2:]
ISO_NAMES = ("iso.csv", "iso.json", "iso_quality.png")  # with an iso table (result["iso"])
TABLE_NAME = "rows.parquet"
PARTS_NAME = "parts"


def output_paths(out_dir, plots: bool = True, iso: bool = False) -> list[Path]:
    """The files of a one-group sweep (several groups put their plots in a folder per group), and
    with `iso` those of the iso-quality table."""
    d = Path(out_dir)
    return [d / n for n in OUTPUT_NAMES + (ISO_NAMES if iso else ()) if plots or not n.endswith(".png")]


def partial_dir(out_dir) -> Path:
    d = Path(os.path.abspath(out_dir))
    return d.with_name(d.name + ".partial")


def check_out_dir(out_dir, protect=()) -> Path:
    """The output folder, checked: a folder (or none yet) that is empty or holds a sweep's results,
    containing no input file. Its parent is created. Returns its absolute path."""
    d = Path(os.path.abspath(out_dir))
    if d.exists() and not d.is_dir():
        raise FovrayError(f"--out {str(out_dir)!r} is a file: give a folder for sweep.csv, sweep.json and the plots")
    if d.name.endswith(".partial"):  # another sweep's working folder, which that sweep replaces or deletes
        raise FovrayError(f"--out {str(out_dir)!r} ends in .partial, the name of a running sweep's working folder: "
                          "allowed any other name")
    cwd = Path.cwd()
    if d == cwd or d in cwd.parents:
        raise FovrayError(f"--out {str(out_dir)!r} contains the working folder: allowed a folder of its own, e.g. sweep/")
    for p in protect:
        if p and (Path(os.path.abspath(p)) == d or d in Path(os.path.abspath(p)).parents):
            raise FovrayError(f"--out {str(out_dir)!r} holds the input file {str(p)!r}: choose another --out")
    if d.is_dir() and any(d.iterdir()) and not any((d / n).exists() for n in ("sweep.json", "sweep.csv", PARTS_NAME)):
        raise FovrayError(f"--out {str(out_dir)!r} holds files that are not a sweep's: allowed a new or empty folder, "
                          "or one a sweep wrote (it is replaced whole)")
    try:
        d.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FovrayError(f"--out {str(out_dir)!r} cannot be created: {exc.strerror or exc}") from None
    return d


def prepare_out(out_dir, protect=(), resume: bool = False) -> Path | None:
    """Check the output folder and make the parts folder of this run (`<out>.partial/parts`); with
    `resume`, the parts an interrupted run left there, or those of the finished sweep in the output
    folder, are kept. Returns the parts folder (None without pyarrow: no parts, no resume)."""
    d = check_out_dir(out_dir, protect)
    if resume:
        P.require_pyarrow("--resume")
    elif not P.have_pyarrow():
        return None
    w = partial_dir(d)
    parts = w / PARTS_NAME
    if w.exists() and not w.is_dir():
        raise FovrayError(f"{str(w)!r} is a file: it is where a sweep writes as it runs; remove it")
    for link in (w, parts, d / PARTS_NAME):  # a link would have the sweep prune and write another folder
        if link.is_symlink():
            raise FovrayError(f"{str(link)!r} is a symbolic link: allowed a folder of the sweep's own")
    if not resume and parts.is_dir() and any(parts.iterdir()):
        raise FovrayError(f"{str(w)!r} holds an interrupted sweep: pass --resume to finish it, or remove that folder")
    try:
        parts.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FovrayError(f"{str(w)!r} cannot be created: {exc.strerror or exc}") from None
    old = d / PARTS_NAME
    if resume and old.is_dir():
        for p in old.iterdir():
            if p.is_file() and not (parts / p.name).exists():
                try:
                    os.link(p, parts / p.name)
                except OSError:
                    shutil.copy2(p, parts / p.name)
    return parts


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name)[:60] or "scene"


def group_folder(header: dict) -> str:
    return f"{header['group']}-{_safe(str(header['scene']['name']))}"


def write_sweep(result: dict, out_dir, protect=(), parts: Path | None = None) -> list[Path]:
    """Write the sweep's files into `<out>.partial/` and swap that folder in as `out_dir`. `parts`:
    the parts folder this run wrote (from prepare_out); without it, any parts there are dropped.
    Returns the paths written (as they are after the swap)."""
    d = check_out_dir(out_dir, protect)
    w = partial_dir(d)
    w.mkdir(exist_ok=True)
    for p in w.iterdir():  # what an interrupted write left; the parts of this run stay
        if p.name != PARTS_NAME or parts is None:
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
    rows = result["settings"]
    names = []

    def put(name: str, data: bytes) -> None:
        (w / name).parent.mkdir(exist_ok=True)
        write_atomic(w / name, data)
        names.append(name)

    cols = csv_columns()
    buf = io.StringIO()
    wr = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    wr.writeheader()
    for r in rows:
        wr.writerow({k: ("" if r.get(k) is None else r[k]) for k in cols})
    put("sweep.csv", buf.getvalue().encode())
    doc = {"header": result["header"], "groups": result.get("groups", [result["header"]]), "settings": rows}
    put("sweep.json", json.dumps(finite(doc), indent=1, allow_nan=False).encode())
    if P.have_pyarrow():
        put(TABLE_NAME, P.table_bytes(rows))
    iso = result.get("iso")
    if iso is not None:
        from .iso import iso_csv

        put("iso.csv", iso_csv(iso))
        put("iso.json", json.dumps(finite(iso), indent=1, allow_nan=False).encode())
    if result.get("plots_available", True):
        from .plots import plot_pngs

        groups = result.get("groups", [result["header"]])
        for h in groups:
            sub = {"header": h, "settings": [r for r in rows if r.get("group", h.get("group")) == h.get("group")]}
            folder = "" if len(groups) == 1 else group_folder(h) + "/"
            for name, png in plot_pngs(sub):
                put(folder + name, png)
        if iso is not None:
            from .plots import iso_png

            put("iso_quality.png", iso_png(iso, result["header"]))
    if parts is not None and Path(parts).is_dir():
        if Path(os.path.abspath(parts)) != w / PARTS_NAME:
            raise FovrayError(f"parts folder {str(parts)!r} is not {str(w / PARTS_NAME)!r}: use prepare_out's")
        P.prune_parts(w / PARTS_NAME, [r["task"] for r in rows])
        names.append(PARTS_NAME)
    _swap_in(w, d)
    return [d / n for n in names]


def _swap_in(new: Path, dest: Path) -> None:
    """`new` becomes `dest` in one step; the old `dest` is removed after."""
    trash = dest.with_name(f".{dest.name[:TEMP_STEM]}.old-{os.getpid()}")
    if dest.exists():
        if _exchange(new, dest):
            os.rename(new, trash)  # `new` now holds the old results
        else:  # no atomic exchange here: two renames, dest briefly absent (never mixed)
            os.rename(dest, trash)
            os.rename(new, dest)
        shutil.rmtree(trash, ignore_errors=True)
    else:
        os.rename(new, dest)


def _exchange(a: Path, b: Path) -> bool:
    """Linux renameat2(RENAME_EXCHANGE): swap two paths atomically. False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def finite(o):
    """Strict JSON: inf / NaN -> null (the header says so); numpy scalars -> Python numbers."""
    if isinstance(o, dict):
        return {k: finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [finite(v) for v in o]
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def format_table(result: dict) -> str:
    """One block per (scene, gaze): its header line, then a line per setting."""
    lines = []
    wide = max([16] + [len(r["label"]) for r in result["settings"]])

    def f(v, spec):
        return f"{'-':>{spec.split('.')[0]}}" if v is None else format(v, spec)

    for h in result.get("groups", [result["header"]]):
        lines += [
            f"scene {h['scene']['name']} | display 2x{h['display']['per_eye'][0]}x{h['display']['per_eye'][1]} "
            f"| fov {h['fov_deg']['horizontal']:.1f}x{h['fov_deg']['vertical']:.1f} deg | device {h['device']} "
            f"| fovea {h['fovea_deg']:g} deg" + _shading_text(h),
            f"{'setting':<{wide}} {'buffer':>11} {'rays':>5} {'alpha':>5} {'ms':>9} {'speedup':>8} {'ideal':>6} "
            f"{'PSNRfov':>8} {'PSNR':>7} {'SSIMfov':>7} {'SSIM':>6} {'FLIP':>6} {'JOD':>5}",
        ]
        for r in result["settings"]:
            if r.get("group", h.get("group")) != h.get("group"):
                continue
            alpha = "-" if r["alpha"] is None else f"{r['alpha']:.2f}"
            lines.append(
                f"{r['label']:<{wide}} {r['buffer_w']:>5}x{r['buffer_h']:<5} {f(r.get('rays_per_pixel'), '5.3f')} {alpha:>5} {r['ms']:9.3f} "
                f"{f(r['speedup'], '7.2f')}x {r['ideal_speedup']:6.2f} {f(r['psnr_fovea'], '8.2f')} "
                f"{f(r['psnr'], '7.2f')} {f(r['ssim_fovea'], '7.4f')} {f(r['ssim'], '6.4f')} "
                f"{f(r['flip'], '6.4f')} {f(r['jod'], '5.2f')}"
            )
    return "\n".join(lines)


def _shading_text(h: dict) -> str:
    """Path mode: what the frames are scored against (an older sweep.json has no shading)."""
    if h.get("shading") != "path":
        return ""
    ref = h.get("reference") or {}
    spp = ref.get("spp", 1)
    against = "itself (1 spp)" if spp == 1 else f"{spp} spp"
    history = f" | history {h['history']}" if h.get("history") else ""
    return f"\n  path, {h.get('bounces')} bounces | frames 1 spp | reference: full resolution, {against}{history}"
