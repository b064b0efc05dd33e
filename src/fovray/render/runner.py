"""GraphRunner: runs a bound FrameGraph: replayed from a captured CUDA graph on the GPU (one per
TAA parity, whose launches differ), directly on the CPU, or pass by pass under the profiler."""

from __future__ import annotations

import time

import warp as wp

from .graph import Context, FrameGraph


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
