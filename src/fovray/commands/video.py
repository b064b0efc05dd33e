"""`fovray video`: render a clip along a head path with a gaze over time, encode it as H.264 MP4.

Frame i is at t = i / fps: the head is `path.at(t)`, the gaze the source's at t (a trace, a
synthetic saccade trace, a fixed gaze or a fixation point the renderer projects each frame).
Beside clip.mp4 goes clip.jsonl, one JSON line per frame (t, head pose, gaze in display pixels per
eye, rays, ms, and Frame.taa: what TAA did); --reference renders the same clip at full resolution
(clip.full.mp4 and clip.full.jsonl); --frames-dir also writes every frame as PNG (frame_0000.png,
full_0000.png).

Everything that can be checked is checked before the first frame (outputs, the path, the gaze
source at every frame); the clips are encoded into temporary files beside their targets and
renamed only when every clip is complete, so an error or Ctrl-C leaves no partial MP4.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import secrets
import sys
from pathlib import Path

import numpy as np

from .. import options
from ..errors import FovrayError

MAX_FRAMES = 100000
VIDEO_EXTRA = "pip install 'fovray[video]'"


def add_parser(sub) -> argparse.ArgumentParser:
    v = sub.add_parser(
        "video", help="render a clip along a head path with a gaze over time (H.264 MP4 + JSONL sidecar)",
        description="Render frames at t = i / fps along a head path (built-in, relative to the scene camera, "
                    "or a JSON keyframe file) with a gaze trace, synthetic saccades, a fixed gaze or a fixation "
                    f"point, and encode them as H.264 MP4. Needs imageio and imageio-ffmpeg ({VIDEO_EXTRA}).")
    options.add_frame_arguments(v)
    v.add_argument("--taa", choices=("on", "off"), default="on",
                   help="temporal anti-aliasing (jittered samples, reprojected history): on by default in motion")
    g = v.add_argument_group("motion")
    g.add_argument("--path", default="still",
                   help="head path: still, pan, orbit, walk (2 s each, relative to the scene camera) or a JSON file "
                        "{\"keys\": [{t, position, target, up}, ...]} (default still)")
    g.add_argument("--gaze-trace", help="gaze over time: CSV 't,x,y' or 't,xl,yl,xr,yr' (what `fovray view "
                                        "--record-gaze` writes), seconds and normalised gaze")
    g.add_argument("--saccades", type=int, metavar="SEED",
                   help="synthetic gaze: fixations of 200-400 ms and saccades up to 300 deg/s, from this seed")
    g.add_argument("--frames", type=int, help="frames to render (default: the path's or trace's duration at --fps)")
    g.add_argument("--fps", type=float, default=90.0, help="frames per second of the clip's time and file (default 90)")
    g.add_argument("--out", default="clip.mp4", help="output MP4 (default clip.mp4); clip.jsonl beside it")
    g.add_argument("--frames-dir", help="also write every frame as PNG into this existing folder")
    g.add_argument("--reference", action="store_true",
                   help="also render the full-resolution clip with the same path and gaze (clip.full.mp4)")
    g.add_argument("--crf", type=int, default=18, help="H.264 constant rate factor, 0 (lossless) .. 51 (default 18)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    return v


# ---- checks before any work -------------------------------------------------------------------


@dataclasses.dataclass
class Clip:
    """One clip's outputs."""

    foveated: bool
    mp4: Path
    jsonl: Path
    png_prefix: str


def plan_outputs(out: str, reference: bool, frames_dir: str | None) -> list[Clip]:
    p = Path(out)
    if p.suffix.lower() != ".mp4":
        raise FovrayError(f"output {out!r} is not usable: allowed a name ending in .mp4")
    stem = p.with_suffix("")
    clips = [Clip(True, p, stem.with_suffix(".jsonl"), "frame_")]
    if reference:
        clips.append(Clip(False, Path(f"{stem}.full.mp4"), Path(f"{stem}.full.jsonl"), "full_"))
    if not p.parent.is_dir():
        raise FovrayError(f"output folder {str(p.parent)!r} does not exist: allowed an existing folder")
    for c in clips:
        for f in (c.mp4, c.jsonl):
            if f.is_dir():
                raise FovrayError(f"output {str(f)!r} is a folder: allowed a file name")
    options.path_option(frames_dir, "--frames-dir")
    if frames_dir is not None and not Path(frames_dir).is_dir():
        raise FovrayError(f"frames folder {frames_dir!r} does not exist: allowed an existing folder")
    options.probe_folder(p.parent, out)
    if frames_dir is not None:
        options.probe_folder(Path(frames_dir), frames_dir, "--frames-dir")
    return clips


def frame_pngs(clip: Clip, frames_dir: str | None, n: int) -> list[Path]:
    if frames_dir is None:
        return []
    digits = max(4, len(str(n - 1)))
    return [Path(frames_dir) / f"{clip.png_prefix}{i:0{digits}d}.png" for i in range(n)]


def require_encoder() -> str:
    """The ffmpeg binary imageio-ffmpeg ships; one line naming the extra when it is missing."""
    try:
        import imageio  # noqa: F401
        import imageio_ffmpeg
    except ImportError as exc:
        raise FovrayError(f"video encoding needs {exc.name}, which is not installed: allowed after {VIDEO_EXTRA}") from None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as exc:
        raise FovrayError(f"imageio-ffmpeg found no ffmpeg binary ({str(exc).splitlines()[0]}): "
                          f"allowed after {VIDEO_EXTRA}") from None


def _check_numbers(args) -> None:
    if not (math.isfinite(args.fps) and 1.0 <= args.fps <= 1000.0):
        raise FovrayError(f"fps {args.fps:g} is out of range: allowed 1..1000")
    if args.frames is not None and not 1 <= args.frames <= MAX_FRAMES:
        raise FovrayError(f"frames {args.frames} is out of range: allowed 1..{MAX_FRAMES}")
    if not 0 <= args.crf <= 51:
        raise FovrayError(f"crf {args.crf} is out of range: allowed 0 (lossless)..51")
    options.check_gaze_sources(args)


def frame_count(args, path, trace_seconds: float) -> int:
    if args.frames is not None:
        return args.frames
    seconds = max(path.duration, trace_seconds)
    return max(1, min(MAX_FRAMES, math.ceil(seconds * args.fps - 1e-9)))


# ---- rendering and encoding -------------------------------------------------------------------


class Encoder:
    """An H.264 MP4 written into a hidden temporary file beside `target`; `commit()` renames it into
    place, `discard()` removes it. ffmpeg runs shielded from Ctrl-C (imageio-ffmpeg starts it in its
    own process group), so the cleanup here is what decides. ffmpeg runs quiet (its errors are
    several lines on our stderr) and imageio does not report its exit status: `close()` instead
    counts the frames in the finished file, so a failed encode is one line, not a short clip."""

    def __init__(self, target: Path, fps: float, crf: int):
        import imageio.v2 as iio

        from ..outputs import TEMP_STEM

        # A fresh random name, created by ffmpeg itself, so the file gets the usual umask mode.
        self.tmp = target.parent / f".{target.name[:TEMP_STEM]}.{os.getpid()}.{secrets.token_hex(4)}.tmp.mp4"
        self.target = target
        self.writer = iio.get_writer(self.tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                     pixelformat="yuv420p", quality=None, macro_block_size=1,
                                     ffmpeg_log_level="quiet",
                                     output_params=["-crf", str(crf), "-movflags", "+faststart"])
        self.frames = 0
        self.closed = False

    def _failed(self, why: str) -> FovrayError:
        return FovrayError(f"encoding {str(self.target)!r} failed: {why}: allowed a writable folder with space "
                           f"and a working ffmpeg ({VIDEO_EXTRA})")

    def append(self, image: np.ndarray) -> None:
        try:
            self.writer.append_data(image)
        except (OSError, RuntimeError, ValueError) as exc:  # ffmpeg died: disk full, bad codec, ...
            raise self._failed(_first_line(exc)) from None
        self.frames += 1

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self.writer.close()
        except (OSError, RuntimeError, ValueError) as exc:
            raise self._failed(_first_line(exc)) from None
        if not self.tmp.is_file() or self.tmp.stat().st_size == 0:
            raise self._failed(f"ffmpeg wrote no file for {self.frames} frames")
        from imageio_ffmpeg import count_frames_and_secs

        try:
            n, _ = count_frames_and_secs(self.tmp)
        except RuntimeError:
            n = 0
        if n != self.frames:
            raise self._failed(f"ffmpeg wrote {n} of {self.frames} frames")

    def commit(self) -> None:
        from ..interrupts import check

        self.close()
        check()
        os.replace(self.tmp, self.target)

    def discard(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001  (ffmpeg may have failed already; the file goes either way)
            pass
        if self.tmp.exists():
            self.tmp.unlink()


class FrameFiles:
    """A clip's PNG frames (`--frames-dir`, which exists), written into a hidden folder in it and
    moved into place by `commit()` once every clip is encoded; `discard()` removes them: an
    interrupted or failed run leaves none of the set."""

    def __init__(self, targets: list[Path]):
        self.targets = list(targets)
        self.tmp = None
        if self.targets:
            self.tmp = self.targets[0].parent / f".fovray-frames.{os.getpid()}.{secrets.token_hex(4)}.tmp"
            self.tmp.mkdir()

    def write(self, i: int, data: bytes) -> None:
        with open(self.tmp / self.targets[i].name, "wb") as f:
            f.write(data)

    def commit(self) -> None:
        from ..interrupts import check

        if self.tmp is None:
            return
        check()
        for t in self.targets:
            os.replace(self.tmp / t.name, t)
        self.tmp.rmdir()
        self.tmp = None

    def discard(self) -> None:
        if self.tmp is not None:
            import shutil

            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text.splitlines()[0] if text else ''}"


def pose_json(head) -> dict:
    return {"position": np.asarray(head.position, float).tolist(), "target": np.asarray(head.target, float).tolist(),
            "up": np.asarray(head.up, float).tolist()}


def frame_record(i: int, t: float, head, kwargs: dict, frame, foveated: bool) -> dict:
    fix = kwargs.get("fixate")
    return {"frame": i, "t": t, "foveated": foveated, "head": pose_json(head),
            "gaze_px": [[float(x), float(y)] for x, y in frame.gaze_px],
            "fixate": None if fix is None else [float(v) for v in fix],
            "rays": frame.rays, "ms": float(frame.timings_ms.get("frame", float("nan"))),
            "timings_ms": {k: float(v) for k, v in frame.timings_ms.items()}, "taa": frame.taa}


def run(args) -> int:
    encoders: list = []  # Encoders and FrameFiles not yet committed
    try:
        return _video(args, encoders)
    except KeyboardInterrupt:
        from ..interrupts import handled

        handled()
        for e in encoders:
            e.discard()
        print("fovray: interrupted: no video written", file=sys.stderr)
        return 130
    except BaseException:
        for e in encoders:
            e.discard()
        raise


def _video(args, encoders: list) -> int:
    _check_numbers(args)
    clips = plan_outputs(args.out, args.reference, args.frames_dir)
    require_encoder()
    from ..motion import BUILTIN_PATHS, load_path, read_trace

    # Input files first: a bad path or trace fails before the scene loads.
    path = None if args.path in BUILTIN_PATHS else load_path(args.path, None)
    trace = read_trace(args.gaze_trace) if args.gaze_trace else None
    scene = options.load_scene_from_options(args)
    height = options.display_size(args, None)[1]
    if height is not None and height % 2:  # before the Renderer's notices; a scene's aspect is checked below
        raise FovrayError(f"height {height} per eye is odd: allowed an even height (H.264 in yuv420p halves it)")
    r = options.renderer_from_options(args, scene, None if args.quiet else sys.stderr)
    if r.height % 2:
        raise FovrayError(f"height {r.height} per eye is odd: allowed an even height (H.264 in yuv420p halves it)")
    if path is None:
        path = load_path(args.path, r.head, scene.diagonal)
    n = frame_count(args, path, trace.duration if trace is not None else 0.0)
    times = np.arange(n) / args.fps
    source = options.gaze_source(args, scene, r, n / args.fps, trace)
    protect = list(options.protected_inputs(scene, args))
    pngs = {c.mp4: frame_pngs(c, args.frames_dir, n) for c in clips}
    options.check_not_input([f for c in clips for f in (c.mp4, c.jsonl, *pngs[c.mp4])], protect,
                            "--out / --frames-dir")
    for t in times:  # every frame's head and gaze, before the first frame is rendered
        r.gaze_pixels(r.eyes_for(path.at(t)), **source.render_kwargs(t))

    from ..motion.clip import render_clip
    from ..outputs import png_bytes
    from ..progress import Progress

    bar = Progress(n * len(clips), "video", "frame", enabled=not (args.no_progress or args.quiet), plain=False)
    try:
        records, encs = {}, {}
        for c in clips:
            enc = encs[c.mp4] = Encoder(c.mp4, args.fps, args.crf)
            files = pngs[c.mp4] = FrameFiles(pngs[c.mp4])
            encoders += [enc, files]  # staged outputs: run() discards them if the run ends early
            rec = records[c.mp4] = []

            def each(i, frame, image, ms, enc=enc, files=files, rec=rec, foveated=c.foveated):
                enc.append(image)
                if files.targets:
                    files.write(i, png_bytes(image))
                t = float(times[i])
                rec.append(frame_record(i, t, path.at(t), source.render_kwargs(t), frame, foveated))
                bar.step()

            full = None if c.foveated else {"foveation": dataclasses.replace(r.foveation, enabled=False)}
            render_clip(r, path, source, times, full, each)
            enc.close()
    finally:
        bar.close()
    from ..outputs import write_atomic

    for c in clips:
        encs[c.mp4].commit()
        write_atomic(c.jsonl, "".join(json.dumps(rec) + "\n" for rec in records[c.mp4]).encode())
        pngs[c.mp4].commit()
    encoders.clear()
    rec = records[clips[0].mp4]
    ms = float(np.mean([x["ms"] for x in rec]))
    rays = rec[0]["rays"].get("primary")
    written = [str(f) for c in clips for f in (c.mp4, c.jsonl)]
    if args.frames_dir is not None:
        written.append(f"{n * len(clips)} PNG in {args.frames_dir}")
    print(f"fovray: wrote {', '.join(written)} ({n} frames, {2 * r.width}x{r.height} at {args.fps:g} fps, "
          f"{ms:.2f} ms per foveated frame"
          + (f", {rays} primary rays" if rays is not None else "") + f" on {r.device})")
    return 0
