"""How many samples an edge texel needs as its size in display pixels grows: a straight edge
sliding over unit texels, read as the inverse pass reads the edge texels' samples
(edge_read_np), for texels of W display pixels and K samples (docs/edge_samples.md, "A K that
grows with the texel").

    PYTHONPATH=src python benchmarks/edge_count_step.py [--widths 1,2,3,4,6,8] [--ks 2,3,4,5,7,9,12,16]
        [--angles 8] [--frames 10] [--step 0.45]

As benchmarks/edge_read_step.py, but the display's pixels are 1 / W texel and the edge slides
`step` display pixels a frame (a pan moves the image about as many pixels a frame at every
eccentricity, so the bigger texels see it move a smaller fraction of a texel). Per (W, K): the
added flicker and the static error (coverage units) summed over the window's pixels and divided
by the edge's length in display pixels, so that a texel W times wider, with W times the pixels
along the edge, compares per pixel of edge; then what an extra ray takes off the flicker of a
texel's W pixels of edge, from K = --base-k: where a ray buys the most. If one ring sample per P display pixels of the
ring (edge_read_np.edge_count_np) is the right rule, the K at which the flicker stops falling
grows as 1 + 2 pi 0.4 W / P. The reconstruction is edge_read_np's formula, vectorised over the
pixels (checked against edge_bilinear_np at a few pixels on each run).
"""

from __future__ import annotations

import argparse

import numpy as np

from edge_read_step import half_plane_texels
from fovray.render.edge_read_np import EDGE_READ_SIGMA, edge_bilinear_np, edge_pattern

N = 5  # texels a side of the window (plus a margin of 2 each side)
SUB = 4  # the truth's points a pixel side


def read(centre, edge, samples, pattern, x, y, sigma=EDGE_READ_SIGMA):
    """edge_bilinear_np's lookup at pixel points (x, y) (arrays), with no jitter."""
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    out = np.zeros_like(x)
    for dy, wy in ((0, 1 - fy), (1, fy)):
        for dx, wx in ((0, 1 - fx), (1, fx)):
            ty, tx = y0 + dy, x0 + dx
            v = centre[ty, tx].copy()
            e = edge[ty, tx]
            if e.any():
                p = np.stack([x[e] - tx[e], y[e] - ty[e]], -1)  # (n, 2) relative to the tap's centre
                d2 = ((p[:, None, :] - pattern[None]) ** 2).sum(-1)
                w = np.exp(-(d2 - d2.min(axis=1, keepdims=True)) / (2 * sigma * sigma))
                v[e] = (w * samples[ty[e], tx[e]]).sum(-1) / w.sum(-1)
            out += wx * wy * v
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--widths", default="1,2,3,4,6,8")
    p.add_argument("--ks", default="2,3,4,5,7,9,12,16")
    p.add_argument("--angles", type=int, default=8)
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--step", type=float, default=0.45, help="display pixels the edge moves a frame")
    p.add_argument("--base-k", type=int, default=4, help="the gain per extra ray is counted from this K (one of --ks)")
    a = p.parse_args()
    widths, ks = [int(v) for v in a.widths.split(",")], [int(v) for v in a.ks.split(",")]
    angles = np.random.default_rng(3).uniform(0.0, 2.0 * np.pi, a.angles)
    print(f"{a.angles} edges x {a.frames} frames, {a.step:g} display px a frame; per display pixel of edge: "
          "added flicker (static error)")
    print("| texel width (px) | " + " | ".join(f"K = {k}" for k in ks) + " |")
    print("|---|" + "---|" * len(ks))
    checked, gains = False, []
    for wpx in widths:
        g = (np.arange(N * wpx) + 0.5) / wpx + 1.5  # pixel centres in texel coordinates (texel centres at integers)
        py, px = np.meshgrid(g, g, indexing="ij")
        sub = ((np.arange(SUB) + 0.5) / SUB - 0.5) / wpx
        cells, per_k = [], {}
        for k in ks:
            pattern = edge_pattern(k)
            flicker, static = [], []
            for angle in angles:
                normal = np.array([np.cos(angle), np.sin(angle)])
                c0 = normal @ np.full(2, 2.0 + N / 2) - 0.6
                prev = None
                for f in range(a.frames):
                    centre, edge, samples, inside = half_plane_texels(normal, c0 + a.step / wpx * f, pattern, N)
                    v = read(centre, edge, samples, pattern, px.ravel(), py.ravel())
                    truth = inside(px.ravel()[:, None, None] + sub[None, None, :],
                                   py.ravel()[:, None, None] + sub[None, :, None]).mean(axis=(1, 2))
                    if not checked:  # the vectorised read is the twin's
                        col3 = np.repeat(centre[..., None], 3, -1)
                        smp3 = np.repeat(samples[..., None], 3, -1)
                        pts = np.broadcast_to(pattern, centre.shape + pattern.shape)
                        for i in range(0, v.size, max(1, v.size // 7)):
                            want = edge_bilinear_np(col3, smp3, edge, pts, px.ravel()[i], py.ravel()[i])[0]
                            assert abs(want - v[i]) < 1e-9, (want, v[i])
                        checked = True
                    length = N * wpx  # the edge's length in the window, display px (about; the same for every K)
                    static.append(np.abs(v - truth).sum() / length)
                    if prev is not None:
                        added = np.maximum(np.abs(v - prev[0]) - np.abs(truth - prev[1]), 0.0)
                        flicker.append(added.sum() / length)
                    prev = (v, truth)
            cells.append(f"{np.mean(flicker):.4f} ({np.mean(static):.3f})")
            per_k[k] = np.mean(flicker)
        print(f"| {wpx} | " + " | ".join(cells) + " |", flush=True)
        # the flicker an extra ray takes off a texel's W pixels of edge, from base-k on
        gains.append([(per_k[a.base_k] - per_k[k]) * wpx / (k - a.base_k) if k > a.base_k else None for k in ks])
    print(f"\nflicker taken off a texel's edge (W px of it) per extra ray, from K = {a.base_k}")
    print("| texel width (px) | " + " | ".join(f"K = {k}" for k in ks) + " |")
    print("|---|" + "---|" * len(ks))
    for wpx, row in zip(widths, gains):
        print(f"| {wpx} | " + " | ".join("-" if g is None else f"{g:.4f}" for g in row) + " |")


if __name__ == "__main__":
    main()
