"""The periphery-in-motion figure (docs/motion/, issue 31): one eye along a head path, three
panels side by side, each a TAA clip from frame 0 (the warm-up shows): full resolution + TAA,
foveated with the display-space TAA alone (`TaaSettings(accumulate=False)`), and foveated with the
log-polar buffer accumulation (today's default). Plus one PNG contact frame.

    PYTHONPATH=src python benchmarks/motion_side_by_side.py ../shared/scenes/grey_white_room_wig42 \
        --width 160 --frames 48 --out docs/motion/side_by_side.mp4 --png docs/motion/side_by_side.png

Frame i is at t = i / fps along the path; the file plays at --play-fps (slower than --fps shows the
crawl a headset's 90 Hz would). Every clip goes through motion/clip.py's render_clip.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from fovray.commands.video import Encoder, require_encoder
from fovray.errors import FovrayError
from fovray.motion import FixedGaze, Fixation, load_path, render_clip

from fovray.outputs import png_bytes, write_atomic
from fovray.render.renderer import Renderer
from fovray.render.taa import TaaSettings
from fovray.scene import load_scene


def _label(image: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    im = Image.fromarray(np.ascontiguousarray(image[..., :3]))
    d = ImageDraw.Draw(im)
    d.rectangle((0, 0, 6 + 6 * len(text), 12), fill=(0, 0, 0))
    d.text((3, 0), text, fill=(255, 255, 255))
    return np.asarray(im)


def panels(ratio: float):
    """(label, foveated, TaaSettings) of the three panels."""
    return (("full + TAA", False, TaaSettings()),
            (f"{ratio:g}, display TAA", True, TaaSettings(accumulate=False)),
            (f"{ratio:g}, accumulation", True, TaaSettings()))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene")
    p.add_argument("--preset", default="quest3")
    p.add_argument("--width", type=int, default=160)
    p.add_argument("--device", default="auto")
    p.add_argument("--path", default="pan")
    p.add_argument("--fixate", help="a gaze-target name (default: the lens centres)")
    p.add_argument("--ratio", type=float, default=0.25)
    p.add_argument("--frames", type=int, default=48)
    p.add_argument("--fps", type=float, default=90.0)
    p.add_argument("--play-fps", type=float, default=24.0)
    p.add_argument("--crf", type=int, default=23)
    p.add_argument("--out", default="docs/motion/side_by_side.mp4")
    p.add_argument("--png", help="also write this frame of the three panels as a PNG (the README's)")
    p.add_argument("--png-frame", type=int, help="which frame (default: the middle one)")
    a = p.parse_args(argv)
    try:
        require_encoder()
        scene = load_scene(a.scene)
        times = np.arange(a.frames) / a.fps
        out = []
        for label, foveated, ts in panels(a.ratio):
            r = Renderer(scene, preset=a.preset, width=a.width, device=a.device, notice=None, taa_settings=ts)
            fov = dataclasses.replace(r.foveation, enabled=foveated, ratio=a.ratio)
            path = load_path(a.path, r.head, scene.diagonal)
            gaze = Fixation.on_target(scene, a.fixate) if a.fixate else FixedGaze(None)
            frames = []
            render_clip(r, path, gaze, times, {"foveation": fov, "taa": True, "spp": 1},
                        lambda i, f, image, ms: frames.append(_label(np.array(image[:, : r.width]), label)))
            out.append(frames)
            print(f"rendered {label}", file=sys.stderr)
        strip = [np.ascontiguousarray(np.concatenate([pn[i] for pn in out], axis=1)) for i in range(a.frames)]
        enc = Encoder(Path(a.out), a.play_fps, a.crf)
        try:
            for im in strip:
                enc.append(im)
            enc.commit()
        except BaseException:
            enc.discard()
            raise
        if a.png:
            write_atomic(Path(a.png), png_bytes(strip[a.frames // 2 if a.png_frame is None else a.png_frame]))
    except FovrayError as exc:
        print(f"fovray: {exc}", file=sys.stderr)
        return 2
    size = Path(a.out).stat().st_size
    print(f"wrote {a.out}: {a.frames} frames, {strip[0].shape[1]}x{strip[0].shape[0]}, {size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
