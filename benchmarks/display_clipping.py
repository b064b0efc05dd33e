"""The tables of docs/display_transform.md: each shared scene (../shared/scenes) and the built-in
room rendered on the CPU with the renderer's defaults (640 pixels wide per eye, direct shading,
foveation at ratio 0.25, the scene's own camera and lights), its linear colour AOV read back, and
each tone mapper applied in numpy (display/transform.py's twins, equal to encode_display within a
code value).

  clipped   pixels with a channel at code 255 (EV 0; `auto`: automatic exposure, key 0.18)
  dRGB      mean distance from `clip`'s image in sRGB codes (RGB norm / sqrt 3) over the pixels
            clip leaves unclipped and not black (> 8): how far a mapper moves the direct look

    PYTHONPATH=src python benchmarks/display_clipping.py [--width W --height H] [--json out.json] [--scenes DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from fovray.display import transform as T
from fovray.render import Renderer
from fovray.scene import load_scene

SHARED = Path(__file__).resolve().parents[2] / "shared" / "scenes"


def measure(linear: np.ndarray) -> dict:
    base = T.DisplaySettings("clip").apply(linear).astype(np.float64)
    keep = np.all(base < 255, axis=-1) & (base.max(axis=-1) > 8)
    out = {"auto_ev": float(np.log2(T.auto_exposure_scale(linear))), "max": float(linear.max())}
    for name in T.TONEMAPPERS:
        img = T.DisplaySettings(name).apply(linear).astype(np.float64)
        auto = T.DisplaySettings(name, auto=True).apply(linear)
        d = np.linalg.norm(img - base, axis=-1)[keep] / np.sqrt(3.0)
        out[name] = {"clipped": float(np.mean(np.any(img >= 255, axis=-1))),
                     "clipped_auto": float(np.mean(np.any(auto >= 255, axis=-1))),
                     "drgb": float(d.mean()) if d.size else 0.0}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--json")
    ap.add_argument("--scenes", default=str(SHARED), help="the shared scenes folder (default ../shared/scenes)")
    a = ap.parse_args(argv)
    scenes = [("built-in room", None)] + [(p.name, str(p)) for p in sorted(Path(a.scenes).iterdir()) if p.is_dir()]
    rows = {}
    for label, path in scenes:
        t0 = time.perf_counter()
        r = Renderer(load_scene(path), width=a.width, height=a.height, device="cpu", notice=None)
        rows[label] = measure(r.render().aov("color").astype(np.float64))
        rows[label]["size"] = [r.width, r.height]
        print(f"{label}: {r.width} x {r.height} per eye, {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    tms = T.TONEMAPPERS
    print("| scene (per eye) | " + " | ".join(f"{n} clipped (dRGB)" for n in tms) + " | " +
          " | ".join(f"{n} auto clipped" for n in tms) + " | auto EV | max |")
    print("| --- " * (2 * len(tms) + 3) + "|")
    for label, m in rows.items():
        cells = [f"{100 * m[n]['clipped']:.1f} % ({m[n]['drgb']:.1f})" for n in tms]
        cells += [f"{100 * m[n]['clipped_auto']:.1f} %" for n in tms]
        print(f"| {label} ({m['size'][0]} x {m['size'][1]}) | " + " | ".join(cells) +
              f" | {m['auto_ev']:+.2f} | {m['max']:.3g} |")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
