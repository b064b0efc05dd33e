"""Peer baseline: fovray's full-resolution rays traced by Embree (embreex, CPU), Mitsuba 3, and
Warp's own BVH query ("warp": mesh_query_ray, the renderer's BVH settings, none of its G-buffer
or shading work), each checked against fovray's frame (a correctness check of fovray too).

The rays of `Foveation(enabled=False)`: one primary ray per display pixel centre of both eyes
(Eye.ray_direction, the numpy twin of the kernel's eye_ray), closest hit up to renderer.max_t;
from each hit one shadow ray per light facing the ray-facing normal, with the renderer's offset
rule (origin p + eps * n; point lights up to distance - eps, directional ones up to max_t - eps).

Only the traversal is timed, as each peer's users would run it: rays are in the peer's memory
before the timed region (device arrays for Mitsuba's CUDA variants and Warp); inside it, the
query and what makes its results ready (Dr.Jit: `dr.eval` + `dr.sync_thread()`; Warp: a device
synchronise); results are read back and compared afterwards. `*_ms`: wall-clock medians of N
frames after warm-up; `*_kernel_ms`: the device's own time where the peer reports it (Dr.Jit's
kernel history, CUDA events around Warp's launch); `frame_ms` adds the host work in between.
Each peer is optional: a missing or broken package is one line on stderr.
"""

from .backends import EmbreePeer, MitsubaPeer, WarpPeer, make_peer
from .rays import ShadowRays, camera_rays
from .run import ALL_PEERS, DEPTH_TOLERANCE, PEERS, compare_hits, format_peers, reference_hits, run_peer, run_peers

__all__ = ["ALL_PEERS", "DEPTH_TOLERANCE", "PEERS", "EmbreePeer", "MitsubaPeer", "ShadowRays", "WarpPeer",
           "camera_rays", "compare_hits", "format_peers", "make_peer", "reference_hits", "run_peer", "run_peers"]
