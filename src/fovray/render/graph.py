"""The pass contract and the frame graph that wires passes together (after Falcor's render graph,
in plain Python).

A pass is a small class: a `name`, `enabled(plan)`, `reflect(plan)` naming what it reads and
writes, and `execute(ctx)` that launches its kernels. The graph orders the enabled passes,
checks that every input has a producer, allocates every declared buffer once (again only when a
size changes), and runs the passes, marking each for the profiler. Adding a pass is writing its
class and listing it in `FRAME_PASSES` (render/frame_passes.py).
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
class Context:
    """What a pass's execute() gets: the plan, the buffers by name, the scene and launch settings."""

    plan: Any  # FoveationPlan
    buffers: dict[str, wp.array]
    eyes: wp.array  # (2,) EyeParams on the device
    scene: Any  # DeviceScene
    launch: Any  # LaunchSettings
    device: str
    scratch: dict = field(default_factory=dict)  # per-pass structs built from the buffers, cached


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


EXTERNAL_INPUTS = ("eyes", "eyes_prev", "scene")


def shape_of(layout: str, plan) -> tuple[int, int]:
    if layout == BUFFER:
        return (plan.rows, 2 * plan.cols)
    if layout == INSET:
        side = max(1, plan.inset_side)  # a (1, 2) placeholder when there is no inset
        return (side, 2 * side)
    if layout == DISPLAY:
        return (plan.height, 2 * plan.width)
    raise FovrayError(f"layout {layout!r} is unknown: allowed {BUFFER}, {INSET}, {DISPLAY}")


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
            if a is None or a.shape != shape or a.dtype != r.dtype:
                a = wp.zeros(shape, dtype=r.dtype, device=device)
            out[r.name] = a
        return out

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.passes)

    def bind(self, ctx: Context) -> None:
        for p in self.passes:
            p.bind(ctx)

    def execute(self, ctx: Context, mark: Callable[[str], None] | None = None) -> None:
        for p in self.passes:
            p.execute(ctx)
            if mark is not None:
                mark(p.name)
