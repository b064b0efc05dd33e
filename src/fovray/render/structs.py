"""The kernels' argument structs and constants: what a pass's launch is given, by name.

Buffers hold both eyes side by side: shape (rows, 2 * cols), eye = column // cols. With foveation
off, rows x cols is the display (H x W); with it on, the log-polar buffer (h x w, row = v,
column = u). The foveal inset is a small Cartesian buffer (S x 2S) about each eye's gaze.
"""

from __future__ import annotations

import warp as wp

MODE_CARTESIAN = wp.constant(0)
MODE_LOGPOLAR = wp.constant(1)

MAT_MISS = wp.constant(-1)  # ray left the scene
MAT_SKIPPED = wp.constant(-2)  # texel whose display point lies off the display: no ray traced

OPAQUE = wp.constant(wp.uint32(0xFF000000))  # alpha byte of RGBA8

LIGHT_POINT = wp.constant(0)
LIGHT_DIRECTIONAL = wp.constant(1)


@wp.struct
class EyeParams:
    """Everything a kernel needs to know about one eye for this frame."""

    origin: wp.vec3
    forward: wp.vec3
    right: wp.vec3
    up: wp.vec3
    cx: float  # principal point, display pixels (pinhole.py)
    cy: float
    inv_fx: float  # 1 / focal lengths in pixels
    inv_fy: float
    width: float  # display, per eye
    height: float
    gaze: wp.vec2  # display pixels
    L: float  # ln(max gaze-to-corner distance)
    alpha: float
    inv_alpha: float
    bw: float  # log-polar buffer, per eye
    bh: float
    s_fovea: float  # u / w at the fovea's edge: the periphery blur starts there
    k1: float  # lens (k1 = k2 = 0: no lens)
    k2: float
    lens_norm: float  # pixels at normalised radius 1
    lens_cx: float  # the lens centre, display pixels (the optical axis unless the headset says)
    lens_cy: float
    inset_r: float  # foveal inset radius in display pixels (0: no inset this frame)
    inset_x0: int  # display pixel of the inset's texel (0, 0)
    inset_y0: int
    inset_c0: int  # first buffer column traced; the columns before it are filled from the inset
    jitter: wp.vec2  # this frame's sample offset within a texel (and inset pixel), in texels: [-0.5, 0.5)
    jitter_fade: float  # how much of the jitter is gone at the display's edge (texels.jitter_at)
    history: int  # 1: the temporal history is usable this frame; 0: reset (first frame, saccade)
    log_r0: float  # ln r0 of the annular map: the buffer covers r0 <= r <= exp(L) (0: the classic map)
    overlap: float  # px inside inset_r where inset and buffer are blended (0: none, the classic map)
    extra_reach: float  # texels the inverse pass's taps reach beyond bilinear's (1 for the 4 x 4 filters)
    sample_index: int  # path tracing: the sampler's index (frame, and sample of a frame with spp > 1)


@wp.struct
class Light:
    kind: int
    position: wp.vec3
    to_light: wp.vec3  # directional: unit vector towards the light
    intensity: wp.vec3


@wp.struct
class Geometry:
    """The scene on the device: the BVH plus what shading needs at a hit."""

    mesh: wp.uint64
    indices: wp.array(dtype=wp.int32)
    normals: wp.array(dtype=wp.vec3)  # per vertex; used only if has_normals
    uvs: wp.array(dtype=wp.vec2)  # per vertex; used only if has_uvs
    tri_material: wp.array(dtype=wp.int32)
    base_color: wp.array(dtype=wp.vec4)  # per material
    tex_id: wp.array(dtype=wp.int32)  # per material, -1 none
    tex_info: wp.array(dtype=wp.vec3i)  # per mip level of every texture: offset into texels, width, height
    tex_level0: wp.array(dtype=wp.int32)  # per texture: its level 0 in tex_info
    tex_levels: wp.array(dtype=wp.int32)  # per texture: number of levels
    texels: wp.array(dtype=wp.vec4)  # all levels of all textures, linear RGBA, row-major, top row first
    tri_uv_density: wp.array(dtype=float)  # per triangle: texture units per world unit (ray cones)
    lod_enabled: int
    has_normals: int
    has_uvs: int


@wp.struct
class Lighting:
    """What shading needs besides the G-buffer."""

    mesh: wp.uint64  # for shadow rays
    lights: wp.array(dtype=Light)
    num_lights: int
    ambient: float
    background: wp.vec3
    eps: float  # shadow-ray offset along the geometric normal: eps * (|p|_max + t) + eps_floor
    eps_floor: float
    max_t: float


@wp.struct
class GBuffer:
    """What RayTraceGBufferPass writes per texel, for deferred shading."""

    position: wp.array2d(dtype=wp.vec3)  # world hit point (NaN for misses)
    normal: wp.array2d(dtype=wp.vec3)  # shading normal, facing the ray
    albedo: wp.array2d(dtype=wp.vec3)  # base colour x texture, linear
    depth: wp.array2d(dtype=float)  # distance along the ray (inf for misses)
    material: wp.array2d(dtype=wp.int32)  # material id, MAT_MISS or MAT_SKIPPED
    geo_normal: wp.array2d(dtype=wp.uint32)  # geometric normal facing the ray, octahedral (octahedral.py)
    face: wp.array2d(dtype=wp.int32)  # path tracing: the hit triangle (valid where material >= 0)
    bary: wp.array2d(dtype=wp.vec2)  # and Warp's barycentrics there (u weights vertex 0, v vertex 1)


@wp.struct
class Target:
    """One traced layout's G-buffer and what shading adds to it: the log-polar (or Cartesian)
    buffer, or the foveal inset."""

    gb: GBuffer
    color: wp.array2d(dtype=wp.vec3)  # linear radiance
    shadow_rays: wp.array2d(dtype=wp.uint8)  # shadow rays traced per texel (ray counts, on demand)


@wp.struct
class TexelWalk:
    """How the trace and shade launches' threads map to texels: the buffer, then the inset."""

    mode: int  # MODE_CARTESIAN or MODE_LOGPOLAR
    cols: int  # buffer columns per eye
    tile_w: int  # a warp's tile of texels (0: row order)
    tile_h: int
    n_buffer: int  # threads [0, n_buffer) take the buffer, the rest the inset
    pair_eyes: int  # 1: neighbouring threads take the same texel of the two eyes (near-identical rays)
    width: int  # display, per eye
    height: int
    hidden: wp.array2d(dtype=wp.uint8)  # (H, 2W) 1 where the lens shows nothing (the hidden area mesh)
    has_hidden: int
    n_items: int  # threads of a plain launch: the texels' tiles of the buffer and the inset
    n_resident: int  # threads of a persistent launch (LaunchSettings.persistent), which draw the rest
    work: wp.array(dtype=wp.int32)  # from this counter


GBUFFER_FIELDS = ("position", "normal", "albedo", "depth", "material", "geo_normal")
HIT_FIELDS = ("face", "bary")


def gbuffer_of(arrays: dict, prefix: str = "") -> GBuffer:
    gb = GBuffer()
    for name in GBUFFER_FIELDS:
        setattr(gb, name, arrays[prefix + name])
    for name in HIT_FIELDS:  # the path tracer's, written by the trace pass (not display-layout AOVs)
        if prefix + name in arrays:
            setattr(gb, name, arrays[prefix + name])
    return gb


def target_of(arrays: dict, prefix: str = "") -> Target:
    t = Target()
    t.gb = gbuffer_of(arrays, prefix)
    t.color = arrays[prefix + "color"]
    t.shadow_rays = arrays[prefix + "shadow_rays"]
    return t
