"""Warp start-up and device choice: explicit calls made by the entry points, never at import."""

from __future__ import annotations

import ctypes
import os
import re
import sys

import warp as wp

from ..errors import FovrayError

# Warp modules holding fovray's kernels: forward rendering only (no adjoints halves compile time
# on the CPU); fast math on CUDA, since the map's log/pow/atan2 and the sRGB curve run per texel.
KERNEL_MODULES = ("fovray.render.trace", "fovray.render.shade", "fovray.render.inset", "fovray.render.blur",
                  "fovray.render.inverse", "fovray.render.aovs", "fovray.render.taa", "fovray.render.accumulate",
                  "fovray.render.denoise", "fovray.display.transform")
MODULE_OPTIONS = {"enable_backward": False, "fast_math": True, "default_grid_stride": False}


def capped_kernel(fn, name: str, max_registers: int | None, suffix: str = ""):
    """`fn` as a kernel in a module of its own, so that each CUDA register cap (None: the
    compiler's choice) compiles and caches apart; the cap is in its name (NAME_rCAP + suffix)."""
    return wp.kernel(fn, name=name + (f"_r{max_registers}" if max_registers else "") + suffix, module="unique",
                     module_options=MODULE_OPTIONS, cuda_max_registers=max_registers)

_configured = False


def cuda_driver_present() -> bool:
    """Whether the NVIDIA driver library loads, probed by the names Warp's native library tries
    (warp/native/cuda_util.cpp, init_cuda_driver: libcuda.so then libcuda.so.1; nvcuda.dll)."""
    if sys.platform == "darwin":
        return False  # Warp's macOS build has no CUDA, and says nothing about it
    for name in ("nvcuda.dll",) if os.name == "nt" else ("libcuda.so", "libcuda.so.1"):
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False


def init_warp(silence_native: bool = False) -> None:
    """Initialise Warp once, quietly, and set fovray's kernel-module options. fovray prints its own
    one-line device notice, so Warp's banner is off.

    Warp's native library prints "Warp CUDA warning: Could not find or load the NVIDIA CUDA driver"
    from C (fprintf to stderr, in wp_init; no config setting turns it off). Where no driver loads,
    that is all it can say and fovray's notice says it, so its stderr is hidden for the call. Where
    a driver loads, what it prints is news (a driver too old) and stays, unless `silence_native`
    (the CLI, whose errors are one line) hides it too."""
    global _configured
    if _configured:
        return
    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING
    for name in KERNEL_MODULES:
        wp.set_module_options(MODULE_OPTIONS, module=name)
    if silence_native or not cuda_driver_present():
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


def cpu_model() -> str:
    """The CPU's model as the kernel reports it (/proc/cpuinfo), else platform's guess."""
    import platform

    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.lower().startswith(("model name", "hardware", "cpu model")):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def device_info(device: str) -> dict:
    """What a benchmark's header names: the device as its driver reports it ("NVIDIA H100 80GB
    HBM3"; on the CPU its model), Warp's version, and on CUDA the driver's and toolkit's versions
    and the card's memory."""
    init_warp()
    info = {"device_name": cpu_model() if device == "cpu" else wp.get_device(device).name,
            "warp_version": wp.__version__}
    if device.startswith("cuda"):
        d = wp.get_device(device)

        def version(v):
            return None if v is None else ".".join(str(x) for x in v)

        info.update(cuda_driver_version=version(wp.get_cuda_driver_version()),
                    cuda_toolkit_version=version(wp.get_cuda_toolkit_version()),
                    device_memory_gib=round(d.total_memory / 2**30, 1), sm_count=d.sm_count, arch=d.arch)
    return info
