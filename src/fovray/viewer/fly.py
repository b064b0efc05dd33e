"""The viewer's fly camera: move and turn a head pose (no state, no window)."""

from __future__ import annotations

import math

import numpy as np

from ..display.camera import HeadPose

PITCH_LIMIT_DEG = 89.0


def copy_head(head: HeadPose) -> HeadPose:
    return HeadPose(np.array(head.position, float), np.array(head.target, float), np.array(head.up, float))


def fly(head: HeadPose, forward: float, right: float, up: float) -> HeadPose:
    """Move the head (and its target) along its own forward and right axes and the world up."""
    f, _, r = head.frame()
    u = head.up / np.linalg.norm(head.up)
    d = forward * f + right * r + up * u
    return HeadPose(head.position + d, head.target + d, np.array(head.up, float))


def turn(head: HeadPose, yaw_deg: float, pitch_deg: float) -> HeadPose:
    """Yaw about the world up (positive: to the left), pitch about the head's right axis (positive:
    up), keeping the distance to the target; pitch stops 1 degree short of straight up or down."""
    f, _, r = head.frame()
    u = head.up / np.linalg.norm(head.up)
    dist = float(np.linalg.norm(head.target - head.position))
    elev = math.asin(max(-1.0, min(1.0, float(f @ u))))
    horiz = f - (f @ u) * u
    if np.linalg.norm(horiz) < 1e-9:
        horiz = np.cross(u, r)
    horiz /= np.linalg.norm(horiz)
    a = math.radians(yaw_deg)  # Rodrigues about u (horiz is perpendicular to u)
    horiz = math.cos(a) * horiz + math.sin(a) * np.cross(u, horiz)
    lim = math.radians(PITCH_LIMIT_DEG)
    elev = max(-lim, min(lim, elev + math.radians(pitch_deg)))
    f = math.cos(elev) * horiz + math.sin(elev) * u
    return HeadPose(np.array(head.position, float), head.position + dist * f, np.array(head.up, float))


def head_angles(head: HeadPose) -> tuple[float, float]:
    """(yaw, pitch) in degrees of the view direction: yaw about the world up from -z... for the HUD."""
    f, _, _ = head.frame()
    u = head.up / np.linalg.norm(head.up)
    return math.degrees(math.atan2(-f[0], -f[2])), math.degrees(math.asin(max(-1.0, min(1.0, float(f @ u)))))
