"""FrameUploader: the per-frame host-to-device copies of small struct arrays (the eyes' cameras,
the temporal data), through pinned host slots used in turn, so that writing a frame's values
never waits on the GPU for the frame in flight."""

from __future__ import annotations

import contextlib

import warp as wp


class FrameUploader:
    """Device arrays of structs refreshed every frame: `with up.frame(i) as host:` fills
    host[name] (numpy views of pinned memory) and queues the copies on leaving the block.

    Two slots, used in turn: a write waits (cheaply) only on the copy issued two uploads ago, and
    the copy itself is asynchronous on the device's stream. Nothing here is captured in a CUDA
    graph: the graph's launches read the device arrays, which keep their addresses."""

    def __init__(self, device: str, layout: dict[str, tuple[type, int]]):
        self.device = device
        self.is_cuda = device.startswith("cuda")
        self.arrays = {name: wp.zeros(n, dtype=dtype, device=device) for name, (dtype, n) in layout.items()}
        self._slots = []
        for _ in range(2):
            host = {name: wp.zeros(n, dtype=dtype, device="cpu", pinned=self.is_cuda)
                    for name, (dtype, n) in layout.items()}
            event = wp.Event(device) if self.is_cuda else None
            self._slots.append((host, {name: a.numpy() for name, a in host.items()}, event))

    def __getitem__(self, name: str) -> wp.array:
        return self.arrays[name]

    @contextlib.contextmanager
    def frame(self, index: int):
        host, views, copied = self._slots[index % 2]
        if copied is not None:
            wp.synchronize_event(copied)  # the copy that last read this slot is done
        yield views
        for name, a in host.items():
            wp.copy(self.arrays[name], a)
        if copied is not None:
            wp.record_event(copied)
