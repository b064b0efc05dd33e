"""The pass contract and the frame graph that wires passes together (after Falcor's render graph,
in plain Python).

A pass is a small class: a `name`, `enabled(plan)`, `reflect(plan)` naming what it reads and
writes, `bind(ctx)` that builds its launch structs from the plan and the buffers (once per
configuration), and `execute(ctx)` that launches its kernels, reading only `ctx.frame` of what
changes between frames. The graph orders the enabled passes, checks that every input has a
producer, allocates every declared buffer once from the plan (again only when a size changes),
and runs the passes, marking each for the profiler. Whoever reads a result after the frame asks
`graph.output(name)`, never a pass's buffer by its own name. Adding a pass is writing its class
and listing it in `FRAME_PASSES` (render/frame_passes.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar

import warp as wp

from ..errors import FovrayError

# Layouts: where a resource lives, which fixes its shape (both eyes side by side).
BUFFER = "buffer"  # (rows, 2 * cols): the log-polar buffer, or the display with foveation off
INSET = "inset"  # (side, 2 * side): the foveal inset
DISPLAY = "display"  # (H, 2 * W): the panel
EXTERNAL = "external"  # given by the renderer (eye parameters, scene), not allocated by the graph
SCALAR = "scalar"  # (1,): one number the frame computes on the device (the automatic exposure)
EDGE = "edge"  # (rows, 2 * cols * K): K samples per log-polar texel (edge_samples=K; a range: its KMAX)


@dataclass(frozen=True)
class Resource:
    name: str
    layout: str
    dtype: Any = None
    doc: str = ""


@dataclass(frozen=True)
class Reflection:
    inputs: tuple[str, ...] = ()
    outputs: tuple[Resource, ...] = ()


@dataclass
class FrameState:
    """What changes between the launches of one configuration that is not on the device: which
    TAA history this frame reads, which sample of a supersampled frame this is. execute() reads
    it; bind() never does (a captured CUDA graph is one per parity)."""

    parity: int = 0  # TAA: the history read this frame (the other one is written)
    sample: int = 0  # spp > 1: the sample being traced, 0 .. spp - 1


@dataclass
class Context:
    """What a pass's bind() and execute() get: the plan, the buffers by name, the per-frame
    device data, the scene and launch settings, and the frame state."""

    plan: Any  # FoveationPlan
    buffers: dict[str, wp.array]
    eyes: wp.array  # (2,) EyeCamera on the device, uploaded each frame
    scene: Any  # DeviceScene
    launch: Any  # LaunchSettings
    device: str
    temporal_params: wp.array | None = None  # (1,) TemporalParams on the device, uploaded each frame
    hidden: wp.array | None = None  # (H, 2W) uint8, 1 in the headset's hidden area ((1, 2) zeros: none)
    has_hidden: bool = False
    temporal: Any = None  # taa.TemporalState: the TAA settings and last frame's eyes on the device
    display: Any = None  # display.transform.DisplayTransform: what the passes that encode RGBA8 apply
    accumulation: Any = None  # accumulate.AccumulationSettings (None: its defaults)
    denoise: Any = None  # denoise.DenoiseSettings (None: its defaults)
    frame: FrameState = field(default_factory=FrameState)


class Pass:
    """Base of every pass. Subclasses set `name` and implement reflect() and execute()."""

    name: ClassVar[str] = ""

    def enabled(self, plan) -> bool:
        return True

    def reflect(self, plan) -> Reflection:
        raise NotImplementedError

    def bind(self, ctx: Context) -> None:
        """Build the launch structs from the buffers; called again whenever they are reallocated."""

    def execute(self, ctx: Context) -> None:
        raise NotImplementedError

    def output(self, ctx: Context, name: str) -> wp.array | None:
        """The array this pass stands for as `name` after the frame, where that is not simply its
        buffer of that name (TAA: the history it wrote this frame); None: not this pass's."""
        return None


EXTERNAL_INPUTS = ("eyes", "eyes_prev", "scene")


def shape_of(layout: str, plan) -> tuple[int, int]:
    if layout == BUFFER:
        return (plan.rows, 2 * plan.cols)
    if layout == INSET:
        side = max(1, plan.inset_side)  # a (1, 2) placeholder when there is no inset
        return (side, 2 * side)
    if layout == DISPLAY:
        return (plan.height, 2 * plan.width)
    if layout == SCALAR:
        return (1,)
    if layout == EDGE:
        return (plan.rows, 2 * plan.cols * plan.edge_k_max)
    raise FovrayError(f"layout {layout!r} is unknown: allowed {BUFFER}, {INSET}, {DISPLAY}, {SCALAR}, {EDGE}")


class FrameGraph:
    """The enabled passes in order, and the buffers they declare."""

    def __init__(self, passes: list[Pass], plan, device: str, buffers: dict[str, wp.array] | None = None,
                 required: tuple[str, ...] = ()):
        """required: the buffers the graph's user reads after the passes (the Renderer: the
        G-buffers and the display); a set of passes that writes none of one is refused."""
        self.passes = [p for p in passes if p.enabled(plan)]
        self.plan = plan
        self.resources = self._validate(plan)
        missing = [n for n in required if n not in self.resources]
        if missing:
            raise FovrayError(f"passes ({', '.join(self.names) or 'none'}) write no {missing[0]!r}, which the frame "
                              "reads: allowed passes that do (render.FRAME_PASSES, or a superset)")
        self.buffers = self._allocate(plan, device, buffers or {})
        self.ctx: Context | None = None  # bind()'s

    def _validate(self, plan) -> dict[str, Resource]:
        produced: dict[str, Resource] = {}
        for p in self.passes:
            refl = p.reflect(plan)
            for name in refl.inputs:
                if name not in produced and name not in EXTERNAL_INPUTS:
                    raise FovrayError(f"pass {p.name!r} reads {name!r}, which no earlier pass writes: "
                                      f"allowed {', '.join(list(produced) + list(EXTERNAL_INPUTS))}")
            for r in refl.outputs:
                old = produced.get(r.name)
                if old is not None and (old.layout, old.dtype) != (r.layout, r.dtype):
                    raise FovrayError(f"pass {p.name!r} declares {r.name!r} as {r.layout}/{r.dtype}, "
                                      f"already {old.layout}/{old.dtype}")
                produced.setdefault(r.name, r)
        return produced

    def _allocate(self, plan, device: str, old: dict[str, wp.array]) -> dict[str, wp.array]:
        """Every declared buffer, reusing the old array where its shape and type still fit."""
        out = {}
        for r in self.resources.values():
            shape = shape_of(r.layout, plan)
            a = old.get(r.name)
            # Python's float and int name wp.float32 and wp.int32, which is what an array reports
            dtype = {float: wp.float32, int: wp.int32}.get(r.dtype, r.dtype)
            if a is None or a.shape != shape or a.dtype != dtype:
                a = wp.zeros(shape, dtype=dtype, device=device)
            out[r.name] = a
        return out

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.passes)

    def bind(self, ctx: Context) -> None:
        self.ctx = ctx
        for p in self.passes:
            p.bind(ctx)

    def output(self, name: str) -> wp.array:
        """The frame's result `name` as its last writer leaves it: what code outside the passes
        reads (the Renderer, Frame, the viewer), so that none names another pass's buffer."""
        for p in reversed(self.passes):
            a = p.output(self.ctx, name)
            if a is not None:
                return a
        if name not in self.buffers:
            raise FovrayError(f"output {name!r} is not usable: allowed {', '.join(sorted(self.buffers))}")
        return self.buffers[name]

    def pass_named(self, name: str) -> Pass:
        for p in self.passes:
            if p.name == name:
                return p
        raise FovrayError(f"pass {name!r} is not in the graph: allowed {', '.join(self.names)}")

    def execute(self, ctx: Context, mark: Callable[[str], None] | None = None) -> None:
        for p in self.passes:
            p.execute(ctx)
            if mark is not None:
                mark(p.name)
