"""ExposurePass: automatic exposure, metered on the traced buffers before the display is resolved.

With `--exposure auto` the display transform (display/transform.py) scales the frame by
key / its log-average luminance. The pass measures that on the device from this frame's own
`color` and `inset_color` (the log-polar texels crowd towards the gaze, so the metering is
centre-weighted, as a camera's is) into the graph's `exposure` scalar, so the frame is exposed
for its own light with no host round trip and no frame of lag; the passes that encode RGBA8 read
that scalar through the DisplayTransform bound in their arguments (display_transform_of).
"""

from __future__ import annotations

from ..display.transform import AutoExposure, DisplaySettings, DisplayTransform, display_transform
from .graph import SCALAR, Context, Pass, Reflection, Resource
from .structs import MAT_SKIPPED


class ExposurePass(Pass):
    name = "exposure"

    def enabled(self, plan) -> bool:
        return plan.display.auto

    def reflect(self, plan) -> Reflection:
        return Reflection(inputs=("color", "material", "inset_color", "inset_material"),
                          outputs=(Resource("exposure", SCALAR, float, "automatic exposure: key / log-average luminance"),))

    def bind(self, ctx: Context) -> None:
        self.meter = AutoExposure(ctx.device, ctx.plan.display.key, scale=ctx.buffers["exposure"])

    def execute(self, ctx: Context) -> None:
        b = ctx.buffers
        self.meter.measure((b["color"], b["material"]), (b["inset_color"], b["inset_material"]), skipped=MAT_SKIPPED)


def display_transform_of(settings: DisplaySettings, buffers: dict, device: str) -> DisplayTransform:
    """The encoding passes' DisplayTransform for these settings: with automatic exposure it reads
    the `exposure` scalar ExposurePass writes."""
    return display_transform(settings, buffers["exposure"] if settings.auto else None, device)
