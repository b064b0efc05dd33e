"""The trail a box leaves in the periphery, per frame (issue 31; tests/render/test_ghosting.py).

    PYTHONPATH=src python benchmarks/ghosting.py [--width 80] [--frames 16] [--lags 1 2 3] [--checker 24]

A white box sweeps across a dark wall at 18-42 deg eccentricity, still head and gaze
(tests/moving_box.py). For each clip, per frame: the mean |luminance - truth| (sRGB levels) over
the pixels the box last touched exactly `lag` frames before ("=lag"), and `lag` or more frames
before (">=lag"); the truth is a 1-spp no-TAA frame of the same pose. "floor": the same clip of
the wall alone over the >=lag pixels (a textured wall's own aliasing). CPU, seconds.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import moving_box as mb  # noqa: E402

CLIPS = ("accumulate", "display", "full")
NAMES = {"accumulate": "foveated 0.25 + accumulation", "display": "foveated 0.25 + display TAA",
         "full": "full + TAA"}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--width", type=int, default=80)
    p.add_argument("--frames", type=int, default=16)
    p.add_argument("--ratio", type=float, default=0.25)
    p.add_argument("--lags", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--checker", type=int, default=0, help="a checker of n x n cells on the wall (0: plain)")
    a = p.parse_args(argv)
    for clip in CLIPS:
        got, truth, wall, still = mb.render(clip, a.frames, a.width, a.ratio, checker=a.checker)
        print(f"\n{NAMES[clip]} ({a.width} px per eye, {a.frames} frames)")
        print("frame | " + " | ".join(f"={k} | >={k}" for k in a.lags) + f" | floor >={a.lags[-1]}")
        table = [mb.trails(got, truth, wall, still, k) for k in a.lags]
        for i in range(a.frames):
            cells = []
            for rows in table:
                exact, after, _, n, m = rows[i]
                cells += [f"{exact:5.1f}" if n else "    -", f"{after:5.1f}" if m else "    -"]
            floor = table[-1][i][2]
            print(f"{i:5d} | " + " | ".join(cells) + (f" | {floor:.2f}" if floor == floor else " |     -"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
