"""The frame's passes, in order: the one list the graph, the profiler's marks, bench's and
sweep's columns and the sidecar's timings all come from.

  pass            reads                                  writes
  gbuffer         eyes, scene                            G-buffer (position, normal, albedo, depth,
                                                         material), the same for the inset
  shade           G-buffer, scene (lights, BVH)          color, shadow_rays (+ inset_)
  gbuffer+shade   eyes, scene                            both of the above, one launch (the default)
  path            G-buffer, scene                        color, shadow_rays (+ inset_), path traced
                                                         (shading="path", instead of shade)
  gbuffer+path    eyes, scene                            gbuffer's and path's outputs, one launch
                                                         (shading="path" with path_fused=True)
  path-wavefront  G-buffer, scene                        path's outputs, the same frame in a launch a step
                                                         (shading="path" with path_wavefront=True)
  edge-samples    color, G-buffer, scene                 color, shadow_rays, edge_rays: a periphery edge
                                                         texel's mean over K fixed samples (edge_samples=K,
                                                         or (KMIN, KMAX): K grows with the texel's size);
                                                         edge_color: the K samples (edge_read="samples")
  fill            inset_color, inset_material            color, material under the inset
  accumulate      color, G-buffer, last eyes             color: accumulated in the buffer, its own
                                                         history (taa with foveation, or denoise)
  denoise         accumulated history, G-buffer, inset   color, inset_color: a-trous filtered (denoise)
  blur            color, material                        color (log-polar only)
  exposure        color, inset_color                     the automatic exposure scale (--exposure auto)
  inverse         color, inset_color (edge_color,        display (RGBA8: exposure, tone mapper, sRGB), or display_linear
                  edge_rays: each edge sample read at    when a later pass encodes (TAA, spp > 1)
                  its own position, edge_read.py)
  taa             display_linear, G-buffer, last eyes    display, its own history (taa=True)
  supersample     display_linear, once per sample        display: the samples' mean (spp > 1)

To add a pass: write a class with name, enabled(plan), reflect(plan), bind(ctx) (its launch
arguments, from ctx.plan and ctx.buffers, once per configuration) and execute(ctx) (launches
only; what changes per frame is in ctx.frame or on the device) (see graph.Pass), and put it in
this list where it runs.
"""

from __future__ import annotations

from .accumulate import BufferAccumulation
from .blur import PeripheryBlur
from .denoise import Denoise
from .edge_samples import EdgeSamplesPass
from .exposure import ExposurePass
from .inset import InsetFill
from .inverse import InversePolarPass
from .path import PathTracePass, TraceAndPathPass
from .path_wavefront import WavefrontPathPass
from .shade import LambertianShadowPass
from .taa import SupersampleResolve, TemporalAA
from .trace import RayTraceGBufferPass, TraceAndShadePass

FRAME_PASSES = (RayTraceGBufferPass, TraceAndShadePass, LambertianShadowPass, PathTracePass, TraceAndPathPass,
                WavefrontPathPass, EdgeSamplesPass, InsetFill, BufferAccumulation, Denoise, PeripheryBlur, ExposurePass,
                InversePolarPass, TemporalAA, SupersampleResolve)
PASS_NAMES = tuple(p.name for p in FRAME_PASSES)
