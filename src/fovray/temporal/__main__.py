"""`python -m fovray.temporal SCENE --motion pan ...`: the motion sweep until `fovray sweep --motion`
calls it. Writes OUT (motion_sweep.csv/.json and plots) and prints the table."""

from __future__ import annotations

import argparse
import sys

from ..errors import FovrayError


def _parser() -> argparse.ArgumentParser:
    from .options import add_motion_arguments

    p = argparse.ArgumentParser(prog="python -m fovray.temporal", description=__doc__)
    p.add_argument("scene", help="scene file or folder")
    p.add_argument("--preset", help="headset preset name or headset .json (docs/headsets.md)")
    p.add_argument("--width", type=int, help="per-eye width in pixels")
    p.add_argument("--height", type=int, help="per-eye height in pixels")
    p.add_argument("--device", default="auto", help="auto, cpu, cuda or cuda:N")
    p.add_argument("--ratios", default="0.5,0.25,0.1", help="comma-separated ratios (default 0.5,0.25,0.1)")
    p.add_argument("--fixate", help="gaze-target name or world point 'x,y,z' both eyes fixate")
    p.add_argument("--gaze", help="gaze 'x,y' normalised (both eyes)")
    p.add_argument("--fovea-deg", type=float, default=5.0, help="fovea radius for the fovea PSNR (default 5)")
    p.add_argument("--out", default="motion_sweep", help="output folder (default ./motion_sweep)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_motion_arguments(p)
    p.set_defaults(motion="pan")
    return p


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        from ..options import protected_inputs
        from ..render.renderer import Renderer
        from ..scene import load_scene
        from .options import check_motion_args, parse_ratios
        from . import check_motion_out, format_table, motion_sweep_from_args, write_motion_sweep

        ratios = parse_ratios(args.ratios)
        check_motion_args(args)
        check_motion_out(args.motion_out or args.out)  # a bad folder fails before the scene loads
        scene = load_scene(args.scene)
        protect = protected_inputs(scene, args)  # the scene's, the preset's, the gaze trace's and the path's files
        out = check_motion_out(args.motion_out or args.out, protect)
        r = Renderer(scene, preset=args.preset, width=args.width, height=args.height, device=args.device)
        result = motion_sweep_from_args(args, scene, r, ratios, progress=not args.no_progress)
        paths = write_motion_sweep(result, out, protect=protect)
    except FovrayError as exc:
        print(f"fovray: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fovray: interrupted: no motion sweep written", file=sys.stderr)
        return 130
    print(format_table(result))
    print(f"fovray: wrote {', '.join(str(p) for p in paths)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
