"""GraphRunner: runs a bound FrameGraph: replayed from a captured CUDA graph on the GPU (one per
TAA parity, whose launches differ), directly on the CPU, or pass by pass under the profiler."""

from __future__ import annotations

import time

import numpy as np
import warp as wp

from . import aovs
from .graph import Context, FrameGraph, FrameState


class GraphRunner:
    """One per configuration: a new plan or graph means new launches, so new captures. The
    capture holds device work only: the per-frame host work (the uploads' slot writes) happens
    before run(), and the copies it queues precede the replay on the same stream."""

    def __init__(self, graph: FrameGraph, ctx: Context, use_graph: bool):
        self.graph, self.ctx, self.use_graph = graph, ctx, use_graph
        self.device = ctx.device
        self.is_cuda = self.device.startswith("cuda")
        self._captured: dict[int, object] = {}

    def run(self, profile: bool = False, timings: dict | None = None, capture: bool = True) -> None:
        """The frame's passes. capture=False: launch directly even on the GPU (a supersampled
        frame's samples, whose launches differ by sample)."""
        if profile:
            self.profiled(timings if timings is not None else {})
        elif self.use_graph and capture:
            key = self.ctx.frame.parity  # TAA alternates two histories: one graph for each
            if key not in self._captured:
                self.graph.execute(self.ctx)  # loads the modules before capture
                with wp.ScopedCapture(device=self.device) as cap:
                    self.graph.execute(self.ctx)
                self._captured[key] = cap.graph
            wp.capture_launch(self._captured[key])
        else:
            self.graph.execute(self.ctx)

    def run_samples(self, jitters, upload, profile: bool, timings: dict, counts: wp.array, on_sample=None) -> None:
        """A supersampled frame: upload(jitter) then the passes, once per jitter (launched
        directly: SupersampleResolve's launches differ by sample), each sample's rays into its
        row of `counts`, and each pass's time summed over the samples."""
        counts.zero_()  # a row per sample: one sample's count fits in int32, MAX_SPP might not
        for k, j in enumerate(jitters):
            upload(tuple(j))
            self.ctx.frame = FrameState(self.ctx.frame.parity, k)
            sample: dict[str, float] = {}
            self.run(profile, sample, capture=False)
            for name, ms in sample.items():
                timings[name] = timings.get(name, 0.0) + ms
            aovs.count_rays_into(self.ctx, counts[k])  # every sample's rays, not the last one's
            if on_sample is not None:
                on_sample()

    # -- reading the last frame --------------------------------------------------------------

    def complete(self) -> None:
        """Give the texels under the inset their G-buffer too (the frame fills only colour and
        material): before anyone reads the last frame's log-polar G-buffer."""
        if "fill" in self.graph.names:
            self.graph.pass_named("fill").complete(self.ctx)

    def resample_aovs(self) -> dict[str, np.ndarray]:
        out = aovs.resample(self.ctx)
        if self.ctx.plan.linear_out:  # the accumulated colour (TAA) or the samples' mean, as displayed
            out["color"] = self.graph.output("display_linear").numpy().astype(np.float32)
        return out

    def profiled(self, timings: dict) -> None:
        """Each pass's time in ms into `timings`, and their sum as "frame": CUDA events between
        the passes on the GPU, the wall clock after a synchronisation on the CPU."""
        if self.is_cuda:
            events, names = [wp.Event(self.device, enable_timing=True)], []
            wp.record_event(events[0])

            def mark(name):
                ev = wp.Event(self.device, enable_timing=True)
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
                wp.synchronize_device(self.device)
                now = time.perf_counter()
                timings[name] = (now - t[0]) * 1e3
                t[0] = now

            self.graph.execute(self.ctx, mark)
        timings["frame"] = sum(timings.values())
