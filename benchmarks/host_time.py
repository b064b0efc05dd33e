"""The host's share of a frame: what `Renderer.render` costs in Python with the kernels left out,
for a still head and gaze against a moving one (the `pan` path and a saccade trace).

    PYTHONPATH=src python benchmarks/host_time.py SCENE [--preset quest3] [--ratio 0.1] [--frames 200]

On a card a frame is only as fast as the slower of the two: where the kernels take less than the
host's work (a moving gaze at ratio 0.1: run 16), the host sets the pace. Prints the median ms a
frame for each case. Every pose is new to the renderer (its caches hold the last head and gaze),
so the moving figures are what a headset's ever-changing pose costs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from timing import motion_poses  # noqa: E402

from fovray.render import Foveation, Renderer  # noqa: E402
from fovray.scene import load_scene  # noqa: E402


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="host_time.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--preset", default="quest3")
    ap.add_argument("--ratio", type=float, default=0.1)
    ap.add_argument("--frames", type=int, default=200)
    a = ap.parse_args(argv)
    r = Renderer(load_scene(a.scene), preset=a.preset, device="cpu", notice=None, foveation=Foveation(ratio=a.ratio))
    r.runner.run = lambda *args, **kw: None  # the frame's launches: only the host's work is timed
    cases = {"still": (False, False), "moving head and gaze": (True, True), "moving head": (True, False),
             "moving gaze": (False, True)}
    for k, (name, (head, gaze)) in enumerate(cases.items()):
        # each case its own stretch of the path and trace: a pose seen before would hit the caches
        heads, gazes = motion_poses(r, a.frames, start=k * a.frames)
        dt = []
        for i in range(a.frames):
            t0 = time.perf_counter()
            r.render(head=heads[i] if head else None, gaze=gazes[i] if gaze else None)
            dt.append(time.perf_counter() - t0)
        print(f"{name:<22} {statistics.median(dt) * 1e3:.3f} ms a frame (median of {a.frames})", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
