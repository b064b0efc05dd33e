"""The kernels' argument structs and constants: what a pass's launch is given, by name.

Buffers hold both eyes side by side: shape (rows, 2 * cols), eye = column // cols. With foveation
off, rows x cols is the display (H x W); with it on, the log-polar buffer (h x w, row = v,
column = u). The foveal inset is a small Cartesian buffer (S x 2S) about each eye's gaze.
"""

from __future__ import annotations

import math

import warp as wp

MODE_CARTESIAN = wp.constant(0)
MODE_LOGPOLAR = wp.constant(1)

MAT_MISS = wp.constant(-1)  # ray left the scene
MAT_SKIPPED = wp.constant(-2)  # texel whose display point lies off the display: no ray traced

OPAQUE = wp.constant(wp.uint32(0xFF000000))  # alpha byte of RGBA8

LIGHT_POINT = wp.constant(0)
LIGHT_DIRECTIONAL = wp.constant(1)
LIGHT_SPOT = wp.constant(2)  # a point light with glTF's cone

ALPHA_OPAQUE = wp.constant(0)
ALPHA_MASK = wp.constant(1)
ALPHA_BLEND = wp.constant(2)


@wp.struct
class EyeCamera:
    """One eye this frame: its pose and intrinsics, the gaze, and where the gaze puts the map
    (L, r0, the inset). Uploaded every frame (upload.FrameUploader)."""

    origin: wp.vec3
    forward: wp.vec3
    right: wp.vec3
    up: wp.vec3
    cx: float  # principal point, display pixels (display/pinhole.py)
    cy: float
    inv_fx: float  # 1 / focal lengths in pixels
    inv_fy: float
    gaze: wp.vec2  # display pixels
    L: float  # ln(max gaze-to-corner distance)
    s_fovea: float  # u / w at the fovea's edge: the periphery blur starts there
    lens_cx: float  # the lens centre, display pixels (the optical axis unless the headset says)
    lens_cy: float
    inset_r: float  # foveal inset radius in display pixels (0: no inset this frame)
    inset_x0: int  # display pixel of the inset's texel (0, 0)
    inset_y0: int
    inset_c0: int  # first buffer column traced; the columns before it are filled from the inset
    log_r0: float  # ln r0 of the annular map: the buffer covers r0 <= r <= exp(L) (0: the classic map)
    overlap: float  # px inside inset_r where inset and buffer are blended (0: none, the classic map)
    # added to the frame's jitter, wrapped within the texel (texels.eye_jitter): with the buffer's
    # accumulation the right eye's is (0.5, 0.5), so the eyes sample different offsets (0: the frame's)
    jitter_shift: wp.vec2


@wp.struct
class MapParams:
    """The map's constants, fixed per configuration (FoveationPlan): bound once by each pass that
    maps texels, by value, never uploaded per frame."""

    width: float  # display, per eye
    height: float
    alpha: float
    inv_alpha: float
    bw: float  # log-polar buffer, per eye (the display with foveation off)
    bh: float
    k1: float  # lens (k1 = k2 = 0: no lens)
    k2: float
    lens_norm: float  # pixels at normalised radius 1
    extra_reach: float  # texels the inverse pass's taps reach beyond bilinear's (1 for the 4 x 4 filters)


@wp.struct
class TemporalParams:
    """This frame's sampling, the same for both eyes (taa.TemporalFrame): uploaded every frame."""

    jitter: wp.vec2  # sample offset within a texel (and inset pixel), in texels: [-0.5, 0.5)
    jitter_fade: float  # how much of the jitter is gone at the display's edge (texels.jitter_at)
    # the log-polar grid's jitter (texels.buffer_jitter): times buffer_jitter, and at most
    # buffer_jitter_px display pixels along each axis (0: no bound)
    buffer_jitter: float
    buffer_jitter_px: float
    history: int  # 1: the temporal history is usable this frame; 0: reset (first frame, saccade)
    # buffer-space accumulation (accumulate.py): 1 where last frame's buffer can be reprojected,
    # a saccade included (the grid moved with the gaze, the previous map places the point); 0 on
    # the first frame after a reset
    reproject: int
    sample_index: int  # path tracing: the sampler's index (the frame, or frame x spp + sample)


@wp.struct
class Light:
    kind: int
    position: wp.vec3
    to_light: wp.vec3  # directional: unit vector towards the light
    intensity: wp.vec3
    spot_dir: wp.vec3  # spot: unit axis, the way the light travels
    cone_scale: float  # spot: glTF's 1 / (cos inner - cos outer)
    cone_offset: float  # spot: -cos outer * cone_scale
    inv_range: float  # point and spot: 1 / glTF range (0: unlimited)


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
    colors: wp.array(dtype=wp.vec4)  # per vertex linear RGBA (glTF COLOR_0); used only if has_colors
    has_colors: int
    mat_alpha: wp.array(dtype=wp.vec2)  # per material: (ALPHA_* mode, alphaCutoff)
    mat_single_sided: wp.array(dtype=wp.int32)  # per material: 1 = back faces culled (doubleSided false)
    mat_sampler: wp.array(dtype=wp.vec4i)  # per material: textures.sampler_code
    mat_uv: wp.array(dtype=wp.mat33)  # per material: KHR_texture_transform (identity if none)
    mat_emissive: wp.array(dtype=wp.vec3)  # per material: emitted radiance direct shading adds (texture: its mean)
    has_cutouts: int  # 1 if any material is MASK, BLEND or single-sided: rays look past cut-out hits
    eps: float  # how far past a cut-out hit a ray starts again: eps * (|p|_max + t) + eps_floor
    eps_floor: float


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
    geometry: Geometry  # what shadow rays read to see through MASK and BLEND surfaces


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


def map_params(plan) -> MapParams:
    """The plan's constants as the kernels read them: the one route of the buffer's size (and
    alpha, the lens, the filter's reach) from the plan to a launch."""
    m = MapParams()
    m.width, m.height = float(plan.width), float(plan.height)
    m.alpha, m.inv_alpha = plan.alpha, 1.0 / plan.alpha
    m.bw, m.bh = float(plan.cols), float(plan.rows)
    m.k1, m.k2, m.lens_norm = plan.k1, plan.k2, 0.5 * plan.width
    m.extra_reach = plan.extra_reach
    return m


def pack_eyes(host, eyes, gaze_px, layouts, plan) -> None:
    """This frame's EyeCamera of both eyes into `host` (the (2,) structured numpy view of an
    upload slot): each eye's pose and intrinsics, and its map layout (plan.eye_frame)."""
    side = plan.inset_side
    for i, (e, g, lay) in enumerate(zip(eyes, gaze_px, layouts)):
        h = host[i]
        h["origin"], h["forward"], h["right"], h["up"] = e.position, e.forward, e.right, e.up
        h["cx"], h["cy"], h["inv_fx"], h["inv_fy"] = e.k.cx, e.k.cy, 1.0 / e.k.fx, 1.0 / e.k.fy
        h["gaze"], h["L"] = g, lay.L
        h["s_fovea"] = lay.s_fovea
        h["lens_cx"], h["lens_cy"] = e.centre_px
        h["inset_r"], h["inset_c0"] = lay.inset_r, lay.inset_c0
        h["log_r0"], h["overlap"] = lay.log_r0, lay.overlap
        h["inset_x0"] = math.floor(g[0]) - side // 2
        h["inset_y0"] = math.floor(g[1]) - side // 2
        h["jitter_shift"] = (0.5, 0.5) if i == 1 and plan.accumulate else (0.0, 0.0)


def pack_temporal(host, temporal, sample: int = 0) -> None:
    """This frame's TemporalParams (taa.TemporalFrame) into `host`, a (1,) structured view;
    `sample`: the path tracer's sampler index."""
    host[0]["jitter"], host[0]["history"], host[0]["jitter_fade"] = temporal.jitter, int(temporal.history), temporal.fade
    host[0]["reproject"] = int(temporal.reproject)
    host[0]["buffer_jitter"], host[0]["buffer_jitter_px"] = temporal.buffer_jitter, temporal.buffer_jitter_px
    host[0]["sample_index"] = sample % (1 << 31)
