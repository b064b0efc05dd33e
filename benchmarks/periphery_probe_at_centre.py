"""periphery_prefilter_probe.py with the inverse pass reading every buffer texel at its centre,
as it reads an accumulated buffer (ResolveArgs.accumulated): the mean of the probe's fixed
samples is then a box mean placed at the texel's centre, which is what EdgeSamplesPass makes
(docs/edge_samples.md, "Why the probe does better"). Same arguments as the probe:

    PYTHONPATH=src python benchmarks/periphery_probe_at_centre.py SCENE_DIR[:TARGET] [--width 516] [--spp 4]
"""

from __future__ import annotations

import runpy
from pathlib import Path

import fovray.render.inverse as inverse

_resolve_args = inverse.resolve_args


def at_centre(ctx):
    a = _resolve_args(ctx)
    a.accumulated = 1  # the texels' samples read at their centres, not at their jitter
    return a


if __name__ == "__main__":
    inverse.resolve_args = at_centre  # bound by InversePolarPass.bind, after this
    runpy.run_path(str(Path(__file__).with_name("periphery_prefilter_probe.py")), run_name="__main__")
