"""Warp start-up and device choice: explicit calls made by the entry points, never at import."""

from __future__ import annotations

import os
import re
import sys

import warp as wp

from ..errors import FovrayError

# Warp modules holding fovray's kernels: forward rendering only (no adjoints halves compile time
# on the CPU); fast math on CUDA, since the map's log/pow/atan2 and the sRGB curve run per texel.
KERNEL_MODULES = ("fovray.render.trace", "fovray.render.shade", "fovray.render.inset", "fovray.render.blur",
                  "fovray.render.inverse", "fovray.render.aovs", "fovray.render.taa")
MODULE_OPTIONS = {"enable_backward": False, "fast_math": True, "default_grid_stride": False}

_configured = False


def init_warp(silence_native: bool = False) -> None:
    """Initialise Warp once, quietly, and set fovray's kernel-module options. fovray prints its own
    one-line device notice, so Warp's banner is off. `silence_native` also hides the warning that
    Warp's native library prints on a machine without a CUDA driver (the CLI asks for it; a
    library user keeps their stderr as it is)."""
    global _configured
    if _configured:
        return
    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING
    for name in KERNEL_MODULES:
        wp.set_module_options(MODULE_OPTIONS, module=name)
    if silence_native:
        sys.stderr.flush()
        saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(null, 2)
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(null)
            os.close(saved)
    else:
        wp.init()
    _configured = True


def cuda_device_count() -> int:
    init_warp()
    return wp.get_cuda_device_count()


def select_device(name: str = "auto", notice=sys.stderr) -> str:
    """'auto' | 'cpu' | 'cuda' | 'cuda:N'. 'auto' falls back to the CPU with a notice; an explicit
    CUDA device that is not there is an error."""
    if not isinstance(name, str) or not re.fullmatch(r"auto|cpu|cuda(:\d+)?", name):
        raise FovrayError(f"device {name!r} is unknown: allowed auto, cpu, cuda, cuda:N")
    init_warp()
    if name == "cpu":
        return "cpu"
    count = wp.get_cuda_device_count()
    if count == 0:
        if name != "auto":
            raise FovrayError(f"device {name!r} is not usable: no CUDA GPU found; allowed cpu or auto")
        if notice is not None:
            print("fovray: no CUDA GPU found; rendering on the CPU (slow: keep resolutions small)", file=notice)
        return "cpu"
    if name in ("auto", "cuda"):
        return "cuda:0"
    index = int(name.split(":")[1])
    if index >= count:
        raise FovrayError(f"device {name!r} does not exist: allowed cuda:0..cuda:{count - 1}, cpu or auto")
    return name
