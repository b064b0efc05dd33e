"""What the command line and the viewer both build from parsed options: numbers, the scene, the
device, the Renderer, the gaze and the files a run must never overwrite.

Every function takes an `argparse.Namespace` (or anything with the same attributes) and raises
FovrayError, in one line naming the value, for what it cannot use. Nothing here imports the CLI.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from .errors import FovrayError, did_you_mean

SCENE_SUFFIXES = (".json", ".glb", ".gltf", ".obj", ".mtl", ".ply", ".bin", ".png", ".jpg", ".jpeg")
SHARED_SCENES = Path(__file__).resolve().parents[3] / "shared" / "scenes"  # ../shared/scenes beside the repo


# ---------------------------------------------------------------------------------------------
# The options every rendering command takes (render, bench, sweep, view, video)
# ---------------------------------------------------------------------------------------------

FOVEATION_OPTIONS = ("full", "ratio", "buffer", "alpha", "blur", "no_inset", "lens", "map", "shape", "filter")


def add_common_arguments(p) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true", help="print errors only (no notices, no summary line)")
    g.add_argument("-v", "--verbose", action="store_true", help="also print the details: MAR fit, per-pass times")


def add_frame_arguments(p, foveation=FOVEATION_OPTIONS) -> None:
    p.add_argument("scene", nargs="?", default=None,
                   help="scene file (.glb/.gltf/.obj/.ply/scene.json) or folder; default: the built-in room")
    p.add_argument("--width", type=int, help="per-eye width in pixels (with --preset: keeps its aspect)")
    p.add_argument("--height", type=int, help="per-eye height in pixels (with --preset: keeps its aspect)")
    p.add_argument("--preset", help="headset: quest2, quest3, index, pico4, varjo_xr4, visionpro_class, or a headset "
                                    ".json file (per-eye frusta, size, hidden area; see docs/headsets.md)")
    p.add_argument("--vfov", type=float, help="vertical field of view in degrees (default: the scene camera's)")
    p.add_argument("--ipd", type=float, help="interpupillary distance in metres (default: the headset's, else 0.063)")
    p.add_argument("--device", default="auto",
                   help="auto, cpu, cuda or cuda:N (default auto: the GPU if there is one, else the CPU)")
    p.add_argument("--bvh", default="auto", help="BVH builder: auto, sah, median, lbvh, cubql")
    p.add_argument("--tile", default="16x8",  # LaunchSettings.tile (tests/render/test_graph.py checks they agree)
                   help="thread tile WxH for tracing and shading, or 'none' for row order")
    p.add_argument("--camera", help="head pose 'x,y,z:x,y,z' (position:target); default the scene's camera")
    p.add_argument("--up", help="head up vector 'x,y,z' (with --camera)")
    p.add_argument("--spp", type=int, default=1,
                   help="samples per pixel, stratified and box-filtered: a supersampled ground truth (default 1)")
    p.add_argument("--shading", default="direct", choices=("direct", "path"),
                   help="direct: one Lambert term and shadow ray per light; path: the path tracer, linear HDR "
                        "radiance (docs/path_tracing.md) (default direct)")
    p.add_argument("--bounces", type=int,
                   help="path: indirect bounces after the primary hit, 0 = direct light only (default 2)")
    p.add_argument("--denoise", choices=("on", "off"),
                   help="path: temporal accumulation + a-trous denoiser in log-polar space (default on with "
                        "--shading path; off gives the raw samples)")
    p.add_argument("--denoise-buffer-iterations", type=int, metavar="N",
                   help="path, denoised, foveated: a-trous passes over the log-polar buffer, 1..8 (default: the "
                        "full frame's and the inset's 5; docs/path_tracing.md, \"Denoiser cost\")")
    p.add_argument("--edge-samples", default=0, metavar="K|KMIN-KMAX",
                   help="direct shading, foveated: the periphery's texels whose 3 x 3 neighbourhood spans an edge "
                        "average K fixed samples, their own included, 2..16, or KMIN-KMAX growing with the texel's "
                        "size in display pixels (docs/edge_samples.md); 0 = off (default)")
    p.add_argument("--edge-read", choices=("mean", "samples"), default="samples",
                   help="with --edge-samples: the display reads an edge texel's samples where they were taken "
                        "(default) or their mean at the texel's centre (docs/edge_samples.md)")
    f = p.add_argument_group("foveation")
    opts = {
        "full": lambda: f.add_argument("--full", action="store_true",
                                       help="no foveation: the full-resolution reference"),
        "ratio": lambda: f.add_argument("--ratio", type=float,
                                        help="ray budget: primary rays (inset + log-polar buffer) / the full frame's (the display's pixels less a headset's hidden area), "
                                             "0 < r <= 1 (default 0.25)"),
        "buffer": lambda: f.add_argument("--buffer", help="explicit log-polar buffer 'WxH' per eye (overrides --ratio)"),
        "alpha": lambda: f.add_argument("--alpha", default="mar",
                                        help="KFR kernel alpha >= 1, or 'mar' to fit it to acuity (default mar)"),
        "blur": lambda: f.add_argument("--blur", type=float, default=1.0,
                                       help="periphery blur sigma in texels at the edge, 0 = off (default 1)"),
        "no_inset": lambda: f.add_argument("--no-inset", action="store_true",
                                           help="trace every log-polar texel, also where they are denser than "
                                                "the display's pixels"),
        "lens": lambda: f.add_argument("--lens", default="none",
                                       help="barrel pre-distortion: none, cardboard-v1, dk1 or 'k1,k2'"),
        "map": lambda: f.add_argument("--map", default="annular", choices=("annular", "classic"),
                                      help="annular: the buffer covers only the periphery beyond the inset; "
                                           "classic: KFR's map from the gaze (default annular)"),
        "shape": lambda: f.add_argument("--shape", default="isotropic", choices=("isotropic", "display"),
                                        help="buffer shape: isotropic (square periphery texels) or the display's "
                                             "aspect (KFR's) (default isotropic)"),
        "filter": lambda: f.add_argument("--filter", default="bilinear", choices=("bilinear", "catmull-rom", "gaussian"),
                                         help="inverse-pass reconstruction of the buffer (default bilinear)"),
    }
    for name in foveation:
        opts[name]()
    g = p.add_argument_group("gaze")
    g.add_argument("--gaze", help="gaze 'x,y' normalised 0..1 within each eye (both eyes)")
    g.add_argument("--gaze-left", help="left eye's gaze 'x,y' normalised")
    g.add_argument("--gaze-right", help="right eye's gaze 'x,y' normalised")
    g.add_argument("--fixate", help="world point 'x,y,z' (or a scene gaze-target name) both eyes fixate")
    d = p.add_argument_group("display transform (the image only: AOVs and EXR stay linear)")
    d.add_argument("--tonemap", help="tone mapper: agx (default), pbr-neutral, aces, clip (none: the plain sRGB encode)")
    d.add_argument("--exposure", help="EV: a number (2**EV scales the linear colour; default 0), 'auto' (key 0.18 "
                   "over the frame's log-average luminance), auto+EV or auto-EV")
    add_common_arguments(p)


# ---------------------------------------------------------------------------------------------
# Numbers (the only place option text becomes numbers)
# ---------------------------------------------------------------------------------------------


def parse_floats(text: str, n: int, label: str) -> tuple[float, ...]:
    """'1,-2.5,3' -> (1.0, -2.5, 3.0): exactly n comma-separated finite numbers."""
    try:
        vals = tuple(float(x) for x in str(text).split(","))
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise FovrayError(f"{label} {text!r} is not usable: allowed {n} comma-separated finite numbers")
    return vals


def parse_size(text: str, label: str, allowed: str = "'WxH', e.g. 1024x1100") -> tuple[int, int]:
    """'WxH' -> (w, h), integers."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise FovrayError(f"{label} {text!r} is not usable: allowed {allowed}") from None
    return w, h


def parse_alpha(text: str) -> float | str:
    if text == "mar":
        return text
    try:
        return float(text)
    except ValueError:
        raise FovrayError(f"alpha {text!r} is not usable: allowed a number >= 1 or 'mar'") from None


def parse_tile(text: str) -> tuple[int, int]:
    return (0, 0) if text == "none" else parse_size(text, "tile", "'WxH' (e.g. 16x8) or 'none'")


def check_count(value: int, label: str, lo: int, hi: int, unit: str = "") -> int:
    if not lo <= value <= hi:
        raise FovrayError(f"{label} {value} is out of range: allowed {lo}..{hi}{unit}")
    return value


# ---------------------------------------------------------------------------------------------
# Scene, device, size
# ---------------------------------------------------------------------------------------------


def load_scene_from_options(args):
    """The scene named by `args.scene` (None: the built-in room). A missing path says where the
    shared scenes come from and that no argument renders the built-in room."""
    from .scene import load_scene

    if args.scene is not None and args.scene != "default" and not os.path.exists(args.scene):
        hint = ""
        if "shared" in Path(args.scene).parts:
            hint = (f"; the shared scenes live in ../shared/scenes beside the repository"
                    f"{'' if SHARED_SCENES.is_dir() else ' (absent here)'}, not in the repository itself")
        raise FovrayError(f"scene file not found: {args.scene}{hint}; `fovray render` with no scene renders "
                          "the built-in room")
    if args.scene is not None and os.path.exists(args.scene) and not (os.path.isfile(args.scene)
                                                                      or os.path.isdir(args.scene)):
        # a FIFO would block the loader forever, a device file would feed it without end
        raise FovrayError(f"scene {args.scene!r} is not usable: allowed a regular file or a folder")
    return load_scene(args.scene)


def check_preset(preset) -> None:
    """A preset name that is not one names the nearest that is (a path is the loader's to check)."""
    if not isinstance(preset, str) or os.sep in preset or preset.endswith(".json") or os.path.exists(preset):
        return
    from .display.headset_file import preset_names

    names = preset_names()
    if preset not in names:
        raise FovrayError(f"headset {preset!r} is not usable: allowed a preset ({', '.join(names)}) or a .json "
                          f"file{did_you_mean(preset, names)}")


def display_size(args, notice=sys.stderr) -> tuple[int | None, int | None, float | None]:
    """(width, height, vfov) for the Renderer. With a preset (a headset), one size option scales its
    render target keeping the aspect and every eye's field of view (and says so); both must match
    its aspect within a pixel."""
    width, height, vfov = args.width, args.height, args.vfov
    check_preset(args.preset)
    if args.preset is None or (width is None and height is None):
        return width, height, vfov
    from .display.headset_file import load_headset

    hs = load_headset(args.preset)
    w0, h0 = hs.left.width, hs.left.height
    if any(v is not None and v < 8 for v in (width, height)):
        return width, height, vfov  # the Renderer names the bad size
    if width is not None and height is not None:
        if abs(height - width * h0 / w0) > 1.0:
            raise FovrayError(f"size {width}x{height} is not usable with preset {hs.name}: allowed its aspect "
                              f"{w0}:{h0} within a pixel (e.g. {width}x{max(8, round(width * h0 / w0))}), "
                              "or one of --width/--height")
        return width, height, vfov
    if width is None:
        width = max(8, round(height * w0 / h0))
    else:
        height = max(8, round(width * h0 / w0))
    if notice is not None:
        print(preset_size_message(hs.name, width, height), file=notice)
    return width, height, vfov


def preset_size_message(name: str, width: int, height: int) -> str:
    return f"fovray: preset {name} at {width}x{height} per eye: its aspect and each eye's field of view kept"


def preset_size_notice(args, notice=sys.stderr) -> None:
    """display_size's notice, said once every setting is checked (a bad one is the only line)."""
    if notice is not None and args.preset is not None and (args.width is None) != (args.height is None):
        width, height, _ = display_size(args, None)
        from .display.headset_file import load_headset

        print(preset_size_message(load_headset(args.preset).name, width, height), file=notice)


# ---------------------------------------------------------------------------------------------
# Foveation, head, gaze, Renderer
# ---------------------------------------------------------------------------------------------


def foveation_from_options(args):
    from .render import Foveation

    lens = args.lens
    if "," in lens:
        lens = parse_floats(lens, 2, "lens")
    buffer = parse_size(args.buffer, "buffer") if getattr(args, "buffer", None) is not None else None
    ratio = getattr(args, "ratio", None)
    return Foveation(enabled=not getattr(args, "full", False), ratio=0.25 if ratio is None else ratio,
                     alpha=parse_alpha(getattr(args, "alpha", "mar")), blur=args.blur, lens=lens, buffer=buffer,
                     inset=not args.no_inset, map=getattr(args, "map", "annular"),
                     shape=getattr(args, "shape", "isotropic"), filter=getattr(args, "filter", "bilinear"))


def camera_from_options(args) -> tuple | None:
    """(position, target, up or None) of --camera and --up, or None without --camera."""
    if args.camera is None:
        if args.up is not None:
            raise FovrayError(f"up {args.up!r} is not usable alone: allowed only with --camera x,y,z:x,y,z")
        return None
    try:
        pos, tgt = args.camera.split(":")
    except ValueError:
        raise FovrayError(f"camera {args.camera!r} is not usable: allowed 'x,y,z:x,y,z' (position:target)") from None
    up = parse_floats(args.up, 3, "up") if args.up is not None else None
    return parse_floats(pos, 3, "camera position"), parse_floats(tgt, 3, "camera target"), up


def head_from_options(args, default_head):
    """The head pose of --camera (and --up), or `default_head` (the scene's camera) without one."""
    import numpy as np

    from .display.camera import HeadPose

    cam = camera_from_options(args)
    if cam is None:
        return default_head
    pos, tgt, up = cam
    if up is None:
        up = default_head.up if default_head is not None else (0, 1, 0)
    return HeadPose(np.array(pos), np.array(tgt), np.asarray(up, float))


def gaze_from_options(args, scene):
    """-> (gaze, fixate) for Renderer.render; --fixate excludes the --gaze options."""
    if args.fixate is not None:
        given = [f"--{n.replace('_', '-')}" for n in ("gaze", "gaze_left", "gaze_right")
                 if getattr(args, n, None) is not None]
        if given:
            raise FovrayError(f"fixate {args.fixate!r} is not usable with {', '.join(given)}: allowed one of "
                              "--fixate or the --gaze options")
        names = {t.name: t.position for t in scene.gaze_targets}
        if args.fixate in names:
            return None, names[args.fixate]
        if not any(c.isdigit() for c in args.fixate):
            allowed = ", ".join(names) or "none in this scene"
            raise FovrayError(f"fixate target {args.fixate!r} is unknown: allowed 'x,y,z' or a gaze target ({allowed})"
                              + did_you_mean(args.fixate, names))
        return None, parse_floats(args.fixate, 3, "fixate")
    left, right = getattr(args, "gaze_left", None), getattr(args, "gaze_right", None)
    if left is not None or right is not None:
        both = parse_floats(args.gaze, 2, "gaze") if args.gaze is not None else (0.5, 0.5)
        left = parse_floats(left, 2, "gaze-left") if left is not None else both
        right = parse_floats(right, 2, "gaze-right") if right is not None else both
        return (left, right), None
    if args.gaze is not None:
        return parse_floats(args.gaze, 2, "gaze"), None
    return None, None


def check_gaze_sources(args) -> None:
    """A clip's gaze has one source: --gaze-trace, --saccades, --fixate or --gaze (with
    --gaze-left/--gaze-right). Checked before the scene loads."""
    path_option(getattr(args, "gaze_trace", None), "--gaze-trace")
    given = [flag for flag, on in (("--gaze-trace", getattr(args, "gaze_trace", None) is not None),
                                   ("--saccades", getattr(args, "saccades", None) is not None),
                                   ("--fixate", getattr(args, "fixate", None) is not None),
                                   ("--gaze", any(getattr(args, k, None) is not None
                                                  for k in ("gaze", "gaze_left", "gaze_right"))))
             if on]
    if len(given) > 1:
        raise FovrayError(f"gaze sources {' and '.join(given)} are not usable together: allowed one of "
                          "--gaze-trace, --saccades, --fixate or --gaze (with --gaze-left/--gaze-right)")
    seed = getattr(args, "saccades", None)
    if seed is not None and not 0 <= seed < 2**63:
        raise FovrayError(f"saccades seed {seed} is out of range: allowed 0..2**63-1")


def gaze_source(args, scene, renderer, seconds: float, trace=None):
    """The gaze over a clip of `seconds` (what `fovray video` and `fovray sweep --motion` render):
    --gaze-trace (`trace` when already read), --saccades, --fixate (a gaze-target name or x,y,z) or
    --gaze (--gaze-left/--gaze-right); the eyes' lens centres when none is given."""
    from .motion import FixedGaze, Fixation, read_trace, saccade_trace

    check_gaze_sources(args)
    if trace is None and getattr(args, "gaze_trace", None) is not None:
        trace = read_trace(args.gaze_trace)
    if trace is not None:
        return trace
    if getattr(args, "saccades", None) is not None:
        return saccade_trace(args.saccades, seconds, vfov_deg=renderer.vfov_deg, width=renderer.width,
                             height=renderer.height)
    gaze, fixate = gaze_from_options(args, scene)
    return Fixation(fixate, args.fixate) if fixate is not None else FixedGaze(gaze)


def denoise_from_options(args) -> bool | None:
    """--denoise on|off -> the Renderer's denoise (None: its default, on with path shading only)."""
    d = getattr(args, "denoise", None)
    if d == "on" and getattr(args, "shading", "direct") != "path":
        raise FovrayError("--denoise on is not usable with --shading direct: allowed with --shading path "
                          "(direct shading has no noise to remove)")
    return None if d is None else d == "on"


def denoise_settings_from_options(args):
    """--denoise-buffer-iterations N -> the Renderer's denoise_settings (None: its defaults)."""
    from .render.denoise import DenoiseSettings, check_passes

    n = getattr(args, "denoise_buffer_iterations", None)
    if n is None:
        return None
    if getattr(args, "shading", "direct") != "path" or getattr(args, "denoise", None) == "off":
        raise FovrayError(f"--denoise-buffer-iterations {n} is not usable without the denoiser: allowed with "
                          "--shading path (and --denoise on, its default there)")
    check_passes(n, "--denoise-buffer-iterations")  # the flag's name in the line, not the field's
    return DenoiseSettings(buffer_iterations=n)


def edge_samples_from_options(args) -> int | tuple[int, int]:
    """--edge-samples K or KMIN-KMAX -> the Renderer's edge_samples (settings.edge_samples_of checks the numbers)."""
    from .render.settings import MAX_EDGE_SAMPLES, edge_samples_of

    v = str(getattr(args, "edge_samples", "0")).strip()
    lo, dash, hi = v.partition("-")
    if lo.isdigit() and (not dash or hi.isdigit()):
        k = (int(lo), int(hi)) if dash else int(lo)
        try:
            return edge_samples_of(k)
        except FovrayError:
            pass
    raise FovrayError(f"--edge-samples {v!r} is not usable: allowed K (0 or 1: off, 2..{MAX_EDGE_SAMPLES}) or a "
                      f"range KMIN-KMAX with 2 <= KMIN <= KMAX <= {MAX_EDGE_SAMPLES}")


def bounces_from_options(args) -> int:
    """--bounces N -> the path tracer's bounces (default 2); with --shading direct it would be ignored."""
    b = getattr(args, "bounces", None)
    if b is not None and getattr(args, "shading", "direct") != "path":
        raise FovrayError(f"--bounces {b} is not usable with --shading direct: allowed with --shading path "
                          "(direct shading traces no bounces)")
    return 2 if b is None else b


def display_from_options(args):
    """--tonemap and --exposure -> a DisplaySettings (one line naming a bad value)."""
    from .display.transform import parse_display_options

    return parse_display_options(getattr(args, "tonemap", None), getattr(args, "exposure", None))


def renderer_from_options(args, scene=None, notice=sys.stderr):
    """A Renderer from the frame options (`fovray render`'s), on `scene` (default: load args.scene).
    The Renderer resolves args.device after checking every other setting and before the upload, so
    a bad value is one line and a missing GPU fails early."""
    from .render import Renderer

    camera_from_options(args)  # bad --camera / --up: fail before any device work
    scene = load_scene_from_options(args) if scene is None else scene
    width, height, vfov = display_size(args, None)  # its notice after the Renderer has checked the rest
    taa, spp = getattr(args, "taa", "off") == "on", getattr(args, "spp", 1)
    if taa and spp != 1:  # the Renderer refuses the pair too; here the message can name the flags
        raise FovrayError(f"spp {spp} is not usable with TAA (on by default in `fovray video`): allowed --spp 1, "
                          "or --taa off for a supersampled clip")
    r = Renderer(scene, width=width, height=height, preset=args.preset, vfov_deg=vfov, ipd=args.ipd,
                 device=args.device, bvh=args.bvh, foveation=foveation_from_options(args), tile=parse_tile(args.tile),
                 taa=taa, spp=spp, display=display_from_options(args), notice=notice,
                 shading=getattr(args, "shading", "direct"), bounces=bounces_from_options(args),
                 denoise=denoise_from_options(args), edge_samples=edge_samples_from_options(args),
                 edge_read=getattr(args, "edge_read", "samples"), denoise_settings=denoise_settings_from_options(args))
    preset_size_notice(args, notice)
    head = head_from_options(args, r.head)
    if head is not r.head:
        r.set_head(head)
    return r


# ---------------------------------------------------------------------------------------------
# Inputs a run must never overwrite
# ---------------------------------------------------------------------------------------------


# options that name a file the run reads (each may also name a built-in: counted only where such
# a file exists, which protects a file that happens to share a built-in's name, harmlessly)
INPUT_FILE_OPTIONS = ("preset", "gaze_trace", "motion", "path")


def protected_inputs(scene, args=None, extra=()) -> tuple[str, ...]:
    """Every file the run read: the scene's own files (`Scene.input_files` where the loader lists
    them), the files in its folder and that folder's sub-folders that look like scene parts
    (textures sit in `textures/`), the files `args` names (INPUT_FILE_OPTIONS: a headset preset,
    gaze trace, head path) and `extra`."""
    paths = [str(p) for p in getattr(scene, "input_files", ()) or ()]
    if scene.path:
        here = Path(scene.path)
        paths.append(str(here))
        folder = here if here.is_dir() else here.parent
        for p in folder.iterdir():
            if p.is_dir():
                paths += [str(q) for q in p.iterdir() if q.suffix.lower() in SCENE_SUFFIXES]
            elif here.is_dir() or p.suffix.lower() in SCENE_SUFFIXES:
                paths.append(str(p))
    named = (getattr(args, k, None) for k in INPUT_FILE_OPTIONS) if args is not None else ()
    paths += [v for v in named if isinstance(v, str) and v and os.path.lexists(v)]
    paths += [str(p) for p in extra if p]
    return tuple(dict.fromkeys(paths))


def _identity(path) -> tuple:
    p = Path(path)
    try:
        st = p.stat()
        inode = (st.st_dev, st.st_ino)
    except OSError:
        inode = None
    return p.resolve(), inode


def check_not_input(outputs, protect, flag: str = "--out") -> None:
    """FovrayError if an output is one of the inputs, by resolved path or by inode (hard links), or
    cannot be a file (a folder, a name too long): outputs are checked as a set before any is written."""
    from .outputs import check_output_files

    outputs = list(outputs)
    check_output_files(outputs, flag)
    resolved, inodes = set(), set()
    for p in protect:
        r, i = _identity(p)
        resolved.add(r)
        if i is not None:
            inodes.add(i)
    for out in outputs:
        r, i = _identity(out)
        if r in resolved or (i is not None and i in inodes):
            raise FovrayError(f"output {str(out)!r} would overwrite an input file: choose another {flag}")


def path_option(value, flag: str):
    """A path option's value; an empty one (which Path reads as '.', the working folder) is refused."""
    if value is not None and not str(value).strip():
        raise FovrayError(f"{flag} {str(value)!r} is empty: allowed a path")
    return value


def check_writable_file(path, flag: str = "--out") -> Path:
    """The folder of an output file exists, is a folder and can be written; the path itself is not
    a folder. Checked before any work."""
    from .outputs import NAME_MAX, check_output_files

    path_option(path, flag)
    p = Path(path)
    if len(os.fsencode(p.name)) <= NAME_MAX and p.is_dir():  # a longer name cannot be stat'ed
        raise FovrayError(f"{flag} {str(p)!r} is a folder: allowed a file name, e.g. {str(p / 'out.png')!r}")
    check_output_files([p], flag)
    parent = p.parent
    for up in (parent, *parent.parents):
        if up.exists():
            if not up.is_dir():
                raise FovrayError(f"{flag} {str(p)!r} is not usable: {str(up)!r} is a file, not a folder")
            break
    if not parent.exists():
        raise FovrayError(f"output folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise FovrayError(f"output folder {str(parent)!r} is not writable")
    probe_folder(parent, p, flag)
    return p


def probe_folder(folder: Path, path, flag: str = "--out") -> None:
    """Create and remove a file in `folder`: what access() cannot see (a read-only or virtual file
    system such as /sys, seen by root) fails here, naming the user's path, before any work."""
    import tempfile

    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".fovray-probe.", suffix=".tmp")
    except OSError as exc:
        raise FovrayError(f"{flag} {str(path)!r} is not usable: its folder {str(folder)!r} cannot be written "
                          f"({exc.strerror or exc}): allowed a writable folder") from None
    os.close(fd)
    os.unlink(tmp)


def import_libraries() -> None:
    """Import the heavy libraries with SIGINT held back: a Ctrl-C that lands while some of their
    native start-up code runs (scipy's under trimesh, torch's) is otherwise lost. It arrives, as
    KeyboardInterrupt, when they are in."""
    from .interrupts import held

    with held():
        import numpy  # noqa: F401
        import trimesh  # noqa: F401
        import warp  # noqa: F401
