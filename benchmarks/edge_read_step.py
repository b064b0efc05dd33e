"""A straight edge sliding over a grid of unit texels, reconstructed as the inverse pass does:
which read of the edge texels' K samples comes closest to the true step, and flickers least as
the edge slides (docs/edge_samples.md, "The display's read").

    PYTHONPATH=src python benchmarks/edge_read_step.py [--k 4] [--angles 8] [--frames 12]

A half-plane at a random angle slides 0.11 texel a frame over a 6 x 6 texel window; each texel
holds its centre's point sample, and each edge texel (its 3 x 3 neighbourhood's centres differ,
as EdgeSamplesPass's material test) also its K - 1 ring samples (edge_pattern). Display pixels
are a quarter texel; the truth is each pixel's covered area (4 x 4 points). Per read: the static
error (mean |recon - truth|, coverage units) and the added flicker (mean max(|d recon| - |d truth|,
0) between frames, temporal.ClipErrors' definition), both over the window's pixels:

- centre: no edge samples (bilinear between the centres' point samples);
- mean: EdgeSamplesPass's K-sample mean at the texel's centre, bilinear;
- layers: the probe's reconstruction, each sample k a layer of its own read bilinearly at its
  own offset and the K layers averaged (a non-edge texel gives every layer its centre);
- read s=S: edge_read_np (a non-edge texel's colour, an edge texel's samples interpolated at the
  pixel with a Gaussian of S texels), for several S.
"""

from __future__ import annotations

import argparse

import numpy as np

from fovray.render.edge_read_np import edge_bilinear_np, edge_pattern

N = 6  # texels a side of the window (plus a margin of 2 each side)
PX = 4  # display pixels per texel


def bilinear(v: np.ndarray, x: float, y: float) -> float:
    x0, y0 = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - x0, y - y0
    return ((1 - fx) * (1 - fy) * v[y0, x0] + fx * (1 - fy) * v[y0, x0 + 1] + (1 - fx) * fy * v[y0 + 1, x0]
            + fx * fy * v[y0 + 1, x0 + 1])


def half_plane_texels(normal, c, pattern, n):
    """A window of n + 4 texels a side over the half-plane n.x > c (texel coordinates, centres at
    integers): its centres' point samples, the edge flags (the 3 x 3 centres differ), each texel's
    K samples at `pattern` (centre first) and the half-plane's indicator. edge_count_step.py's too."""
    m = n + 4
    yy, xx = np.mgrid[0:m, 0:m].astype(float)
    inside = lambda x, y: (normal[0] * x + normal[1] * y > c).astype(float)  # noqa: E731
    centre = inside(xx, yy)
    samples = np.stack([inside(xx + o[0], yy + o[1]) for o in pattern], axis=-1)  # (m, m, K)
    pad = np.pad(centre, 1, mode="edge")
    edge = np.zeros((m, m), bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            edge |= pad[1 + dy:m + 1 + dy, 1 + dx:m + 1 + dx] != centre
    return centre, edge, samples, inside


def frame(normal, c, pattern, sigmas):
    """{read: (pixels,) coverage} and the truth for the half-plane n.x > c (texel coordinates)."""
    m = N + 4
    k = len(pattern)
    centre, edge, samples, inside = half_plane_texels(normal, c, pattern, N)
    mean = np.where(edge, samples.mean(axis=-1), centre)
    layers = np.where(edge[..., None], samples, centre[..., None])
    sub = (np.arange(4) + 0.5) / 4 - 0.5
    g = (np.arange(N * PX) + 0.5) / PX + 1.5  # pixel centres in texel coordinates (centre at integers)
    out = {"centre": [], "mean": [], "layers": [], **{f"read s={s:g}": [] for s in sigmas}, "truth": []}
    col3 = np.repeat(mean[..., None], 3, axis=-1)
    smp3 = np.repeat(samples[..., None], 3, axis=-1)
    pts = np.broadcast_to(pattern, (m, m, k, 2))
    for y in g:
        for x in g:
            out["truth"].append(inside(x + sub[None, :] / PX, y + sub[:, None] / PX).mean())
            out["centre"].append(bilinear(centre, x, y))
            out["mean"].append(bilinear(mean, x, y))
            out["layers"].append(np.mean([bilinear(layers[..., i], x - pattern[i, 0], y - pattern[i, 1])
                                          for i in range(k)]))
            for s in sigmas:
                out[f"read s={s:g}"].append(edge_bilinear_np(col3, smp3, edge, pts, x, y, sigma=s)[0])
    return {key: np.asarray(v) for key, v in out.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--k", type=int, default=4)
    p.add_argument("--angles", type=int, default=8)
    p.add_argument("--frames", type=int, default=12)
    a = p.parse_args()
    rng = np.random.default_rng(3)
    pattern = edge_pattern(a.k)
    sigmas = (0.1, 0.15, 0.2, 0.25, 0.3, 0.4)
    static, added = {}, {}
    for angle in rng.uniform(0.0, 2.0 * np.pi, a.angles):
        normal = np.array([np.cos(angle), np.sin(angle)])
        c0 = normal @ np.full(2, 2.0 + N / 2) - 0.6
        prev = None
        for f in range(a.frames):
            cur = frame(normal, c0 + 0.11 * f, pattern, sigmas)
            for key, v in cur.items():
                if key == "truth":
                    continue
                static.setdefault(key, []).append(np.abs(v - cur["truth"]).mean())
                if prev is not None:
                    d, dg = v - prev[key], cur["truth"] - prev["truth"]
                    added.setdefault(key, []).append(np.maximum(np.abs(d) - np.abs(dg), 0).mean())
            prev = cur
    print(f"K = {a.k}, {a.angles} edges x {a.frames} frames")
    print("| read | static error | added flicker |")
    print("|---|---|---|")
    for key in static:
        print(f"| {key} | {np.mean(static[key]):.4f} | {np.mean(added[key]):.4f} |")


if __name__ == "__main__":
    main()
