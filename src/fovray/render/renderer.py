"""Renderer: the facade a user holds. It owns a DeviceScene (built once), a FoveationPlan and the
FrameGraph of passes, and renders stereo frames for a head pose and gaze.

    renderer = Renderer(load_scene("room.glb"), preset="quest3", foveation=Foveation(ratio=0.25))
    frame = renderer.render(gaze=(0.5, 0.4))
    frame.image            # (H, 2W, 3) uint8 sRGB, left eye on the left
    frame.aov("depth")     # (H, 2W, 1) float32, display layout

Buffers are allocated once per configuration; a frame is a handful of launches (captured into a
CUDA graph on the GPU) plus one small host-to-device copy of the two eyes' parameters.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
import time

import numpy as np
import warp as wp

from .. import __version__
from ..camera import DEFAULT_IPD, Eye, HeadPose, headset_eyes, stereo_eyes
from ..errors import FovrayError
from ..foveation import check_gaze, log_max_radius
from ..foveation.budget import HiddenArea
from ..scene import Scene
from . import aovs, inset
from .device import select_device
from .device_scene import DeviceScene, check_scene_settings
from .frame import Frame
from .frame_passes import FRAME_PASSES
from .graph import Context, FrameGraph, Pass
from .plan import Foveation, FoveationPlan
from .settings import MAX_SPP, LaunchSettings, display_of, headset_of, number, sampling, shading_of, size
from .structs import GBUFFER_FIELDS, EyeParams, target_of
from .taa import TaaSettings, edge_motion_px, is_saccade, jitter_sequence, stratified_jitter
from .texels import texel_walk

_ANY_HEAD = HeadPose(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]))
# what the renderer reads of the graph's buffers: the trace and shade targets, and the frame
FRAME_READS = ("display", *(pre + n for pre in ("", "inset_") for n in (*GBUFFER_FIELDS, "color", "shadow_rays")))


class Renderer:
    """Renders stereo frames of one scene; settings change through methods, never attributes."""

    version = __version__

    def __init__(self, scene: Scene, *, width: int | None = None, height: int | None = None,
                 preset=None, vfov_deg: float | None = None, ipd: float | None = None, hidden_area: bool = True,
                 device: str = "auto", bvh: str = "auto", bvh_leaf: int | None = None,
                 foveation: Foveation | None = None, ambient: float = 0.05,
                 background: tuple[float, float, float] = (0.02, 0.02, 0.025), use_graph: bool = True,
                 tile: tuple[int, int] = LaunchSettings.tile, block_dim: int = 128, fused: bool = True,
                 max_registers: int | None = 80, pair_eyes: bool = False, persistent: bool = False, passes: tuple = FRAME_PASSES, taa: bool = False, spp: int = 1,
                 taa_settings: TaaSettings | None = None, texture_lod: bool = True, notice=sys.stderr,
                 shading: str = "direct", bounces: int = 2):
        if not isinstance(scene, Scene):
            raise FovrayError(f"scene {scene!r:.60} is not usable: allowed a Scene (fovray.load_scene)")
        if foveation is not None and not isinstance(foveation, Foveation):
            raise FovrayError(f"foveation {foveation!r:.60} is not usable: allowed a Foveation")
        if notice is not None and not callable(getattr(notice, "write", None)):
            raise FovrayError(f"notice {notice!r:.60} is not usable: allowed a text stream (sys.stderr) or None")
        self.scene, self.notice = scene, notice
        self.headset = headset_of(preset)
        cam = scene.camera
        self._width, self._height, vfov_deg = display_of(self.headset, cam, size(width, "width"),
                                                         size(height, "height"), vfov_deg)
        self.preset = self.headset.name if self.headset is not None else None
        self._vfov = number(vfov_deg if vfov_deg is not None else (cam.vfov_deg if cam else 45.0),
                             "vertical field of view (deg)", 1.0, 170.0)
        if ipd is None:
            ipd = self.headset.ipd if self.headset is not None else DEFAULT_IPD
        self._ipd = number(ipd, "ipd (m)", 0.0, 0.5)
        if self.headset is not None and self._ipd != self.headset.ipd:
            self.headset = self.headset.with_ipd(self._ipd)
        self._head = HeadPose.from_spec(cam) if cam else None
        self._make_eyes(self._head or _ANY_HEAD)  # validates resolution, fov and ipd before device work
        if not isinstance(texture_lod, bool):
            raise FovrayError(f"texture_lod {texture_lod!r} is not usable: allowed True or False")
        if not isinstance(hidden_area, bool):
            raise FovrayError(f"hidden_area {hidden_area!r} is not usable: allowed True or False")
        self._hidden_np = self._build_hidden_mask() if hidden_area else None
        # hashed once: the plan's ray budget counts what the kernels skip
        self._hidden_area = None if self._hidden_np is None else HiddenArea.from_display(self._hidden_np, self._width)
        ambient = number(ambient, "ambient", 0.0, 1e6)
        if not (isinstance(background, (tuple, list)) and len(background) == 3):
            raise FovrayError(f"background {background!r} is not usable: allowed three finite numbers >= 0")
        background = tuple(number(c, "background", 0.0, 1e6) for c in background)
        self.launch = LaunchSettings(tuple(tile) if isinstance(tile, list) else tile, block_dim, max_registers, fused,
                                     pair_eyes, persistent)
        self.launch.validate()
        self._foveation = foveation or Foveation()
        self._foveation.validate()
        if not (isinstance(passes, (tuple, list)) and all(isinstance(p, type) and issubclass(p, Pass) for p in passes)):
            raise FovrayError(f"passes {passes!r:.80} is not usable: allowed a tuple of Pass classes (render.FRAME_PASSES)")
        self._pass_classes = tuple(passes)
        self._taa, self._spp = sampling(taa, spp)
        self._shading, self._bounces = shading_of(shading, bounces)  # path tracing: render/path.py
        if taa_settings is not None and not isinstance(taa_settings, TaaSettings):
            raise FovrayError(f"taa_settings {taa_settings!r:.60} is not usable: allowed a TaaSettings")
        self.taa_settings = taa_settings or TaaSettings()
        self._jitters = jitter_sequence(16)
        check_scene_settings(scene, bvh, bvh_leaf)  # every setting is checked before the device is chosen
        self._last_gaze = None  # the previous frame's gaze (px, per eye): a jump is a saccade
        self._last_eyes = None  # and its eyes: how far the image moved
        self._device = select_device(device, notice)
        self.is_cuda = self._device.startswith("cuda")
        self.use_graph = bool(use_graph) and self.is_cuda
        self.frame_index = 0
        self.settings_generation = 0  # counts settings changes: a Frame drawn before one is stale
        self._sequence = 0  # frames since the history last started: the jitter's and the samples' phase
        self._completed = -1  # frame whose buffer complete_buffers() has filled
        self._eyes_key, self._eyes = None, None
        self._graph_exec = None
        self._buffers: dict[str, wp.array] = {}
        with wp.ScopedDevice(self._device):
            self.dscene = DeviceScene(scene, self._device, bvh, bvh_leaf, ambient, background,
                                      self._head.position if self._head else None, texture_lod)
            # Two pinned host slots, used in turn: writing one never waits on the GPU for the frame
            # in flight, only (cheaply) on the copy issued two frames ago.
            self._slots = [(wp.zeros(2, dtype=EyeParams, device="cpu", pinned=self.is_cuda),
                            wp.Event(self._device) if self.is_cuda else None) for _ in range(2)]
            self._hosts = [slot.numpy() for slot, _ in self._slots]
            self.eye_params = wp.zeros(2, dtype=EyeParams)
            self.eyes_prev = wp.zeros(2, dtype=EyeParams)  # last frame's, for TAA's reprojection
            self._sample_rays = wp.zeros((MAX_SPP, 2), dtype=wp.int32)  # a frame of spp > 1 samples: all their rays
            self._hidden = wp.array(self._hidden_np if self._hidden_np is not None else np.zeros((1, 2), np.uint8),
                                    dtype=wp.uint8)
        self._configure()

    # -- read-only state -----------------------------------------------------------------------

    width = property(lambda self: self._width)
    height = property(lambda self: self._height)
    vfov_deg = property(lambda self: self._vfov)
    ipd = property(lambda self: self._ipd)
    head = property(lambda self: self._head)
    foveation = property(lambda self: self._foveation)
    device = property(lambda self: self._device)
    bvh = property(lambda self: self.dscene.bvh)
    eps = property(lambda self: self.dscene.eps)  # shadow-ray offset: eps * (|p|_max + t) + eps_floor
    eps_floor = property(lambda self: self.dscene.eps_floor)
    max_t = property(lambda self: self.dscene.max_t)
    scene_summary = property(lambda self: self.dscene.summary)
    ambient = property(lambda self: self.dscene.ambient)
    background = property(lambda self: self.dscene.background)
    pass_names = property(lambda self: self.graph.names)
    shading = property(lambda self: self._shading)
    bounces = property(lambda self: self._bounces)

    # -- settings ------------------------------------------------------------------------------

    def set_head(self, head: HeadPose) -> None:
        """The head pose used when render() is given none."""
        if not isinstance(head, HeadPose):
            raise FovrayError(f"head {head!r:.60} is not usable: allowed a HeadPose")
        head.frame()  # validates the pose
        self._head = head

    def set_ipd(self, ipd: float) -> None:
        ipd = number(ipd, "ipd (m)", 0.0, 0.5)
        if ipd != self._ipd:
            self.settings_generation += 1
        self._ipd = ipd
        if self.headset is not None and self.headset.ipd != ipd:
            self.headset = self.headset.with_ipd(ipd)

    def set_foveation(self, foveation: Foveation) -> None:
        """Change foveation settings; buffers are reallocated only when their size changes."""
        if not isinstance(foveation, Foveation):
            raise FovrayError(f"foveation {foveation!r:.60} is not usable: allowed a Foveation")
        foveation.validate()
        self._foveation = foveation
        self._configure()

    @contextlib.contextmanager
    def settings(self, *, foveation: Foveation | None = None, head: HeadPose | None = None,
                 ipd: float | None = None, taa: bool | None = None, spp: int | None = None):
        """Change settings for a block and restore the previous ones after it (bench, sweep, peers)."""
        saved = (self._foveation, self._head, self._ipd, self._taa, self._spp)
        try:
            if taa is not None or spp is not None:
                self.setsampling(taa=taa, spp=spp)
            if foveation is not None:
                self.set_foveation(foveation)
            if head is not None:
                self.set_head(head)
            if ipd is not None:
                self.set_ipd(ipd)
            yield self
        finally:
            if (self._taa, self._spp) != saved[3:]:
                self._taa, self._spp = saved[3:]
                self._foveation = saved[0]
                self._configure()
            elif self._foveation is not saved[0]:
                self.set_foveation(saved[0])
            self._head = saved[1]
            if self._ipd != saved[2]:
                self.set_ipd(saved[2])  # the headset's eyes too

    def setsampling(self, *, taa: bool | None = None, spp: int | None = None) -> None:
        """Temporal anti-aliasing on or off; samples per pixel (a supersampled ground truth)."""
        taa, spp = sampling(self._taa if taa is None else taa, self._spp if spp is None else spp)
        if (taa, spp) != (self._taa, self._spp):
            self._taa, self._spp = taa, spp
            self._configure()

    def reset_history(self) -> None:
        """Start the temporal history afresh with the next frame (a cut in a clip, a teleport).
        The jitter sequence and the supersampling seeds restart with it, so a clip's frames do not
        depend on what the renderer drew before it."""
        self._history, self._sequence = False, 0

    def _configure(self) -> None:
        self.settings_generation += 1
        eyes = self._make_eyes(self._head or _ANY_HEAD)
        k = eyes[0].k if self.headset is not None else None
        # with a hidden area the budget is the full frame's visible pixels, planned at the gaze a
        # headset frame defaults to (each eye's lens centre, which the hidden area surrounds)
        gazes = None if self._hidden_area is None else tuple(e.centre_px for e in eyes)
        self.plan = FoveationPlan.make(self._foveation, self._width, self._height, self._vfov, self.launch.fused,
                                       self._taa, self._spp, intrinsics=k, hidden=self._hidden_area, gazes=gazes)
        # path tracing shades in its own pass, after the unfused trace pass
        self.plan = dataclasses.replace(self.plan, shading=self._shading, bounces=self._bounces,
                                        fused=self.plan.fused and self._shading == "direct")
        self.graph = FrameGraph([cls() for cls in self._pass_classes], self.plan, self._device, self._buffers,
                                required=FRAME_READS)
        self._buffers = self.graph.buffers
        self.ctx = Context(self.plan, self._buffers, self.eye_params, self.dscene, self.launch, self._device)
        self.ctx.scratch.update(eyes_prev=self.eyes_prev, parity=0, sample=0, taa_settings=self.taa_settings)
        self._bind_walk()
        self.graph.bind(self.ctx)
        self._graph_exec = {}
        self.reset_history()  # the TAA history starts empty

    def _bind_walk(self) -> None:
        """The trace and shade launches' structs: which thread takes which texel, and the targets."""
        s = self.ctx.scratch
        s["walk"] = walk = texel_walk(self.plan, self.launch, self._hidden, self._hidden_np is not None, self._device)
        s["buffer"], s["inset"] = target_of(self._buffers), target_of(self._buffers, "inset_")
        s["threads"], s["work"] = walk.n_items, walk.work

    # -- per frame -----------------------------------------------------------------------------

    def eyes_for(self, head: HeadPose | None = None) -> list[Eye]:
        head = head or self._head
        if head is None:
            raise FovrayError("no head pose: the scene has no camera; pass head=HeadPose(...)")
        if not isinstance(head, HeadPose):
            raise FovrayError(f"head {head!r:.60} is not usable: allowed a HeadPose")
        key = (*np.concatenate([head.position, head.target, head.up]).tolist(), self._ipd, self._vfov)
        if self._eyes_key != key:  # a still head (bench, fixed camera) reuses its eyes
            self._eyes = self._make_eyes(head)
            self._eyes_key = key
        return self._eyes

    def _make_eyes(self, head: HeadPose) -> list[Eye]:
        if self.headset is not None:
            return headset_eyes(head, self.headset, self._width, self._height)
        return stereo_eyes(head, self._ipd, self._vfov, self._width, self._height)

    def _build_hidden_mask(self) -> np.ndarray | None:
        """(H, 2W) uint8, 1 where the headset's hidden-area mesh covers the pixel centre; None if none."""
        if self.headset is None or not any(len(v.hidden_area) for v in self.headset.eyes):
            return None
        from ..headset import hidden_area_mask

        masks = [hidden_area_mask(v.with_size(self._width, self._height)) for v in self.headset.eyes]
        for v, m in zip(self.headset.eyes, masks):
            if m.all():  # nothing left to trace or to show
                raise FovrayError(f"headset {self.headset.name!r}: a {v.name} hidden area covering the whole "
                                  f"{self._width}x{self._height} target is not usable: allowed one that leaves pixels to see")
        return np.ascontiguousarray(np.concatenate(masks, axis=1).astype(np.uint8))

    @property
    def hidden_mask(self) -> np.ndarray | None:
        """(H, 2W) bool, True in the headset's hidden area (never traced, black); None if it has none."""
        return None if self._hidden_np is None else self._hidden_np.astype(bool)

    @property
    def hidden_pixels(self) -> int:
        """Display pixels (both eyes) in the hidden area: never traced, black in the image."""
        return 0 if self._hidden_np is None else int(self._hidden_np.sum())

    def gaze_pixels(self, eyes: list[Eye], gaze=None, fixate=None) -> list[tuple[float, float]]:
        """Per-eye gaze in display pixels from: None (each eye's optical axis), (x, y) normalised for
        both eyes, ((xl, yl), (xr, yr)) normalised per eye, or `fixate`, a world point both eyes look at."""
        if not (isinstance(eyes, (list, tuple)) and len(eyes) == 2):
            raise FovrayError(f"eyes {eyes!r:.60} is not usable: allowed the two eyes of Renderer.eyes_for(head)")
        W, H = self._width, self._height
        if fixate is not None:
            if gaze is not None:
                raise FovrayError("give either a gaze or a fixation point, not both")
            try:
                pt = np.asarray(fixate, dtype=np.float64)
            except (TypeError, ValueError):
                pt = np.array([np.nan])
            if pt.shape != (3,) or not np.all(np.isfinite(pt)):
                raise FovrayError(f"fixation point {fixate!r} is not usable: allowed three finite numbers (x, y, z)")
            out = []
            for e in eyes:
                x, y, z = e.project(pt)
                if not z > 0:
                    raise FovrayError(f"fixation point {pt.tolist()} is behind the {e.name} eye")
                check_gaze((x, y), W, H, f"fixation point {pt.tolist()} seen by the {e.name} eye at")
                out.append((x, y))
            return out
        if gaze is None:
            return [e.centre_px for e in eyes]
        try:
            g = np.asarray(gaze, dtype=np.float64)
        except (TypeError, ValueError):
            g = np.zeros(0)
        if g.shape == (2,):
            g = np.stack([g, g])
        if g.shape != (2, 2):
            raise FovrayError(f"gaze {gaze!r} is not usable: allowed (x, y) or ((xl, yl), (xr, yr)), normalised 0..1")
        out = []
        for e, (gx, gy) in zip(eyes, g):
            if not (np.isfinite(gx) and np.isfinite(gy) and 0.0 <= gx <= 1.0 and 0.0 <= gy <= 1.0):
                raise FovrayError(f"{e.name} gaze ({gx:g}, {gy:g}) is off the display: allowed 0 <= x, y <= 1 (normalised)")
            out.append((gx * W, gy * H))
        return out

    def _fill_params(self, eyes: list[Eye], gaze_px, Ls, insets, jitter=(0.0, 0.0), history: bool = False,
                     fade: float = 0.0, sample: int = 0) -> None:
        slot, copied = self._slots[self.frame_index % 2]
        if copied is not None:
            wp.synchronize_event(copied)  # the copy that last read this slot is done
        host, p = self._hosts[self.frame_index % 2], self.plan
        side = p.inset_side
        for i, (e, g, L, (r_in, c0)) in enumerate(zip(eyes, gaze_px, Ls, insets)):
            h = host[i]
            h["origin"], h["forward"], h["right"], h["up"] = e.position, e.forward, e.right, e.up
            h["cx"], h["cy"], h["inv_fx"], h["inv_fy"] = e.k.cx, e.k.cy, 1.0 / e.k.fx, 1.0 / e.k.fy
            h["width"], h["height"] = self._width, self._height
            h["gaze"], h["L"] = g, L
            h["alpha"], h["inv_alpha"] = p.alpha, 1.0 / p.alpha
            h["bw"], h["bh"] = p.cols, p.rows
            h["s_fovea"] = p.s_fovea(e.focal_px, L)
            h["k1"], h["k2"], h["lens_norm"] = p.k1, p.k2, 0.5 * self._width
            h["lens_cx"], h["lens_cy"] = e.centre_px
            h["inset_r"], h["inset_c0"] = r_in, c0
            h["log_r0"], h["overlap"] = p.log_r0_for(L), (p.overlap if r_in > 0 else 0.0)
            h["extra_reach"] = p.extra_reach
            h["inset_x0"] = math.floor(g[0]) - side // 2
            h["inset_y0"] = math.floor(g[1]) - side // 2
            h["jitter"], h["history"], h["jitter_fade"] = jitter, int(history), fade
            h["sample_index"] = sample % (1 << 31)  # the path tracer's sampler index
        wp.copy(self.eye_params, slot)
        if copied is not None:
            wp.record_event(copied)

    def render(self, head: HeadPose | None = None, gaze=None, fixate=None, profile: bool = False,
               on_sample=None) -> Frame:
        """Render one stereo frame. `profile=True` times each pass (synchronising between passes).
        on_sample: with spp > 1, called after each sample is launched (a progress bar)."""
        eyes = self.eyes_for(head)
        gaze_px = self.gaze_pixels(eyes, gaze, fixate)
        Ls = [log_max_radius(self._width, self._height, g) for g in gaze_px]
        insets = [self.plan.inset_for(L) for L in Ls]
        timings: dict[str, float] = {}
        taa = None
        sequence, self._sequence = self._sequence, self._sequence + 1
        if self._spp > 1:
            self._sample_rays.zero_()  # a row per sample: one sample's count fits in int32, MAX_SPP might not
            for k, j in enumerate(stratified_jitter(self._spp, seed=sequence)):
                self._fill_params(eyes, gaze_px, Ls, insets, tuple(j), sample=sequence * self._spp + k)
                self.ctx.scratch["sample"] = k
                if profile:  # each pass's time summed over the samples
                    sample: dict[str, float] = {}
                    self._profiled(sample)
                    for name, ms in sample.items():
                        timings[name] = timings.get(name, 0.0) + ms
                else:
                    self.graph.execute(self.ctx)
                aovs.count_rays_into(self.ctx, self._sample_rays[k])  # every sample's rays, not the last one's
                if on_sample is not None:
                    on_sample()
        else:
            jitter, history, fade = (0.0, 0.0), False, 0.0
            if self._taa:
                if self.taa_settings.jitter:
                    jitter = tuple(self._jitters[sequence % len(self._jitters)])
                history = self._history and not is_saccade(eyes, gaze_px, self._last_gaze, self.taa_settings)
                if history and self._last_eyes is not None and self.taa_settings.motion_px > 0.0:
                    moved = edge_motion_px(eyes, self._last_eyes, gaze_px, self._width, self._height)
                    fade = min(moved / self.taa_settings.motion_px, 1.0)
                wp.copy(self.eyes_prev, self.eye_params)  # last frame's eyes, before this frame's land
                self.ctx.scratch["parity"] = self.frame_index % 2
                taa = {"jitter": [float(jitter[0]), float(jitter[1])], "history": bool(history), "motion_fade": float(fade)}
            self._fill_params(eyes, gaze_px, Ls, insets, jitter, history, fade, sample=sequence)
            self._last_eyes = eyes
            self._launch(profile, timings)
            self._history = self._taa
        self._last_gaze = [tuple(g) for g in gaze_px]
        self.frame_index += 1
        return Frame(self, self.frame_index, eyes, gaze_px, Ls, insets, timings, taa)

    def _launch(self, profile: bool, timings: dict) -> None:
        if profile:
            self._profiled(timings)
        elif self.use_graph:
            key = self.ctx.scratch["parity"]  # TAA alternates two histories: one graph for each
            if key not in self._graph_exec:
                self.graph.execute(self.ctx)  # loads the modules before capture
                with wp.ScopedCapture(device=self._device) as cap:
                    self.graph.execute(self.ctx)
                self._graph_exec[key] = cap.graph
            wp.capture_launch(self._graph_exec[key])
        else:
            self.graph.execute(self.ctx)

    def _profiled(self, timings: dict) -> None:
        if self.is_cuda:
            events, names = [wp.Event(self._device, enable_timing=True)], []
            wp.record_event(events[0])

            def mark(name):
                ev = wp.Event(self._device, enable_timing=True)
                wp.record_event(ev)
                events.append(ev)
                names.append(name)

            self.graph.execute(self.ctx, mark)
            wp.synchronize_event(events[-1])
            for n, a, b in zip(names, events, events[1:]):
                timings[n] = wp.get_event_elapsed_time(a, b)
        else:
            t = [time.perf_counter()]

            def mark(name):
                wp.synchronize_device(self._device)
                now = time.perf_counter()
                timings[name] = (now - t[0]) * 1e3
                t[0] = now

            self.graph.execute(self.ctx, mark)
        timings["frame"] = sum(timings.values())

    # -- reading the last frame (Frame calls these) ----------------------------------------------

    def read_buffer(self, name: str) -> wp.array:
        return self._buffers[name]

    def complete_buffers(self) -> None:
        """Give the texels under the inset their G-buffer too (the frame fills only colour and
        material): before anyone reads the last frame's log-polar G-buffer. Once per frame."""
        if self.plan.inset_side and self.plan.fill_cols and self._completed != self.frame_index:
            inset.fill(self.ctx, gbuffer_too=True)
            self._completed = self.frame_index

    def resample_aovs(self) -> dict[str, np.ndarray]:
        out = aovs.resample(self.ctx)
        if self._spp > 1:  # the samples' mean, as displayed
            out["color"] = self._buffers["display_linear"].numpy().astype(np.float32)
        elif self._taa:  # the accumulated colour, as displayed
            out["color"] = self._buffers[f"taa_history_{1 - self.ctx.scratch['parity']}"].numpy().astype(np.float32)
        return out

    def rays_traced(self) -> dict[str, int]:
        return aovs.rays_traced(self.ctx, self._sample_rays if self._spp > 1 else None)

    def foveation_json(self, frame: Frame) -> dict:
        f, p = self._foveation, self.plan
        d = {
            "enabled": f.enabled,
            "ratio": (p.budget if p.budget is not None else p.ratio) if f.enabled else 1.0,
            "buffer_ratio": p.ratio if f.enabled else 1.0,
            "requested_ratio": f.ratio if f.enabled and f.buffer is None else None,
            "budget": p.budget,
            # what `budget` is a fraction of: the full-resolution frame's primary rays, the display
            # pixels less the hidden area's (equal to the display's pixels without a hidden area)
            "budget_of": "full_frame_rays",
            "full_frame_rays": p.full_rays,
            "budget_rays": p.budget * p.full_rays if p.budget is not None and f.enabled else None,
            "planned_rays": 2 * p.planned_rays if p.budget is not None and f.enabled else None,
            "rays_per_display_pixel": frame.rays["primary"] / (2 * p.width * p.height),
            "rays_over_full_frame": frame.rays["primary"] / p.full_rays,
            "map": ("annular" if p.annular else "classic") if f.enabled else None,
            "shape": f.shape if f.enabled and f.buffer is None else None,
            "filter": f.filter if f.enabled else None,
            "alpha": p.alpha if f.enabled else None,
            "alpha_source": ("mar" if f.alpha == "mar" else "given") if f.enabled else None,
            "buffer": [p.cols, p.rows],
            "L": frame.L,
            "gaze_px": [list(g) for g in frame.gaze_px],
            "lens": {"name": f.lens if isinstance(f.lens, str) else "custom", "k1": p.k1, "k2": p.k2},
            "blur": p.blur,
            "inset": {"enabled": bool(f.enabled and f.inset), "side": p.inset_side,
                      "radius_px": [r for r, _ in frame.inset], "filled_columns": [c for _, c in frame.inset],
                      "r0_px": [math.exp(p.log_r0_for(L)) if p.annular and r > 0 else None
                                for L, (r, _) in zip(frame.L, frame.inset)],
                      "overlap_px": p.overlap},
        }
        if p.mar_fit is not None:
            d["mar"] = {"min_ratio": p.mar_fit.min_ratio, "violation": p.mar_fit.violation}
        d["hidden_area"] = {"pixels": self.hidden_pixels, "fraction": self.hidden_pixels / (2 * self._width * self._height)}
        return d
