"""What the buffer's accumulation (accumulate.py) is given: its settings (AccumulationSettings),
its history buffers and the launch struct built from them (AccumArgs, one per parity)."""

from __future__ import annotations

from dataclasses import dataclass

import warp as wp

from ..errors import FovrayError
from .graph import BUFFER, Context, Resource
from .settings import number
from .structs import EyeCamera, MapParams, TemporalParams, map_params

MAX_ROWS = 1 << 20  # the buffer's rows at most: accumulate.row_of is exact below
MAX_FRAMES = 64.0  # the history length counted: 1 / (n + 1) stops mattering long before
CELL_CLIPS = ("off", "silhouettes", "depth_edges", "everywhere")  # AccumulationSettings.cell_clip


@dataclass(frozen=True)
class AccumulationSettings:
    current: float = 0.25  # this frame's weight at a texel one pixel wide (less for larger ones)
    current_floor: float = 0.04  # and never below this, however large the texel
    current_motion: float = 0.5  # in motion, the weight rises to this (< 1: the history stays)
    motion_texels: float = 1.0  # ...where the surface moved this many texels since last frame
    gamma: float = 1.25  # variance clip: history within mean +- gamma sigma of the 3 x 3 texels
    depth_tolerance: float = 0.05  # relative: a tap nearer or farther than the 3 x 3 texels' surfaces by more is gone
    normal_cos: float = 0.8  # a tap whose normal is further than this from the hit's is another surface
    moments_current: float = 0.2  # the moments' own weight floor (SVGF's alpha)
    # this frame's value at the texel centre (the bilinear mean of the jittered samples about it)
    # rather than its own jittered sample: smooth shading then reads the same whatever the jitter
    # (pan, CPU 128 px: added flicker 20-40 deg 0.43 against 0.54)
    resample: bool = True
    # the history fetched by Catmull-Rom where its 2 x 2 footprint is one surface, clamped to that
    # footprint's range, not bilinearly: a bilinear fetch repeated every frame the surface moves
    # blurs the history (Cornell box, pan, 128 px: mean error 1.62 against no TAA's 0.87)
    sharp_history: bool = True
    # 1: the weight is at least 1 / (frames + 1), a running mean while the history is young (SVGF's
    # warm-up, for path-traced noise); 0: the weights above alone (a young history then flickers
    # less: the still clip's added flicker 20-40 deg 0.11 against 0.17). None: 1 with the
    # denoiser, else 0
    warmup: float | None = None
    # where the history is also clamped to the YCoCg range of this frame's 2 x 2 texels whose first
    # corner is the texel (its own, the next outward in u, in v and in both: the cell at_centre
    # takes without jitter, fixed so that the jitter's sign does not flip it), not only to the 3 x 3
    # variance box, which spans both sides of an edge: "off"; "silhouettes", where the 3 x 3 texels
    # see a hit and a miss (the Cornell box against the sky: its colour trails a texel outward onto
    # the background); "depth_edges", where their distances span more than depth_tolerance;
    # "everywhere". Off: the history it drops at window frames against the sky is what anti-aliases
    # them, and the grey room crawls 12 % more with "silhouettes" (docs/periphery.md, "The Cornell
    # box in motion")
    cell_clip: str = "off"

    def __post_init__(self):
        for name, lo, hi in (("current", 1e-3, 1.0), ("current_floor", 1e-3, 1.0), ("current_motion", 1e-3, 0.999),
                             ("motion_texels", 1e-3, 1e4), ("gamma", 1e-3, 1e9), ("depth_tolerance", 1e-6, 10.0),
                             ("normal_cos", -1.0, 1.0), ("moments_current", 1e-3, 1.0),
                             *((("warmup", 0.0, 1.0),) if self.warmup is not None else ())):
            number(getattr(self, name), f"AccumulationSettings.{name}", lo, hi)
        for name in ("resample", "sharp_history"):
            if not isinstance(getattr(self, name), bool):
                raise FovrayError(f"AccumulationSettings.{name} {getattr(self, name)!r} is not usable: allowed True or False")
        if self.cell_clip not in CELL_CLIPS:
            raise FovrayError(f"AccumulationSettings.cell_clip {self.cell_clip!r} is not usable: allowed "
                              f"{', '.join(CELL_CLIPS)}")
        if self.current_floor > self.current:
            raise FovrayError(f"AccumulationSettings.current_floor {self.current_floor!r} is not usable: allowed "
                              f"at most current ({self.current!r})")


@wp.struct
class AccumHistory:
    """One parity's history (the accum_* buffers, HISTORY_NAMES): a frame reads one, writes the other."""

    color: wp.array(dtype=wp.vec3)
    moments: wp.array(dtype=wp.vec3)  # luminance mean, mean square, frames of history
    surface: wp.array(dtype=wp.vec4)  # the point each texel showed; w: 1 hit, 0 miss, -1 none
    normal: wp.array(dtype=wp.vec3)  # the normal it showed


@wp.struct
class AccumArgs:
    eyes: wp.array(dtype=EyeCamera)
    prev: wp.array(dtype=EyeCamera)  # last frame's (taa.TemporalState.prev)
    map: MapParams
    temporal: wp.array(dtype=TemporalParams)
    mode: int
    cols: int
    rows: int
    # the buffers flattened, read at texel(): one index a texel serves every buffer (a 2D index
    # costs each buffer its own wrap of negative indices and two multiplies)
    pitch: int  # texels a row (both eyes)
    inv_pitch: float  # 1 / pitch: the kernel's row from its index (exact after one step)
    color: wp.array(dtype=wp.vec3)  # this frame's shaded buffer (read)
    position: wp.array(dtype=wp.vec3)
    normal: wp.array(dtype=wp.vec3)
    albedo: wp.array(dtype=wp.vec3)
    material: wp.array(dtype=wp.int32)
    history: AccumHistory  # read
    next: AccumHistory  # written
    w_current: float
    w_floor: float
    w_motion: float
    inv_motion_texels: float
    gamma: float
    depth_tol: float
    normal_cos: float
    w_moments: float
    resample: int
    sharp: int  # AccumulationSettings.sharp_history
    warmup: float


HISTORY_NAMES = ("accum_color", "accum_moments", "accum_surface", "accum_normal")


def accumulation_outputs() -> tuple[Resource, ...]:
    docs = {"accum_color": (wp.vec3, "accumulated linear colour (illumination with the denoiser)"),
            "accum_moments": (wp.vec3, "luminance mean, mean square, frames of history"),
            "accum_surface": (wp.vec4, "the point each texel showed (w: 1 hit, 0 miss, -1 none)"),
            "accum_normal": (wp.vec3, "the normal each texel showed")}
    out = [Resource("color", BUFFER, wp.vec3)]
    for name in HISTORY_NAMES:
        dtype, doc = docs[name]
        out += [Resource(f"{name}_0", BUFFER, dtype, doc), Resource(f"{name}_1", BUFFER, dtype)]
    return tuple(out)


def flat(buf):
    """A (rows, 2 cols) buffer as the flat view texel() indexes."""
    if buf.ndim != 2 or not buf.is_contiguous:
        raise FovrayError(f"buffer of shape {buf.shape} is not usable: allowed contiguous (rows, 2 cols)")
    return buf.flatten()


def accum_history(buffers: dict, parity: int) -> AccumHistory:
    h = AccumHistory()
    h.color, h.moments, h.surface, h.normal = (flat(buffers[f"{n}_{parity}"]) for n in HISTORY_NAMES)
    return h


def accumulation_args(ctx: Context, settings: AccumulationSettings) -> list[AccumArgs]:
    """The launch structs of the two parities (read one history, write the other, in turn)."""
    p, b, s = ctx.plan, ctx.buffers, settings
    if p.rows >= MAX_ROWS or p.rows * 2 * p.cols >= 2 ** 31:
        raise FovrayError(f"buffer of {p.rows} x {2 * p.cols} texels is not usable: allowed fewer than {MAX_ROWS} "
                          "rows and 2^31 texels")
    out = []
    for parity in (0, 1):
        a = AccumArgs()
        a.eyes, a.prev = ctx.eyes, ctx.temporal.prev
        a.map, a.temporal = map_params(p), ctx.temporal_params
        a.mode, a.cols, a.rows = p.mode, p.cols, p.rows
        a.pitch = 2 * p.cols
        a.inv_pitch = 1.0 / a.pitch
        a.color, a.position, a.normal, a.albedo, a.material = (flat(b[n]) for n in ("color", "position", "normal",
                                                                                    "albedo", "material"))
        a.history, a.next = accum_history(b, parity), accum_history(b, 1 - parity)
        a.w_current, a.w_floor, a.w_motion = s.current, s.current_floor, s.current_motion
        a.inv_motion_texels, a.gamma = 1.0 / s.motion_texels, s.gamma
        a.depth_tol, a.normal_cos, a.w_moments = s.depth_tolerance, s.normal_cos, s.moments_current
        a.resample = int(s.resample)
        a.sharp = int(s.sharp_history)
        a.warmup = float(s.warmup) if s.warmup is not None else float(p.denoise)
        out.append(a)
    for k in (0, 1):
        b[f"accum_surface_{k}"].fill_(wp.vec4(0.0, 0.0, 0.0, -1.0))  # no texel has a history yet
    return out
