"""Renderer: the facade a user holds. It owns a DeviceScene (built once), a FoveationPlan and the
FrameGraph of passes, and renders stereo frames for a head pose and gaze.

    renderer = Renderer(load_scene("room.glb"), preset="quest3", foveation=Foveation(ratio=0.25))
    frame = renderer.render(gaze=(0.5, 0.4))
    frame.image            # (H, 2W, 3) uint8 sRGB, left eye on the left
    frame.aov("depth")     # (H, 2W, 1) float32, display layout

Its jobs live elsewhere: the plan (plan.py) sizes everything once per configuration, the graph
(graph.py) allocates from the plan and the passes bind from it, the uploader (upload.py) copies
the eyes each frame, TemporalState (taa.py) decides jitter and history, GraphRunner (runner.py)
captures, replays and profiles.
"""

from __future__ import annotations

import contextlib
import dataclasses
import sys

import numpy as np
import warp as wp

from .._version import __version__
from ..display.camera import Eye, HeadPose
from ..display.transform import DisplaySettings
from ..scene import Scene
from . import aovs
from .device import select_device
from .device_scene import DeviceScene, check_scene_settings
from .exposure import display_transform_of
from .frame import Frame
from .frame_passes import FRAME_PASSES
from .graph import Context, FrameGraph, FrameState, Pass
from .plan import Foveation, FoveationPlan
from .runner import GraphRunner
from .rig import EyeRig
from .settings import (MAX_SPP, LaunchSettings, classes_of, edge_range, edge_read_of, edge_samples_of, flag, instance,
                       launch_of, notice_of, path_settings_of, sampling, settings_of, shading_of)
from .structs import GBUFFER_FIELDS, EyeCamera, TemporalParams, pack_eyes, pack_temporal
from .accumulate import AccumulationSettings
from .denoise import DenoiseSettings
from .taa import TaaSettings, TemporalFrame, TemporalState, stratified_jitter
from .upload import FrameUploader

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
                 taa_settings: TaaSettings | None = None, texture_lod: bool = True,
                 display: DisplaySettings | None = None, notice=sys.stderr, shading: str = "direct", bounces: int = 2,
                 denoise: bool | None = None, path_max_registers: int | None = LaunchSettings.path_max_registers,
                 path_fused: bool = LaunchSettings.path_fused, accumulation: AccumulationSettings | None = None,
                 path_wavefront: bool = LaunchSettings.path_wavefront, edge_samples: int | tuple = 0, edge_read="samples",
                 accumulate_max_registers: int | None = LaunchSettings.accumulate_max_registers,
                 accumulate_block_dim: int = LaunchSettings.accumulate_block_dim,
                 denoise_settings: DenoiseSettings | None = None):
        instance(scene, Scene, "scene", "a Scene (fovray.load_scene)", optional=False)
        instance(foveation, Foveation, "foveation", "a Foveation")
        self.scene, self.notice = scene, notice_of(notice)
        # what resized() copies that no setter changes (the rest is read back from the state)
        self._build = dict(hidden_area=hidden_area, ambient=ambient, background=background, use_graph=use_graph, tile=tile,
                           block_dim=block_dim, fused=fused, max_registers=max_registers, pair_eyes=pair_eyes,
                           persistent=persistent, passes=passes, taa_settings=taa_settings, texture_lod=texture_lod,
                           shading=shading, bounces=bounces, path_max_registers=path_max_registers, path_fused=path_fused,
                           path_wavefront=path_wavefront, accumulate_max_registers=accumulate_max_registers,
                           accumulate_block_dim=accumulate_block_dim, edge_samples=edge_samples_of(edge_samples),
                           edge_read=edge_read_of(edge_read))
        # the buffer's accumulation (TAA's periphery and the denoiser's history): its weights and clip
        self.accumulation = settings_of(accumulation, AccumulationSettings, "accumulation", "fovray.render.accumulate")
        self.rig = EyeRig(scene, width, height, preset, vfov_deg, ipd, hidden_area)
        flag(texture_lod, "texture_lod")
        flag(use_graph, "use_graph")
        ambient, background = shading_of(ambient, background)
        self.launch = launch_of(tile, block_dim, max_registers, fused, pair_eyes, persistent, path_max_registers, path_fused,
                                path_wavefront, accumulate_max_registers, accumulate_block_dim)
        self._foveation = foveation or Foveation()
        self._foveation.validate()
        self._pass_classes = classes_of(passes, Pass)
        self._taa, self._spp = sampling(taa, spp)
        self._shading, self._bounces = path_settings_of(shading, bounces)  # path tracing: render/path.py
        self._display = settings_of(display, DisplaySettings, "display", "fovray.display.transform")
        self.taa_settings = settings_of(taa_settings, TaaSettings, "taa_settings", "fovray.render.taa")
        # the a-trous denoiser and its accumulation (render/denoise.py): on by default for path tracing
        self._denoise = self._shading == "path" if denoise is None else flag(denoise, "denoise")
        self.denoise_settings = settings_of(denoise_settings, DenoiseSettings, "denoise_settings", "fovray.render.denoise")
        check_scene_settings(scene, bvh, bvh_leaf)  # every setting is checked before the device is chosen
        self._device = select_device(device, notice)
        self.is_cuda = self._device.startswith("cuda")
        self.use_graph = use_graph and self.is_cuda
        self.frame_index = 0
        self.settings_generation = 0  # counts settings changes: a Frame drawn before one is stale
        self._completed = -1  # frame whose buffer complete_buffers() has filled
        self._buffers: dict[str, wp.array] = {}
        with wp.ScopedDevice(self._device):
            self.dscene = DeviceScene(scene, self._device, bvh, bvh_leaf, ambient, background,
                                      self.rig.head.position if self.rig.head else None, texture_lod)
            self.uploads = FrameUploader(self._device, {"eyes": (EyeCamera, 2), "temporal": (TemporalParams, 1)})
            self.temporal = TemporalState(self.taa_settings, self._device)
            self._sample_rays = wp.zeros((MAX_SPP, 2), dtype=wp.int32)  # a frame of spp > 1 samples: all their rays
            hidden = self.rig.hidden_np
            self._hidden = wp.array(hidden if hidden is not None else np.zeros((1, 2), np.uint8), dtype=wp.uint8)
        self._configure()

    # -- read-only state -----------------------------------------------------------------------

    width = property(lambda self: self.rig.width)
    height = property(lambda self: self.rig.height)
    vfov_deg = property(lambda self: self.rig.vfov_deg)
    ipd = property(lambda self: self.rig.ipd)
    head = property(lambda self: self.rig.head)
    headset = property(lambda self: self.rig.headset)
    preset = property(lambda self: self.rig.preset)
    hidden_mask = property(lambda self: self.rig.hidden_mask)  # (H, 2W) bool, True in the hidden area; None: none
    hidden_pixels = property(lambda self: self.rig.hidden_pixels)  # display pixels there (both eyes), never traced
    foveation = property(lambda self: self._foveation)
    display = property(lambda self: self._display)  # DisplaySettings: exposure and tone mapper
    device = property(lambda self: self._device)
    bvh = property(lambda self: self.dscene.bvh)
    eps = property(lambda self: self.dscene.eps)  # shadow-ray offset: eps * (|p|_max + t) + eps_floor
    eps_floor = property(lambda self: self.dscene.eps_floor)
    max_t = property(lambda self: self.dscene.max_t)
    scene_summary = property(lambda self: self.dscene.summary)
    ambient = property(lambda self: self.dscene.ambient)
    background = property(lambda self: self.dscene.background)
    pass_names = property(lambda self: self.graph.names)
    shading = property(lambda self: self._shading)  # "direct" or "path"
    bounces = property(lambda self: self._bounces)
    eye_params = property(lambda self: self.uploads["eyes"])  # (2,) EyeCamera of the last frame, on the device
    temporal_params = property(lambda self: self.uploads["temporal"])  # (1,) TemporalParams of the last frame

    # -- settings ------------------------------------------------------------------------------

    def set_head(self, head: HeadPose) -> None:
        """The head pose used when render() is given none."""
        self.rig.set_head(head)

    def set_ipd(self, ipd: float) -> None:
        if self.rig.set_ipd(ipd):
            self.settings_generation += 1

    def set_foveation(self, foveation: Foveation) -> None:
        """Change foveation settings; buffers are reallocated only when their size changes."""
        instance(foveation, Foveation, "foveation", "a Foveation", optional=False).validate()
        self._foveation = foveation
        self._configure()

    def set_edge_samples(self, k: int | tuple, read: str | None = None) -> None:
        """Samples per periphery edge texel (0: off), or a range (KMIN, KMAX); read (None: as is): edge_read.py."""
        self._build.update(edge_samples=edge_samples_of(k), edge_read=edge_read_of(read or self._build["edge_read"]))
        self._configure()

    def set_display(self, display: DisplaySettings) -> None:
        """Change the display transform (exposure, tone mapper); no buffer is reallocated."""
        self._display = instance(display, DisplaySettings, "display", "a DisplaySettings", optional=False)
        self._configure()

    @contextlib.contextmanager
    def settings(self, *, foveation: Foveation | None = None, head: HeadPose | None = None,
                 ipd: float | None = None, taa: bool | None = None, spp: int | None = None):
        """Change settings for a block and restore the previous ones after it (bench, sweep, peers)."""
        saved = (self._foveation, self.rig.head, self.rig.ipd, self._taa, self._spp)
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
            self.rig.head = saved[1]
            if self.rig.ipd != saved[2]:
                self.set_ipd(saved[2])  # the headset's eyes too

    def resized(self, width: int, height: int, foveation: Foveation | None = None) -> "Renderer":
        """A renderer of the same scene with every setting of this one but the size per eye (and `foveation`): a
        headset keeps its field of view and hidden area, rasterised anew; the BVH is this one's builder. Bench's twin."""
        r = Renderer(self.scene, width=width, height=height, preset=self.headset,
                     vfov_deg=None if self.headset is not None else self.vfov_deg, ipd=self.ipd,
                     device=self._device, bvh=self.bvh["builder"], bvh_leaf=self.bvh["leaf_size"],
                     foveation=foveation or self._foveation, taa=self._taa, spp=self._spp, display=self._display,
                     notice=None, accumulation=self.accumulation, denoise_settings=self.denoise_settings, **self._build)
        if self.head is not None:
            r.set_head(self.head)
        return r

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
        self.temporal.reset()

    def _configure(self) -> None:
        self.settings_generation += 1
        k, gazes = self.rig.plan_inputs()  # with a hidden area the budget is the visible pixels'
        self.plan = FoveationPlan.make(self._foveation, self.width, self.height, self.vfov_deg, self.launch.fused,
                                       self._taa, self._spp, intrinsics=k, hidden=self.rig.hidden_area, gazes=gazes,
                                       display=self._display, accumulate=self.taa_settings.accumulate, denoise=self._denoise)
        # path tracing shades in its own pass after the unfused trace, or in its launch (TraceAndPathPass)
        k, k_max = edge_range(self._build["edge_samples"])
        self.plan = dataclasses.replace(self.plan, shading=self._shading, bounces=self._bounces,
                                        fused=self.plan.fused and self._shading == "direct",
                                        path_fused=self.launch.path_fused and self._shading == "path",
                                        path_wavefront=self.launch.path_wavefront and self._shading == "path",
                                        edge_samples=k, edge_samples_max=k_max, edge_read=self._build["edge_read"])
        self.graph = FrameGraph([cls() for cls in self._pass_classes], self.plan, self._device, self._buffers,
                                required=FRAME_READS)
        self._buffers = self.graph.buffers
        xf = display_transform_of(self._display, self._buffers, self._device)
        self.ctx = Context(self.plan, self._buffers, self.eye_params, self.dscene, self.launch, self._device,
                           self.temporal_params, hidden=self._hidden, has_hidden=self.rig.hidden_np is not None,
                           temporal=self.temporal, display=xf, accumulation=self.accumulation, denoise=self.denoise_settings)
        self.graph.bind(self.ctx)
        self.runner = GraphRunner(self.graph, self.ctx, self.use_graph)
        self.reset_history()  # the TAA history starts empty

    # -- per frame -----------------------------------------------------------------------------

    def eyes_for(self, head: HeadPose | None = None) -> list[Eye]:
        return self.rig.eyes_for(head)

    def gaze_pixels(self, eyes: list[Eye], gaze=None, fixate=None) -> list[tuple[float, float]]:
        """Per-eye gaze in display pixels (camera.gaze_pixels)."""
        return self.rig.gaze_pixels(eyes, gaze, fixate)

    def _upload(self, eyes, gaze_px, layouts, tf: TemporalFrame, sample: int = 0) -> None:
        with self.uploads.frame(self.frame_index) as host:
            pack_eyes(host["eyes"], eyes, gaze_px, layouts, self.plan)
            pack_temporal(host["temporal"], tf, sample)

    def render(self, head: HeadPose | None = None, gaze=None, fixate=None, profile: bool = False, on_sample=None) -> Frame:
        """Render one stereo frame. `profile=True` times each pass (synchronising between passes).
        on_sample: with spp > 1, called after each sample is launched (a progress bar)."""
        eyes = self.eyes_for(head)
        gaze_px = self.gaze_pixels(eyes, gaze, fixate)
        layouts = [self.plan.eye_frame(g, e.focal_px) for e, g in zip(eyes, gaze_px)]
        timings: dict[str, float] = {}
        taa, sequence = None, self.temporal.next_sequence()
        if self._spp > 1:
            index = iter(range(sequence * self._spp, (sequence + 1) * self._spp))  # the path sampler's
            self.runner.run_samples(stratified_jitter(self._spp, seed=sequence), lambda j: self._upload(
                eyes, gaze_px, layouts, TemporalFrame(j), next(index)), profile, timings, self._sample_rays, on_sample)
            self.temporal.end(eyes, gaze_px, None)
        else:
            tf = self.temporal.begin(eyes, gaze_px, sequence, self.frame_index, self.width, self.height,
                                     self._taa, self.eye_params, self.plan.accumulate, self.plan.denoise)
            if self._taa or self.plan.denoise:
                self.ctx.frame = FrameState(tf.parity, 0)
                taa = tf.to_json()
            self._upload(eyes, gaze_px, layouts, tf, sequence)
            self.runner.run(profile, timings)
            self.temporal.end(eyes, gaze_px, self._taa or self.plan.denoise)
        self.frame_index += 1
        return Frame(self, self.frame_index, eyes, gaze_px, layouts, timings, taa)

    # -- reading the last frame (Frame calls these) ----------------------------------------------

    def read_buffer(self, name: str) -> wp.array:
        return self.graph.output(name)

    def complete_buffers(self) -> None:
        """The log-polar G-buffer whole under the inset too (GraphRunner.complete), once a frame."""
        if self._completed != self.frame_index:
            self.runner.complete()
            self._completed = self.frame_index

    def resample_aovs(self) -> dict[str, np.ndarray]:
        return self.runner.resample_aovs()

    def rays_traced(self) -> dict[str, int]:
        return aovs.rays_traced(self.ctx, self._sample_rays if self._spp > 1 else None)
