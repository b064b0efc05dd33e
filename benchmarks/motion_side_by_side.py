"""The README's motion figure: one eye along a head path, three panels side by side: the
full-resolution 1-spp frame, the foveated frame, and the foveated frame with TAA.

    PYTHONPATH=src python benchmarks/motion_side_by_side.py SCENE --preset quest3 --width 516 \
        --fixate red_vase_top --frames 90 --fps 90 --play-fps 30 --out docs/images/motion_side_by_side.mp4

Frame i is at t = i / fps along the path; the file plays at --play-fps (slower than --fps shows the
flicker a headset's 90 Hz would). Each panel renders its own clip from frame 0 (TAA's warm-up shows).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from fovray.errors import FovrayError
from fovray.motion import FixedGaze, Fixation, load_path
from fovray.render.plan import Foveation
from fovray.render.renderer import Renderer
from fovray.scene import load_scene
from fovray.commands.video import Encoder, require_encoder


def _label(image: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    im = Image.fromarray(image)
    d = ImageDraw.Draw(im)
    d.rectangle((0, 0, 8 + 7 * len(text), 16), fill=(0, 0, 0))
    d.text((4, 2), text, fill=(255, 255, 255))
    return np.asarray(im)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene")
    p.add_argument("--preset", default="quest3")
    p.add_argument("--width", type=int, default=516)
    p.add_argument("--device", default="auto")
    p.add_argument("--path", default="pan")
    p.add_argument("--fixate", help="a gaze-target name (default: the lens centres)")
    p.add_argument("--ratio", type=float, default=0.25)
    p.add_argument("--frames", type=int, default=90)
    p.add_argument("--fps", type=float, default=90.0)
    p.add_argument("--play-fps", type=float, default=30.0)
    p.add_argument("--crf", type=int, default=26)
    p.add_argument("--out", default="docs/images/motion_side_by_side.mp4")
    a = p.parse_args(argv)
    try:
        require_encoder()
        scene = load_scene(a.scene)
        r = Renderer(scene, preset=a.preset, width=a.width, device=a.device, notice=None)
        path = load_path(a.path, r.head)
        gaze = Fixation.on_target(scene, a.fixate) if a.fixate else FixedGaze(None)
        times = np.arange(a.frames) / a.fps
        panels = []
        for label, fov, taa in (("full, 1 spp", dataclasses.replace(r.foveation, enabled=False), False),
                                (f"foveated {a.ratio:g}", Foveation(ratio=a.ratio), False),
                                (f"foveated {a.ratio:g} + TAA", Foveation(ratio=a.ratio), True)):
            with r.settings(foveation=fov, taa=taa, spp=1):
                frames = [r.render(head=path.at(t), **gaze.render_kwargs(t)).image[:, : r.width] for t in times]
            panels.append([_label(f, label) for f in frames])
            print(f"rendered {label}", file=sys.stderr)
        enc = Encoder(Path(a.out), a.play_fps, a.crf)
        try:
            for i in range(a.frames):
                enc.append(np.ascontiguousarray(np.concatenate([pn[i] for pn in panels], axis=1)))
            enc.commit()
        except BaseException:
            enc.discard()
            raise
    except FovrayError as exc:
        print(f"fovray: {exc}", file=sys.stderr)
        return 2
    size = Path(a.out).stat().st_size
    print(f"wrote {a.out}: {a.frames} frames, {3 * r.width}x{r.height}, {size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
