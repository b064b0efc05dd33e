"""EyeRig: the display a Renderer draws for, checked once: each eye's size and field of view, the
IPD, the headset (if any) and its hidden area, and the two eyes of a head pose."""

from __future__ import annotations

import numpy as np

from ..display.camera import DEFAULT_IPD, Eye, HeadPose, gaze_pixels, mount_views, stereo_eyes, view_eyes
from ..errors import FovrayError
from ..foveation.budget import HiddenArea
from .settings import display_of, flag, headset_of, hidden_mask, instance, number, size

ANY_HEAD = HeadPose(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]))


class EyeRig:
    def __init__(self, scene, width, height, preset, vfov_deg, ipd, hidden_area):
        self.headset, cam = headset_of(preset), scene.camera
        self.width, self.height, vfov_deg = display_of(self.headset, cam, size(width, "width"),
                                                       size(height, "height"), vfov_deg)
        self.preset = self.headset.name if self.headset is not None else None
        self.vfov_deg = number(vfov_deg if vfov_deg is not None else (cam.vfov_deg if cam else 45.0),
                               "vertical field of view (deg)", 1.0, 170.0)
        self.ipd, self._mounts = DEFAULT_IPD, None
        self.set_ipd(ipd if ipd is not None else (self.headset.ipd if self.headset else DEFAULT_IPD))
        self.head = HeadPose.from_spec(cam) if cam else None
        self.make_eyes(self.head or ANY_HEAD)  # validates resolution, fov and ipd before device work
        flag(hidden_area, "hidden_area")
        self.hidden_np = hidden_mask(self.headset, self.width, self.height) if hidden_area else None
        # hashed once: the plan's ray budget counts what the kernels skip
        self.hidden_area = None if self.hidden_np is None else HiddenArea.from_display(self.hidden_np, self.width)
        self._key, self._eyes = None, None

    def set_ipd(self, ipd) -> bool:
        """The IPD (m), the headset's eyes with it; True if it changed."""
        ipd = number(ipd, "ipd (m)", 0.0, 0.5)
        changed, self.ipd = ipd != self.ipd, ipd
        if self.headset is not None and self.headset.ipd != ipd:
            self.headset = self.headset.with_ipd(ipd)
        self._mounts = None  # the mounted eye views follow the headset
        return changed

    def set_head(self, head: HeadPose) -> None:
        instance(head, HeadPose, "head", "a HeadPose", optional=False).frame()  # validates the pose
        self.head = head

    def eyes_for(self, head: HeadPose | None = None) -> list[Eye]:
        head = head or self.head
        if head is None:
            raise FovrayError("no head pose: the scene has no camera; pass head=HeadPose(...)")
        instance(head, HeadPose, "head", "a HeadPose", optional=False)
        key = (*np.concatenate([head.position, head.target, head.up]).tolist(), self.ipd, self.vfov_deg)
        if self._key != key:  # a still head (bench, fixed camera) reuses its eyes
            self._eyes, self._key = self.make_eyes(head), key
        return self._eyes

    def make_eyes(self, head: HeadPose) -> list[Eye]:
        if self.headset is not None:
            if self._mounts is None:
                self._mounts = mount_views(self.headset, self.width, self.height)
            return view_eyes(head, self._mounts)
        return stereo_eyes(head, self.ipd, self.vfov_deg, self.width, self.height)

    def gaze_pixels(self, eyes: list[Eye], gaze=None, fixate=None) -> list[tuple[float, float]]:
        return gaze_pixels(eyes, self.width, self.height, gaze, fixate)

    def plan_inputs(self) -> tuple:
        """(intrinsics, gazes) a FoveationPlan is made for: a headset's own intrinsics (None: a
        centred frustum), and with a hidden area each eye's lens centre, the gaze a headset frame
        defaults to and the hidden area surrounds (None: the display's centre)."""
        eyes = self.make_eyes(self.head or ANY_HEAD)
        k = eyes[0].k if self.headset is not None else None
        return k, (None if self.hidden_area is None else tuple(e.centre_px for e in eyes))

    @property
    def hidden_mask(self) -> np.ndarray | None:
        return None if self.hidden_np is None else self.hidden_np.astype(bool)

    @property
    def hidden_pixels(self) -> int:
        return 0 if self.hidden_np is None else int(self.hidden_np.sum())
