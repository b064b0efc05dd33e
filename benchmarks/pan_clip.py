"""The clip the periphery probes share with periphery_flicker.py: `pan` over Quest 3's field of
view at a given width, frames at 90 Hz, the gaze fixed on a named target (SCENE_DIR:TARGET) or
straight ahead, and the display's pixels the lens shows (the hidden area's complement)."""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from fovray.motion import Fixation, FixedGaze, load_path
from fovray.render import Foveation, Renderer, init_warp
from fovray.scene import load_scene


@dataclasses.dataclass
class PanClip:
    name: str  # the scene folder's name
    renderer: Renderer
    path: object  # fovray.motion's head path
    gaze: object  # its gaze: Fixation or FixedGaze
    times: np.ndarray  # s, one a frame
    valid: np.ndarray | None  # (H, 2W) True where the lens shows the display; None: everywhere
    full: Foveation  # the renderer's foveation, off: the truth's


def pan_clip(scene_arg: str, width: int, frames: int, device: str) -> PanClip:
    init_warp(silence_native=True)
    folder, _, target = scene_arg.partition(":")
    scene = load_scene(folder)
    r = Renderer(scene, preset="quest3", width=width, device=device, notice=None)
    return PanClip(name=os.path.basename(folder.rstrip("/")), renderer=r, path=load_path("pan", r.head, scene.diagonal),
                   gaze=Fixation.on_target(scene, target) if target else FixedGaze(None),
                   times=np.arange(frames) / 90.0, valid=None if r.hidden_mask is None else ~r.hidden_mask,
                   full=dataclasses.replace(r.foveation, enabled=False))
