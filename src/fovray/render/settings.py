"""The Renderer's settings that are not foveation: how kernels launch, and the checks of its
arguments (each bad one is one FovrayError naming it)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import FovrayError


@dataclass(frozen=True)
class LaunchSettings:
    """How the trace and shade kernels are launched (README, "Kernel launch settings")."""

    tile: tuple[int, int] = (16, 8)  # a block's tile of texels (BENCHMARKS.md, run 4); (0, 0) row order
    block_dim: int = 128  # threads per CUDA block
    max_registers: int | None = 80  # CUDA register cap
    fused: bool = True  # shading in the trace launch (4 to 7 % faster on the GPU: BENCHMARKS.md, run 3)
    pair_eyes: bool = False  # the two eyes' rays for a texel in neighbouring threads
    persistent: bool = False  # the trace launch as resident threads drawing texels from a counter
    # The path tracer's cap, apart from the trace's: uncapped it takes 242 registers (8 warps an
    # SM); on the H100 the path pass at Quest 3 / 0.25 took 9.53 ms uncapped, 6.16 at 128, 5.80 at
    # 96 and 5.70 at 80 (BENCHMARKS.md, "The path tracer": run 15)
    path_max_registers: int | None = 80
    # path mode: the primary trace and the path tracer in one launch (TraceAndPathPass), under the
    # path tracer's cap; off: 7-13 % slower on the H200 (docs/path_tracing.md, "One launch")
    path_fused: bool = False
    # path mode: the path tracer as a wavefront (path_wavefront.WavefrontPathPass: a launch a
    # step over queues of live paths) instead of one thread a path; the same frame, off: its path
    # pass is 2x slower on the H200 (docs/path_wavefront.md)
    path_wavefront: bool = False
    # The buffer's accumulation (accumulate.accumulate_kernel): its register cap (64: 32 warps an
    # SM, with no spill at sm_90 since its second diet; None: the compiler's 84, 20 warps) and
    # threads a block (128; at 64 registers either 128 or 256 gives 32 warps an SM, at 72 28
    # against 24). Both for the GPU A/B (gpu_batch.py accum-caps; docs/periphery.md, "The
    # accumulation's diet" and "second diet")
    accumulate_max_registers: int | None = 64
    accumulate_block_dim: int = 128

    def validate(self) -> None:
        t = self.tile
        if not (isinstance(t, (tuple, list)) and len(t) == 2
                and all(isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 64 for v in t)
                and (t[0] == 0) == (t[1] == 0)):
            raise FovrayError(f"tile {t!r} is not usable: allowed (w, h) with 1..64 each, or (0, 0) for row order")
        for name in ("block_dim", "accumulate_block_dim"):
            b = getattr(self, name)
            if b not in (32, 64, 128, 256, 512, 1024) or isinstance(b, bool):
                raise FovrayError(f"{name} {b!r} is not usable: allowed 32, 64, 128, 256, 512 or 1024")
        for name in ("max_registers", "path_max_registers", "accumulate_max_registers"):
            m = getattr(self, name)
            if m is not None and not (isinstance(m, int) and not isinstance(m, bool) and 32 <= m <= 255):
                raise FovrayError(f"{name} {m!r} is not usable: allowed 32..255 per thread, or None")
        for name in ("fused", "pair_eyes", "persistent", "path_fused", "path_wavefront"):
            if not isinstance(getattr(self, name), bool):
                raise FovrayError(f"{name} {getattr(self, name)!r} is not usable: allowed True or False")
        if self.path_fused and self.path_wavefront:  # the wavefront starts from the trace pass's G-buffer
            raise FovrayError("path_wavefront with path_fused is not usable: allowed one of them (or neither)")


def resident_threads(launch: LaunchSettings, sm_count: int) -> int:
    """Threads the GPU keeps in flight for the trace launch: the register file (65536 per SM) over
    the registers a thread may use (the cap, else a guess of 128), in whole blocks, at most 64
    warps an SM. A persistent launch of this size fills every SM once."""
    regs = launch.max_registers or 128
    warps = min(64, 65536 // (regs * 32))
    blocks = max(1, warps // max(1, launch.block_dim // 32))
    return max(1, sm_count) * blocks * launch.block_dim


def size(v, label: str):
    if v is not None and (not isinstance(v, (int, np.integer)) or isinstance(v, bool)):
        raise FovrayError(f"{label} {v!r} is not usable: allowed integers 8..16384 per eye")
    return v


def headset_of(preset):
    """A preset's name, a user's headset file, or a Headset -> the Headset (None: a symmetric display)."""
    if preset is None:
        return None
    from ..display.headset import Headset
    from ..display.headset_file import load_headset

    if isinstance(preset, Headset):
        return preset
    if not isinstance(preset, str):
        raise FovrayError(f"preset {preset!r:.60} is not usable: allowed a headset name, a headset .json file or a Headset")
    return load_headset(preset)


def display_of(headset, cam, width, height, vfov_deg) -> tuple[int, int, float | None]:
    """(width, height, vfov_deg) per eye: a headset's own target and field of view (one size option
    scales the target at its aspect), else the options with the scene camera's aspect (640 wide
    by default)."""
    if headset is not None:
        if vfov_deg is not None:
            raise FovrayError(f"vfov_deg {vfov_deg!r} with a headset is not usable: allowed None "
                              "(the headset fixes each eye's field of view)")
        w0, h0 = headset.left.width, headset.left.height
        aspect = w0 / h0
        if width is None and height is None:
            width, height = w0, h0
        vfov_deg = math.degrees(headset.left.angles.angle_up - headset.left.angles.angle_down)
    else:
        aspect = cam.aspect if cam and cam.aspect else 4.0 / 3.0
        if width is None and height is None:
            width = 640
    width = width if width is not None else max(8, round(height * aspect))
    height = height if height is not None else max(8, round(width / aspect))
    return int(width), int(height), vfov_deg


MAX_SPP = 1024  # samples per pixel: a ground truth, not a frame for the headset


def sampling(taa, spp) -> tuple[bool, int]:
    if not isinstance(taa, bool):
        raise FovrayError(f"taa {taa!r} is not usable: allowed True or False")
    if not (isinstance(spp, (int, np.integer)) and not isinstance(spp, bool) and 1 <= spp <= MAX_SPP):
        raise FovrayError(f"spp {spp!r} is not usable: allowed an integer 1..{MAX_SPP} samples per pixel")
    if taa and spp > 1:
        raise FovrayError("taa with spp > 1 is not usable: allowed one of them (spp renders a still ground truth)")
    return taa, int(spp)


SHADINGS = ("direct", "path")
MAX_BOUNCES = 64


def path_settings_of(shading, bounces) -> tuple[str, int]:
    """The shading ("direct": one Lambert term and shadow ray per light; "path": the path tracer)
    and the path's indirect bounces after the primary hit (0: direct light only)."""
    if not (isinstance(shading, str) and shading in SHADINGS):
        raise FovrayError(f"shading {shading!r} is not usable: allowed {', '.join(SHADINGS)}")
    if not (isinstance(bounces, (int, np.integer)) and not isinstance(bounces, bool) and 0 <= bounces <= MAX_BOUNCES):
        raise FovrayError(f"bounces {bounces!r} is not usable: allowed an integer 0..{MAX_BOUNCES}")
    return shading, int(bounces)


MAX_EDGE_SAMPLES = 16


def edge_samples_of(k) -> int | tuple[int, int]:
    """Renderer(edge_samples=...): samples per periphery edge texel, its own included (render/
    edge_samples.py): K for every edge texel (0 or 1: off), or a range (KMIN, KMAX) that the texel's
    size in display pixels picks from (edge_read_np.edge_count_np). A range of one is that K."""
    whole = (lambda x: isinstance(x, (int, np.integer)) and not isinstance(x, bool))
    if isinstance(k, (tuple, list)) and len(k) == 2 and all(map(whole, k)) and 2 <= k[0] <= k[1] <= MAX_EDGE_SAMPLES:
        return int(k[0]) if k[0] == k[1] else (int(k[0]), int(k[1]))
    if not (whole(k) and 0 <= k <= MAX_EDGE_SAMPLES):
        raise FovrayError(f"edge_samples {k!r} is not usable: allowed 0 or 1 (off), 2..{MAX_EDGE_SAMPLES}, or a "
                          f"range (KMIN, KMAX) with 2 <= KMIN <= KMAX <= {MAX_EDGE_SAMPLES}")
    return int(k) if k >= 2 else 0


def edge_range(k) -> tuple[int, int]:
    """The plan's (edge_samples, edge_samples_max) of edge_samples_of's value: (K, 0) for a fixed
    K (0: off), (KMIN, KMAX) for a range."""
    return (k, 0) if isinstance(k, int) else k


EDGE_READS = ("mean", "samples")


def edge_read_of(v) -> str:
    """Renderer(edge_read=...): how the inverse pass reads an edge texel's K samples (render/
    edge_read.py): "mean" (the buffer's colour) or "samples" (each at its own position)."""
    if v not in EDGE_READS:
        raise FovrayError(f"edge_read {v!r} is not usable: allowed {', '.join(EDGE_READS)}")
    return v


def number(v, label: str, lo: float, hi: float) -> float:
    # the range first: math.isfinite of an int too large for a float raises
    if not (isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
            and lo <= v <= hi and math.isfinite(v)):
        raise FovrayError(f"{label} {v!r} is not usable: allowed a number {lo:g}..{hi:g}")
    return float(v)


def hidden_mask(headset, width: int, height: int) -> np.ndarray | None:
    """(H, 2W) uint8, 1 where the headset's hidden-area mesh covers the pixel centre; None if none."""
    if headset is None or not any(len(v.hidden_area) for v in headset.eyes):
        return None
    from ..display.hidden_area import hidden_area_mask

    masks = [hidden_area_mask(v.with_size(width, height)) for v in headset.eyes]
    for v, m in zip(headset.eyes, masks):
        if m.all():  # nothing left to trace or to show
            raise FovrayError(f"headset {headset.name!r}: a {v.name} hidden area covering the whole "
                              f"{width}x{height} target is not usable: allowed one that leaves pixels to see")
    return np.ascontiguousarray(np.concatenate(masks, axis=1).astype(np.uint8))


def flag(v, label: str) -> bool:
    if not isinstance(v, bool):
        raise FovrayError(f"{label} {v!r} is not usable: allowed True or False")
    return v


def instance(v, cls, label: str, allowed: str, optional: bool = True):
    """v if it is a `cls` (or None, when optional), else the one-line error naming it."""
    if (v is None and optional) or isinstance(v, cls):
        return v
    raise FovrayError(f"{label} {v!r:.60} is not usable: allowed {allowed}")


def settings_of(v, cls, label: str, where: str):
    """v if it is a `cls`, cls() for None, else the one-line error naming it (`where`: its module)."""
    article = "an" if cls.__name__[0] in "AEIOU" else "a"
    return instance(v, cls, label, f"{article} {cls.__name__} ({where})") or cls()


def shading_of(ambient, background) -> tuple[float, tuple[float, float, float]]:
    """(ambient, background), checked: the scene's light where no light reaches, and a miss's colour."""
    ambient = number(ambient, "ambient", 0.0, 1e6)
    if not (isinstance(background, (tuple, list)) and len(background) == 3):
        raise FovrayError(f"background {background!r} is not usable: allowed three finite numbers >= 0")
    return ambient, tuple(number(c, "background", 0.0, 1e6) for c in background)


def launch_of(tile, block_dim, max_registers, fused, pair_eyes, persistent,
              path_max_registers=LaunchSettings.path_max_registers,
              path_fused=LaunchSettings.path_fused,
              path_wavefront=LaunchSettings.path_wavefront,
              accumulate_max_registers=LaunchSettings.accumulate_max_registers,
              accumulate_block_dim=LaunchSettings.accumulate_block_dim) -> LaunchSettings:
    launch = LaunchSettings(tuple(tile) if isinstance(tile, list) else tile, block_dim, max_registers, fused,
                            pair_eyes, persistent, path_max_registers, path_fused, path_wavefront,
                            accumulate_max_registers, accumulate_block_dim)
    launch.validate()
    return launch


def classes_of(passes, base: type) -> tuple:
    if not (isinstance(passes, (tuple, list)) and all(isinstance(p, type) and issubclass(p, base) for p in passes)):
        raise FovrayError(f"passes {passes!r:.80} is not usable: allowed a tuple of Pass classes (render.FRAME_PASSES)")
    return tuple(passes)


def notice_of(notice):
    if notice is not None and not callable(getattr(notice, "write", None)):
        raise FovrayError(f"notice {notice!r:.60} is not usable: allowed a text stream (sys.stderr) or None")
    return notice
