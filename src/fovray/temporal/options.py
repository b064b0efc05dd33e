"""Command-line options of the motion sweep: `add_motion_arguments(parser)` for `fovray sweep --motion`
(the sweep parser already has --ratios, --out, --fixate, --gaze, --fovea-deg and --no-progress,
which these read too) and the gaze source and clip they describe."""

from __future__ import annotations

import argparse

from ..errors import FovrayError
from ..options import gaze_source
from .motion_sweep import EYES


# the motion sweep's own options and their defaults: without --motion, one set otherwise is refused
MOTION_ONLY = {"gaze_trace": None, "saccades": None, "motion_frames": None, "fps": 90.0, "gt_spp": 16,
               "jod_eyes": "left,right", "motion_out": None}


def check_no_motion_options(args) -> None:
    """`fovray sweep` without --motion sweeps still frames: a motion option would be ignored."""
    given = [k for k, default in MOTION_ONLY.items() if getattr(args, k, default) != default]
    if given:
        flag = "--" + given[0].replace("_", "-")
        raise FovrayError(f"{flag} {getattr(args, given[0])!r} is not usable without --motion: allowed with "
                          "--motion PATH (a motion sweep), or left out")


def add_motion_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("motion (temporal quality)")
    g.add_argument("--motion", metavar="PATH",
                   help="render clips along this head path (still, pan, orbit, walk or a JSON file) against a "
                        "supersampled ground-truth clip: temporal error, JOD, TAA on/off")
    g.add_argument("--gaze-trace", help="gaze over time: CSV 't,x,y' or 't,xl,yl,xr,yr'")
    g.add_argument("--saccades", type=int, metavar="SEED", help="a synthetic saccade trace from this seed")
    g.add_argument("--motion-frames", type=int, metavar="N",
                   help="frames per clip (default: the path's duration at --fps)")
    g.add_argument("--fps", type=float, default=MOTION_ONLY["fps"], help="frames per second of the clips (default 90)")
    g.add_argument("--gt-spp", type=int, default=MOTION_ONLY["gt_spp"], help="samples per pixel of the ground truth (default 16)")
    g.add_argument("--jod-eyes", default=MOTION_ONLY["jod_eyes"],
                   help="eyes FovVideoVDP rates, 'left,right', 'left', 'right' or 'none' (default both)")
    g.add_argument("--motion-out", metavar="DIR",
                   help="folder for motion_sweep.csv/.json and plots (default OUT/motion)")


def parse_ratios(text: str) -> list[float]:
    """'0.5,0.25,0.1' -> [0.5, 0.25, 0.1]: each 0 < ratio <= 1, no duplicates."""
    from ..foveation import check_ratio

    out = []
    for t in text.split(","):
        try:
            v = float(t)
            check_ratio(v)
        except (ValueError, FovrayError):
            raise FovrayError(f"ratio {t.strip()!r} in --ratios is not usable: allowed 0 < ratio <= 1") from None
        if v in out:
            raise FovrayError(f"ratio {t.strip()!r} appears twice in --ratios: give each value once")
        out.append(v)
    return out


def parse_jod_eyes(text: str) -> tuple[str, ...]:
    if text.strip().lower() == "none":
        return ()
    eyes = tuple(t.strip().lower() for t in text.split(","))
    if not eyes or any(e not in EYES for e in eyes) or len(set(eyes)) != len(eyes):
        raise FovrayError(f"--jod-eyes {text!r} is not usable: allowed left, right, left,right or none")
    return eyes


def gaze_label(args) -> str:
    for flag, attr in (("trace", "gaze_trace"), ("saccades", "saccades"), ("fixate", "fixate"), ("gaze", "gaze")):
        v = getattr(args, attr, None)
        if v is not None and v != "":
            return f"{flag} {v}"
    return "lens centres"


def head_path(args, scene, renderer):
    """The --motion head path (a built-in one relative to the renderer's head pose)."""
    from ..motion import load_path

    return load_path(args.motion, renderer.head, scene.diagonal)


def clip_frames(args, path) -> int:
    """Frames per clip: --motion-frames, else the path's duration at --fps (at least 2)."""
    from .motion_sweep import clip_length

    return clip_length(path, float(args.fps), args.motion_frames)


def check_motion_args(args) -> None:
    """The motion sweep's own options, checked before the renderer is made (and so before the
    device notice): a bad value is one line."""
    from .motion_sweep import check_motion_settings

    check_motion_settings(args.motion_frames, float(args.fps), args.gt_spp, float(getattr(args, "fovea_deg", 5.0)),
                          parse_jod_eyes(args.jod_eyes))


def motion_sweep_from_args(args, scene, renderer, ratios, progress: bool = False) -> dict:
    """The sweep `fovray sweep --motion PATH ...` asks for (call write_motion_sweep on the result);
    progress: a bar over every clip's frames (tqdm, where installed)."""
    path = head_path(args, scene, renderer)
    fps = float(args.fps)
    n = args.motion_frames
    seconds = (n / fps) if n else path.duration
    gaze = gaze_source(args, scene, renderer, seconds)
    from ..progress import Progress
    from .motion_sweep import motion_settings, run_motion_sweep

    bar = Progress(clip_frames(args, path) * (1 + len(motion_settings(ratios))), "motion sweep", "frame",
                   enabled=bool(progress), plain=False)
    try:
        return run_motion_sweep(renderer, path, gaze, ratios=ratios, frames=n, fps=fps, gt_spp=args.gt_spp,
                                fovea_deg=float(getattr(args, "fovea_deg", 5.0)),
                                jod_eyes=parse_jod_eyes(args.jod_eyes), progress=bar.step,
                                header={"scene": scene.name, "path": args.motion, "gaze": gaze_label(args)})
    finally:
        bar.close()
