"""Running the peers on fovray's rays, timing their traversal, and comparing their hits with
fovray's frame."""

from __future__ import annotations

import statistics
import sys
import time
from dataclasses import replace

import numpy as np

from ..errors import FovrayError
from ..render.structs import MAT_SKIPPED
from .backends import HINT, make_peer
from .rays import ShadowRays, camera_rays

PEERS = ("embree", "mitsuba")  # what `fovray bench --peers` runs
ALL_PEERS = ("warp", "embree", "mitsuba")


def reference_hits(renderer, gaze):
    """fovray's full-resolution frame, display layout, flattened: hit mask, depth, ray counts, and
    which pixels it traced (not those under the headset's hidden-area mesh)."""
    with renderer.settings(foveation=replace(renderer.foveation, enabled=False)):
        frame = renderer.render(gaze=gaze)
        depth = frame.aov("depth")[..., 0].ravel()
        material = frame.aov("material")[..., 0].ravel()
        rays = frame.rays
    return material >= 0, depth, rays, material != MAT_SKIPPED


DEPTH_TOLERANCE = 1e-3  # relative: float32 rounding of two traversals lands near 1e-6


def compare_hits(hit_ref, depth_ref, hit, t, tolerance: float = DEPTH_TOLERANCE) -> dict:
    """Agreement of one tracer's hits with the reference's: hit mask, depth, and both together
    (a ray agrees when both miss, or both hit at depths within `tolerance`, relative)."""
    both = hit_ref & hit
    rel = np.abs(t[both] - depth_ref[both]) / np.maximum(depth_ref[both], 1e-30)
    agree = hit_ref == hit
    agree[both] = rel <= tolerance
    return {
        "hit_mismatch": float(np.mean(hit_ref != hit)),
        "depth_rel_err_max": float(rel.max()) if rel.size else None,
        "depth_rel_err_median": float(np.median(rel)) if rel.size else None,
        "agreement": float(np.mean(agree)) if agree.size else 1.0,
        "depth_tolerance": tolerance,
    }


def _median(v):
    v = [x for x in v if x is not None]
    return statistics.median(v) if v else None


def run_peer(peer, renderer, frames: int = 20, warmup: int = 3, gaze=None, reference=None) -> dict:
    """Trace the full-resolution rays with one peer; time its traversal; compare it with fovray's frame."""
    if not (isinstance(frames, int) and frames >= 1):
        raise FovrayError(f"frames {frames!r} is out of range: allowed 1..10000")
    hit_ref, depth_ref, rays_ref, traced = reference if reference is not None else reference_hits(renderer, gaze)
    o, d = camera_rays(renderer)
    o, d, hit_ref, depth_ref = o[traced], d[traced], hit_ref[traced], depth_ref[traced]  # fovray's rays only
    max_t = np.full(len(o), renderer.max_t, np.float32)
    primary = peer.upload(o, d, max_t)
    shadows = ShadowRays(renderer)
    times = {k: [] for k in ("primary", "shadow", "frame", "primary_kernel", "shadow_kernel")}
    warmup = max(warmup, peer.min_warmup)
    for i in range(warmup + frames):
        t0 = time.perf_counter()
        res = peer.intersect(primary)  # traversal only: the rays are in the peer's memory
        t1 = time.perf_counter()
        kp = peer.kernel_ms()
        hit, prim, b1, b2, t = peer.hits(res)  # read back, untimed
        so, sd, st = shadows.build(o, d, hit, prim, b1, b2, t)
        srays = peer.upload(so, sd, st)
        t2 = time.perf_counter()
        occ = peer.occluded(srays)
        t3 = time.perf_counter()
        ks = peer.kernel_ms()
        occ = peer.occluded_mask(occ)
        if i >= warmup:
            times["primary"].append((t1 - t0) * 1e3)
            times["shadow"].append((t3 - t2) * 1e3)
            times["frame"].append((time.perf_counter() - t0) * 1e3)
            times["primary_kernel"].append(kp)
            times["shadow_kernel"].append(ks if len(so) else None)
    med = {k: _median(v) for k, v in times.items()}
    rays_p, rays_s = len(o), len(so)
    row = {
        "peer": peer.name,
        "package": peer.package,
        "device": peer.device,
        "build_ms": peer.build_ms,
        "frames": frames,
        "warmup": warmup,
        "primary_ms": med["primary"],
        "shadow_ms": med["shadow"],
        "primary_kernel_ms": med["primary_kernel"],
        "shadow_kernel_ms": med["shadow_kernel"],
        "frame_ms": med["frame"],
        "rays": {"primary": rays_p, "shadow": rays_s},
        "mrays_per_s": (rays_p + rays_s) / (med["primary"] + med["shadow"]) / 1e3,
        "primary_mrays_per_s": rays_p / med["primary"] / 1e3,
        "shadow_mrays_per_s": rays_s / med["shadow"] / 1e3 if med["shadow"] else None,
        "hits": int(hit.sum()),
        "occluded_fraction": float(occ.mean()) if len(occ) else 0.0,
    }
    row.update(compare_hits(hit_ref, depth_ref, hit, t))
    shadow_ref = (rays_ref or {}).get("shadow")  # None when the renderer did not count rays
    row["shadow_rays_vs_fovray"] = None if shadow_ref is None else rays_s / max(1, shadow_ref)
    return row


def run_peers(renderer, peers=PEERS, frames: int = 20, warmup: int = 3, gaze=None, notice="stderr") -> list[dict]:
    """Every installed peer of `peers` (any of ALL_PEERS) on the renderer's full-resolution rays (see
    the module doc). `notice`: a text file for the one-line skip messages, None (silent) or "stderr"
    (sys.stderr at call time)."""
    notice = sys.stderr if notice == "stderr" else notice
    unknown = [p for p in peers if p not in ALL_PEERS]
    if unknown:
        raise FovrayError(f"peer {unknown[0]!r} is unknown: allowed {', '.join(ALL_PEERS)}")
    reference = None
    rows = []
    for name in peers:
        peer = make_peer(name, renderer, notice)
        if peer is None:
            continue
        if reference is None:
            reference = reference_hits(renderer, gaze)
        try:
            rows.append(run_peer(peer, renderer, frames=frames, warmup=warmup, gaze=gaze, reference=reference))
        except Exception as exc:
            if notice is not None:
                first = str(exc).splitlines()[0] if str(exc) else ""
                print(f"fovray: peer {name} failed while tracing ({type(exc).__name__}: {first})", file=notice)
        finally:
            del peer  # its device memory before the next peer's
    return rows


def _ms(x):
    return f"{x:.3f}" if x is not None else "-"


def format_peers(peers: list[dict], full_row: dict | None = None, device: str = "") -> str:
    """A second table for `fovray bench --peers`: fovray's full-resolution frame, then each peer."""
    lines = [f"{'tracer':<34} {'device':>6} {'primary ms':>10} {'(kernel)':>8} {'shadow ms':>10} {'(kernel)':>8} "
             f"{'Mrays/s':>8} {'primary':>8} {'shadow':>8} {'agree':>8} {'depth rel err max/median':>24}"]
    if full_row is not None:
        p, rays = full_row["passes_ms"], full_row["rays"]
        gb, sh = p.get("gbuffer"), p.get("shade")
        traced = (rays.get("primary") or 0) + (rays.get("shadow") or 0)
        mr = traced / (gb + sh) / 1e3 if gb and sh else 0.0
        lines.append(f"{'fovray full (gbuffer, shade)':<34} {device:>6} {_ms(gb):>10} {'':>8} {_ms(sh):>10} {'':>8} "
                     f"{mr:8.1f} {rays.get('primary') or '-':>8} {rays.get('shadow') or '-':>8} {'-':>8} {'-':>24}")
    for r in peers:
        err = ("-" if r["depth_rel_err_max"] is None
               else f"{r['depth_rel_err_max']:.1e} / {r['depth_rel_err_median']:.1e}")
        lines.append(f"{r['package']:<34} {r['device']:>6} {r['primary_ms']:10.3f} {_ms(r['primary_kernel_ms']):>8} "
                     f"{r['shadow_ms']:10.3f} {_ms(r['shadow_kernel_ms']):>8} {r['mrays_per_s']:8.1f} "
                     f"{r['rays']['primary']:>8} {r['rays']['shadow']:>8} {100 * r['agreement']:7.3f}% {err:>24}")
    if not peers:
        lines.append(f"(no peer could run: {HINT})")
    lines.append("peers: traversal only (rays resident, results read back after), median of N frames after warm-up; "
                 "(kernel): the device's own time; agree: hit/miss and depth within "
                 f"{DEPTH_TOLERANCE:g} relative")
    return "\n".join(lines)
