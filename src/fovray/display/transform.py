"""The display transform: HDR linear colour -> exposure -> tone mapper -> sRGB, the last step of a
frame (docs/display_transform.md).

    scaled  = max(c, 0) * 2**EV                    (times key / L_avg with automatic exposure)
    mapped  = TONEMAP(scaled)                      (clip, pbr-neutral, aces or agx; linear, 0..1)
    encoded = sRGB(mapped), RGBA8                  (IEC 61966-2-1, alpha 255)

The colour AOV and the EXR stay linear and before exposure: the transform is display only.

Tone mappers, each a numpy function with a `wp_` twin (agreement: tests/display/):
  clip         min(c, 1): the renderer's look before the transform (identity below 1).
  pbr-neutral  Khronos PBR Neutral (KHR reference, github.com/KhronosGroup/ToneMapping,
               PBR_Neutral.glsl): a small toe offset, hue-preserving compression of the peak channel
               above 0.8 - 0.04, desaturation 0.15. Below the knee it is the identity minus the toe
               offset (mid grey 0.18 -> 0.14, 1 -> 0.87), so base colours render nearly as themselves;
               highlights approach 1 without clipping (a grey reaches code 255 only from about 13.5).
  aces         Stephen Hill's fit of the ACES RRT + sRGB ODT (BakingLab ACES.hlsl, "ACESFitted"):
               an input matrix (sRGB -> AP1 with the RRT's saturation), a rational fit
               of RRT + ODT, the output matrix back to sRGB, saturate. Filmic
               contrast; it darkens mid grey (0.18 -> 0.11, 1 -> 0.62) and shifts hue on saturated
               highlights.
  agx          Benjamin Wrensch's minimal AgX (the 6th-order fit of AgX's default contrast, log2
               encoding over -12.47 .. +4.03 EV, inset/outset matrices, 2.2 display EOTF back to
               linear): a log-domain sigmoid that lifts darks a little (0.18 -> 0.21), rolls whites
               off early (1 -> 0.59) and desaturates highlights towards white. The default: of the
               three that do not blow out the Cornell box, it moves the shared scenes' direct look
               least (docs/display_transform.md); PBR Neutral's toe removes the 4 % Fresnel floor
               of a PBR BSDF, which Lambertian direct shading lacks, so there it crushes the darks.

Automatic exposure: L_avg = exp(mean(log(max(L, FLOOR)))) over the pixels with luminance L > 0
(Rec. 709 weights; exactly-zero pixels are the hidden area or outside the rendered field, not
scene), and scale = key / L_avg (key 0.18: mid grey), clamped to 2**+-AUTO_EV_LIMIT. On the device
it is two launches (`AutoExposure.measure`): a strided reduction into `PARTIALS` partial sums (over
one or more colour buffers), then one thread summing them in a fixed order (deterministic: no
float atomics) and writing the scale into a device scalar that `encode_display` reads. No host
round trip. Which frame: the one whose linear colour it is given. Measured between the shade pass
and the passes that encode (inverse, TAA, supersample), over the traced buffers (log-polar and
inset colour), a frame is exposed for its own light. Those buffers' texels crowd towards the gaze,
so the metering is centre-weighted, as a camera's is; with foveation off they are the display.
Before any measurement the scalar is 1 (EV 0).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..errors import FovrayError

TONEMAPPERS = ("clip", "pbr-neutral", "aces", "agx")
TONEMAP_CLIP, TONEMAP_PBR_NEUTRAL, TONEMAP_ACES, TONEMAP_AGX = (wp.constant(i) for i in range(4))  # TONEMAPPERS
DEFAULT_TONEMAP = "agx"  # docs/display_transform.md: clipped pixels and look per scene and mapper
DEFAULT_KEY = 0.18  # automatic exposure maps the log-average luminance to mid grey
EV_LIMIT = 20.0  # --exposure EV range
AUTO_EV_LIMIT = 16.0  # automatic exposure's scale stays within 2**+-16
FLOOR = 1e-4  # luminance floor inside the log: a near-black pixel must not drive the mean to -inf
PARTIALS = 1024  # partial sums of the device reduction
LUMA = (0.2126, 0.7152, 0.0722)  # Rec. 709 / sRGB primaries' luminance

# PBR Neutral's constants, as the reference names them
PBR_START_COMPRESSION = 0.8 - 0.04
PBR_DESATURATION = 0.15

# Hill's ACES fit: row-major, out = M @ c
ACES_INPUT = np.array([[0.59719, 0.35458, 0.04823],
                       [0.07600, 0.90834, 0.01566],
                       [0.02840, 0.13383, 0.83777]])
ACES_OUTPUT = np.array([[1.60475, -0.53108, -0.07367],
                        [-0.10208, 1.10813, -0.00605],
                        [-0.00327, -0.07276, 1.07602]])

# Minimal AgX: row-major, out = M @ c (the GLSL original's column-major mat3s, transposed)
AGX_INSET = np.array([[0.842479062253094, 0.0784335999999992, 0.0792237451477643],
                      [0.0423282422610123, 0.878468636469772, 0.0791661274605434],
                      [0.0423756549057051, 0.0784336, 0.879142973793104]])
AGX_OUTSET = np.array([[1.19687900512017, -0.0980208811401368, -0.0990297440797205],
                       [-0.0528968517574562, 1.15190312990417, -0.0989611768448433],
                       [-0.0529716355144438, -0.0980434501171241, 1.15107367264116]])
AGX_MIN_EV, AGX_MAX_EV = -12.47393, 4.026069
AGX_POLY = (15.5, -40.14, 31.96, -6.868, 0.4298, 0.1191, -0.00232)  # x^6 .. x^0


# ------------------------------------------------------------------------------- numpy twins

def _rgb(c) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    if c.shape[-1:] != (3,):
        raise FovrayError(f"colour of shape {c.shape} is not usable: allowed (..., 3) linear RGB")
    return c


def luminance(c) -> np.ndarray:
    return _rgb(c) @ np.array(LUMA)


def tonemap_clip(c) -> np.ndarray:
    return np.clip(_rgb(c), 0.0, 1.0)


def tonemap_pbr_neutral(c) -> np.ndarray:
    c = np.maximum(_rgb(c), 0.0)
    x = c.min(axis=-1, keepdims=True)
    offset = np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    c = c - offset
    peak = c.max(axis=-1, keepdims=True)
    d = 1.0 - PBR_START_COMPRESSION
    safe = np.maximum(peak, PBR_START_COMPRESSION)  # the compressed branch's peak (>= the knee)
    new_peak = 1.0 - d * d / (safe + d - PBR_START_COMPRESSION)
    g = 1.0 - 1.0 / (PBR_DESATURATION * (safe - new_peak) + 1.0)
    compressed = c * (new_peak / safe) * (1.0 - g) + new_peak * g
    return np.where(peak < PBR_START_COMPRESSION, c, compressed)


def _aces_fit(v):
    return (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081)


def tonemap_aces(c) -> np.ndarray:
    c = np.maximum(_rgb(c), 0.0)
    return np.clip(_aces_fit(c @ ACES_INPUT.T) @ ACES_OUTPUT.T, 0.0, 1.0)


def tonemap_agx(c) -> np.ndarray:
    c = np.maximum(_rgb(c), 0.0) @ AGX_INSET.T
    x = (np.clip(np.log2(np.maximum(c, 1e-10)), AGX_MIN_EV, AGX_MAX_EV) - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV)
    y = np.polyval(AGX_POLY, x) @ AGX_OUTSET.T
    return np.clip(np.maximum(y, 0.0) ** 2.2, 0.0, 1.0)


TONEMAP_FUNCTIONS = {"clip": tonemap_clip, "pbr-neutral": tonemap_pbr_neutral, "aces": tonemap_aces,
                     "agx": tonemap_agx}


def tonemap(c, name: str) -> np.ndarray:
    return TONEMAP_FUNCTIONS[check_tonemap(name)](c)


def log_average_luminance(c, floor: float = FLOOR) -> float:
    """exp(mean(log(max(L, floor)))) over the pixels with L > 0; 0.0 where there are none."""
    lum = luminance(c).ravel()
    lum = lum[lum > 0.0]
    return float(np.exp(np.mean(np.log(np.maximum(lum, floor))))) if lum.size else 0.0


def auto_exposure_scale(c, key: float = DEFAULT_KEY) -> float:
    """key / L_avg, within 2**+-AUTO_EV_LIMIT; 1.0 for a frame with no lit pixel."""
    lavg = log_average_luminance(c)
    if lavg <= 0.0:
        return 1.0
    return float(np.clip(key / lavg, 2.0 ** -AUTO_EV_LIMIT, 2.0 ** AUTO_EV_LIMIT))


def srgb_encode8(x) -> np.ndarray:
    """Linear 0..1 -> sRGB 8-bit, as the kernels round it (x * 255 + 0.5, truncated)."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    e = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(np.maximum(x, 0.0031308), 1 / 2.4) - 0.055)
    return np.floor(e * 255.0 + 0.5).astype(np.uint8)


# ------------------------------------------------------------------------------ the settings

def check_tonemap(name) -> str:
    if name not in TONEMAPPERS:
        near = difflib.get_close_matches(str(name), TONEMAPPERS, n=1)
        hint = f" (did you mean {near[0]}?)" if near else ""
        raise FovrayError(f"tone mapper {name!r} is not usable: allowed {', '.join(TONEMAPPERS)}{hint}")
    return name


@dataclass(frozen=True)
class DisplaySettings:
    """What the display transform does: a tone mapper and an exposure, fixed (EV) or automatic
    (`auto`, then `ev` is a compensation on top of the measured scale)."""

    tonemap: str = DEFAULT_TONEMAP
    ev: float = 0.0
    auto: bool = False
    key: float = DEFAULT_KEY

    def __post_init__(self):
        check_tonemap(self.tonemap)
        if not (isinstance(self.ev, (int, float)) and not isinstance(self.ev, bool)
                and math.isfinite(self.ev) and abs(self.ev) <= EV_LIMIT):
            raise FovrayError(f"exposure {self.ev!r} is not usable: allowed a number of EV in "
                              f"-{EV_LIMIT:g}..{EV_LIMIT:g} or 'auto'")
        if not isinstance(self.auto, bool):
            raise FovrayError(f"auto exposure {self.auto!r} is not usable: allowed True or False")
        if not (isinstance(self.key, (int, float)) and not isinstance(self.key, bool) and 0.0 < self.key <= 1.0):
            raise FovrayError(f"exposure key {self.key!r} is not usable: allowed a number in (0, 1] (mid grey 0.18)")

    @property
    def scale(self) -> float:
        return 2.0 ** self.ev

    @property
    def tonemap_id(self) -> int:
        return TONEMAPPERS.index(self.tonemap)

    def to_json(self) -> dict:
        return {"tonemap": self.tonemap, "exposure": "auto" if self.auto else self.ev,
                "exposure_compensation_ev": self.ev if self.auto else None, "key": self.key if self.auto else None,
                "applies_to": "the display image only; the colour AOV and EXR stay linear, before exposure"}

    def apply(self, linear) -> np.ndarray:
        """The whole transform in numpy: linear (..., 3) -> uint8 (..., 3) sRGB (the kernels' twin;
        automatic exposure meters `linear` itself, where the device meters the traced buffers)."""
        c = np.maximum(_rgb(linear), 0.0) * self.scale
        if self.auto:
            c = c * auto_exposure_scale(linear, self.key)
        return srgb_encode8(tonemap(c, self.tonemap))


def parse_display_options(tonemap: str | None = None, exposure: str | float | None = None) -> DisplaySettings:
    """The CLI's `--tonemap {clip,pbr-neutral,aces,agx}` and `--exposure EV|auto|auto+EV|auto-EV`
    in one place (None: the default). One FovrayError line per bad value, naming what is allowed."""
    tm = DEFAULT_TONEMAP if tonemap is None else check_tonemap(tonemap)
    if exposure is None:
        return DisplaySettings(tm)
    if isinstance(exposure, (int, float)) and not isinstance(exposure, bool):
        return DisplaySettings(tm, float(exposure))
    text = str(exposure).strip().lower()
    auto = text.startswith("auto")
    rest = text[4:] if auto else text
    try:
        ev = float(rest) if rest else 0.0
    except ValueError:
        ev = math.nan
    if not text or not math.isfinite(ev) or abs(ev) > EV_LIMIT or (auto and rest and rest[0] not in "+-"):
        raise FovrayError(f"exposure {exposure!r} is not usable: allowed a number of EV in -{EV_LIMIT:g}..{EV_LIMIT:g} "
                          f"(2**EV scales the linear colour), 'auto' (key {DEFAULT_KEY:g} over the log-average "
                          "luminance) or auto+EV / auto-EV")
    return DisplaySettings(tm, ev, auto)


# ---------------------------------------------------------------------------------- wp twins

OPAQUE = wp.constant(wp.uint32(0xFF000000))


@wp.struct
class DisplayTransform:
    """A kernel argument: the exposure scale (2**EV), the tone mapper (TONEMAP_*), and, with auto_exposure
    != 0, the device scalar AutoExposure.measure writes, multiplied in."""

    scale: float
    tonemapper: int
    auto_exposure: int  # a C++ keyword is no field name: not `auto`
    auto_scale: wp.array(dtype=float)


@wp.func
def wp_luminance(c: wp.vec3):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


@wp.func
def wp_tonemap_clip(c: wp.vec3):
    return wp.vec3(wp.clamp(c[0], 0.0, 1.0), wp.clamp(c[1], 0.0, 1.0), wp.clamp(c[2], 0.0, 1.0))


@wp.func
def wp_tonemap_pbr_neutral(c: wp.vec3):
    c = wp.vec3(wp.max(c[0], 0.0), wp.max(c[1], 0.0), wp.max(c[2], 0.0))
    x = wp.min(c[0], wp.min(c[1], c[2]))
    offset = float(0.04)
    if x < 0.08:
        offset = x - 6.25 * x * x
    c = c - wp.vec3(offset)
    peak = wp.max(c[0], wp.max(c[1], c[2]))
    start = 0.8 - 0.04
    if peak < start:
        return c
    d = 1.0 - start
    new_peak = 1.0 - d * d / (peak + d - start)
    c = c * (new_peak / peak)
    g = 1.0 - 1.0 / (0.15 * (peak - new_peak) + 1.0)
    return c * (1.0 - g) + wp.vec3(new_peak * g)


@wp.func
def wp_aces_fit(v: float):
    return (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081)


@wp.func
def wp_tonemap_aces(c: wp.vec3):
    c = wp.vec3(wp.max(c[0], 0.0), wp.max(c[1], 0.0), wp.max(c[2], 0.0))
    i = wp.mat33(0.59719, 0.35458, 0.04823, 0.07600, 0.90834, 0.01566, 0.02840, 0.13383, 0.83777)
    o = wp.mat33(1.60475, -0.53108, -0.07367, -0.10208, 1.10813, -0.00605, -0.00327, -0.07276, 1.07602)
    v = i * c
    return wp_tonemap_clip(o * wp.vec3(wp_aces_fit(v[0]), wp_aces_fit(v[1]), wp_aces_fit(v[2])))


@wp.func
def wp_agx_curve(v: float):
    x = (wp.clamp(wp.log2(wp.max(v, 1e-10)), -12.47393, 4.026069) + 12.47393) / (4.026069 + 12.47393)
    x2 = x * x
    x4 = x2 * x2
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232


@wp.func
def wp_tonemap_agx(c: wp.vec3):
    c = wp.vec3(wp.max(c[0], 0.0), wp.max(c[1], 0.0), wp.max(c[2], 0.0))
    inset = wp.mat33(0.842479062253094, 0.0784335999999992, 0.0792237451477643,
                     0.0423282422610123, 0.878468636469772, 0.0791661274605434,
                     0.0423756549057051, 0.0784336, 0.879142973793104)
    outset = wp.mat33(1.19687900512017, -0.0980208811401368, -0.0990297440797205,
                      -0.0528968517574562, 1.15190312990417, -0.0989611768448433,
                      -0.0529716355144438, -0.0980434501171241, 1.15107367264116)
    v = inset * c
    y = outset * wp.vec3(wp_agx_curve(v[0]), wp_agx_curve(v[1]), wp_agx_curve(v[2]))
    return wp_tonemap_clip(wp.vec3(wp.pow(wp.max(y[0], 0.0), 2.2), wp.pow(wp.max(y[1], 0.0), 2.2),
                                   wp.pow(wp.max(y[2], 0.0), 2.2)))


@wp.func
def wp_tonemap(c: wp.vec3, tonemapper: int):
    if tonemapper == TONEMAP_PBR_NEUTRAL:
        return wp_tonemap_pbr_neutral(c)
    if tonemapper == TONEMAP_ACES:
        return wp_tonemap_aces(c)
    if tonemapper == TONEMAP_AGX:
        return wp_tonemap_agx(c)
    return wp_tonemap_clip(c)


@wp.func
def wp_srgb_encode(x: float):
    x = wp.clamp(x, 0.0, 1.0)
    if x <= 0.0031308:
        return 12.92 * x
    return 1.055 * wp.pow(x, 1.0 / 2.4) - 0.055


@wp.func
def encode_display(c: wp.vec3, xf: DisplayTransform) -> wp.uint32:
    """Linear colour -> RGBA8 through the display transform. With tonemapper clip and scale 1 it is
    bit for bit render.inverse.pack_rgba8 (the renderer's encode before the transform)."""
    s = xf.scale
    if xf.auto_exposure != 0:
        s = s * xf.auto_scale[0]
    m = wp_tonemap(wp.vec3(wp.max(c[0], 0.0), wp.max(c[1], 0.0), wp.max(c[2], 0.0)) * s, xf.tonemapper)
    r = wp.uint32(wp_srgb_encode(m[0]) * 255.0 + 0.5)
    g = wp.uint32(wp_srgb_encode(m[1]) * 255.0 + 0.5)
    b = wp.uint32(wp_srgb_encode(m[2]) * 255.0 + 0.5)
    return r | (g << wp.uint32(8)) | (b << wp.uint32(16)) | OPAQUE


# ------------------------------------------------------------------------- automatic exposure

@wp.kernel
def reduce_log_luminance(color: wp.array2d(dtype=wp.vec3), material: wp.array2d(dtype=wp.int32), skipped: int,
                         floor: float, first: int, partials: wp.array(dtype=wp.vec2)):
    """Thread t sums log(max(L, floor)) and counts over the pixels t, t + P, t + 2P ... with L > 0
    whose material is not `skipped` (no ray was traced there: a texel off the display or in the
    hidden area, an inset pixel beyond the inset, which hold the background colour but show
    nothing); consecutive threads read consecutive pixels; `first` == 0 adds to the sums there."""
    t = wp.tid()
    p = partials.shape[0]
    w = color.shape[1]
    n = color.shape[0] * w
    s = float(0.0)
    k = float(0.0)
    i = t
    while i < n:
        lum = wp_luminance(color[i // w, i % w])
        if lum > 0.0 and material[i // w, i % w] != skipped:
            s += wp.log(wp.max(lum, floor))
            k += 1.0
        i += p
    if first != 0:
        partials[t] = wp.vec2(s, k)
    else:
        partials[t] = partials[t] + wp.vec2(s, k)


@wp.kernel
def finish_auto_exposure(partials: wp.array(dtype=wp.vec2), key: float, limit: float, out: wp.array(dtype=float)):
    """One thread: the partial sums in a fixed order (the same scale every run), key / L_avg."""
    s = float(0.0)
    k = float(0.0)
    for t in range(partials.shape[0]):
        s += partials[t][0]
        k += partials[t][1]
    scale = float(1.0)
    if k > 0.0:
        scale = wp.clamp(key / wp.exp(s / k), 1.0 / limit, limit)
    out[0] = scale


class AutoExposure:
    """The device scalar automatic exposure writes, and its reduction's partial sums (allocated once)."""

    def __init__(self, device, key: float = DEFAULT_KEY, scale: wp.array | None = None):
        """scale: the (1,) float array to write (the frame graph's `exposure` buffer), else its own."""
        self.device, self.key = device, float(key)
        self.scale = wp.ones(1, dtype=float, device=device) if scale is None else scale
        self.scale.fill_(1.0)  # EV 0 until the first measurement
        self.partials = wp.zeros(PARTIALS, dtype=wp.vec2, device=device)

    def measure(self, *layers, skipped: int = -2) -> None:
        """Launch the kernels over (colour, material) pairs of buffers ((h, w) vec3 and int32 arrays
        on the device: the log-polar buffer's and the inset's), as one image, leaving out the
        texels whose material is `skipped` (render.structs.MAT_SKIPPED): len(layers) + 1 launches."""
        if not layers or not all(isinstance(p, tuple) and len(p) == 2 for p in layers):
            raise FovrayError("auto exposure over no (colour, material) pair is not usable: allowed one or more pairs")
        for i, (color, material) in enumerate(layers):
            wp.launch(reduce_log_luminance, dim=PARTIALS,
                      inputs=[color, material, int(skipped), FLOOR, int(i == 0), self.partials], device=self.device)
        wp.launch(finish_auto_exposure, dim=1, inputs=[self.partials, self.key, 2.0 ** AUTO_EV_LIMIT, self.scale],
                  device=self.device)


def display_transform(settings: DisplaySettings, auto: AutoExposure | wp.array | None = None,
                      device=None) -> DisplayTransform:
    """The kernel argument for these settings; automatic exposure reads the scale an AutoExposure
    writes (the AutoExposure, or its (1,) scale array: the frame graph's `exposure` buffer)."""
    if settings.auto and auto is None:
        raise FovrayError("auto exposure is not usable without its AutoExposure: allowed display_transform(s, auto)")
    if isinstance(auto, AutoExposure):
        auto = auto.scale
    xf = DisplayTransform()
    xf.scale = float(settings.scale)
    xf.tonemapper = settings.tonemap_id
    xf.auto_exposure = int(settings.auto)
    xf.auto_scale = auto if auto is not None else wp.ones(1, dtype=float, device=device)
    return xf
