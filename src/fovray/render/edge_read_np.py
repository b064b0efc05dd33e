"""The numpy twin of render/edge_read.py: the inverse pass's bilinear lookup in the log-polar
buffer with the edge texels' samples read at their own positions (docs/edge_samples.md, "The
display's read").

Texel coordinates as sample_bilinear's: texel i's centre at i, rows wrap (the angle), columns
clamp. A tap on a texel that is no edge reads its colour; a tap on an edge texel reads

    sum_s w_s(p) c_s,    w_s(p) = g(|p - x_s|) / sum_k g(|p - x_k|),

g a Gaussian of EDGE_READ_SIGMA texels, p the pixel's point and x_s the texel's K sample points
(the centre plus its own jitter, then edge_pattern's ring): the samples' normalised-Gaussian
interpolation at p, this frame's (over_buffer: colour + that - mean_s c_s, the detail on top of
what the buffer holds, the mean blurred or accumulated; clamped at 0). The bilinear weights
still sum the four taps, so with no edge texel under the footprint the lookup is
sample_bilinear's.
"""

from __future__ import annotations

import numpy as np

EDGE_READ_SIGMA = 0.2  # texels: the Gaussian of an edge texel's sample interpolation (why: docs/edge_samples.md)
EDGE_RING = 0.4  # EdgeSamplesPass's extra samples' distance from the texel's centre, in texels
# With a range of K (Renderer(edge_samples=(KMIN, KMAX))): display pixels between an edge texel's
# ring samples along the ring (edge_count_np). 1: a display pixel's worth of edge per sample.
EDGE_SAMPLE_PITCH = 1.0


def edge_pattern(k: int) -> np.ndarray:
    """(k, 2) offsets in (-0.5, 0.5) texels: point 0 the texel's own sample at its centre, the
    k - 1 extra ones evenly on a circle of radius EDGE_RING about it: with the centre kept, it
    estimates a straight edge's coverage of the texel well for every k (an RMS error over random
    edges of 0.093 at k = 4, the R2 sequence's 0.146, a 2 x 2 grid's 0.083:
    benchmarks/edge_pattern_coverage.py). EdgeSamplesPass traces them; the inverse pass reads them
    here (edge_read.py)."""
    a = 2.0 * np.pi * np.arange(k - 1) / max(k - 1, 1)
    ring = EDGE_RING * np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.vstack([np.zeros((1, 2)), ring])


def pattern_table_np(k_max: int) -> np.ndarray:
    """(k_max + 1, k_max, 2): row k is edge_pattern(k), zeros past its k points (rows 0 and 1: the
    centre alone). The device's copy (edge_read.pattern_table) serves the trace and the read."""
    t = np.zeros((k_max + 1, k_max, 2))
    for k in range(1, k_max + 1):
        t[k, :k] = edge_pattern(k)
    return t


def edge_count_np(spacing, k_min: int, k_max: int, pitch: float = EDGE_SAMPLE_PITCH) -> np.ndarray:
    """An edge texel's samples, its own included, for a range (k_min, k_max), from its spacing
    (texel_spacing's (radial, angular) display pixels, arrays): the ring of radius EDGE_RING
    texels is 2 pi EDGE_RING times the texel's mean spacing long on the display; one extra sample
    per `pitch` pixels of it (rounded), plus the centre, clamped to the range. An edge crossing
    the texel then meets a ring sample every `pitch` display pixels, whatever the texel's size:
    the quantum by which its sampled position moves as the grid slides (docs/edge_samples.md)."""
    w = 0.5 * (np.asarray(spacing[0], np.float64) + np.asarray(spacing[1], np.float64))
    extra = np.floor(2.0 * np.pi * EDGE_RING / pitch * w + 0.5)
    return np.clip(1 + extra, k_min, k_max).astype(np.int64)


def sample_weights_np(points: np.ndarray, p: np.ndarray, sigma: float = EDGE_READ_SIGMA) -> np.ndarray:
    """(K,) normalised Gaussian weights of sample points (K, 2) at point p (2,), in texels; the
    nearest point's exponent is taken out first, so that no weight underflows to a zero sum."""
    d2 = ((np.asarray(points, np.float64) - np.asarray(p, np.float64)) ** 2).sum(axis=-1)
    w = np.exp(-(d2 - d2.min()) / (2.0 * sigma * sigma))
    return w / w.sum()


def edge_texel_np(color, samples, points, p, sigma: float = EDGE_READ_SIGMA, over_buffer: bool = False) -> np.ndarray:
    """An edge texel's value at point p (relative to its centre): its samples' (K, 3) interpolation
    at p (points (K, 2), relative to the centre); over_buffer: its buffer colour (3,) plus that
    interpolation less the samples' mean, clamped at 0 (a blurred or accumulated colour and this
    frame's detail may disagree)."""
    s = np.asarray(samples, np.float64)
    i = sample_weights_np(points, p, sigma) @ s
    if not over_buffer:
        return i
    return np.maximum(np.asarray(color, np.float64) + i - s.mean(axis=0), 0.0)


def edge_bilinear_np(color, samples, edge, points, tx: float, ty: float, jx: float = 0.0, jy: float = 0.0,
                     sigma: float = EDGE_READ_SIGMA, over_buffer: bool = False, counts=None) -> np.ndarray:
    """One eye's lookup at tap coordinates (tx, ty) (sample_bilinear's, the display jitter (jx, jy)
    already taken off: the pixel's point is (tx + jx, ty + jy)): color (rows, cols, 3), samples
    (rows, cols, K, 3), edge (rows, cols) bool, points (rows, cols, K, 2) relative to each texel's
    centre; counts (rows, cols): an edge texel's samples, the first of its K (None: all K). Rows
    wrap, columns clamp."""
    rows, cols = edge.shape
    tx = min(max(tx, 0.0), cols - 1.0)
    x0, y0 = int(np.floor(tx)), int(np.floor(ty))
    fx, fy = tx - x0, ty - y0
    px, py = tx + jx, ty + jy
    out = np.zeros(3)
    for yy, wy in ((y0, 1.0 - fy), (y0 + 1, fy)):
        for xx, wx in ((x0, 1.0 - fx), (min(x0 + 1, cols - 1), fx)):
            r = yy % rows
            v = np.asarray(color[r, xx], np.float64)
            if edge[r, xx]:
                n = samples.shape[2] if counts is None else int(counts[r, xx])
                v = edge_texel_np(color[r, xx], samples[r, xx, :n], points[r, xx, :n], np.array([px - xx, py - yy]),
                                  sigma, over_buffer)
            out += wx * wy * v
    return out
