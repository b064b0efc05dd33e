"""How well a texel's fixed sample pattern estimates a straight edge's coverage of the texel
(docs/edge_samples.md): the RMS error, over random edges through the unit texel, of the fraction
of the pattern's points on the covered side against the true covered area.

    PYTHONPATH=src python benchmarks/edge_pattern_coverage.py [--edges 20000]

Rows: K, edge_samples' ring (render/edge_read_np.edge_pattern), the R2 sequence from the centre,
and the n x n grid where K is a square (which has no centre sample).
"""

from __future__ import annotations

import argparse

import numpy as np

from fovray.render.edge_read_np import edge_pattern

PLASTIC = 1.32471795724474602596


def r2(k: int) -> np.ndarray:
    return np.mod(0.5 + np.arange(k)[:, None] * np.array([1.0 / PLASTIC, 1.0 / PLASTIC**2]), 1.0) - 0.5


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--edges", type=int, default=20000)
    a = p.parse_args()
    rng = np.random.default_rng(1)
    angle = rng.uniform(0.0, 2.0 * np.pi, a.edges)
    offset = rng.uniform(-0.7, 0.7, a.edges)
    normal = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    g = (np.arange(64) + 0.5) / 64 - 0.5
    fine = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    truth = ((fine @ normal.T) > offset).mean(axis=0)

    def rms(points):
        return float(np.sqrt(np.mean((((points @ normal.T) > offset).mean(axis=0) - truth) ** 2)))

    print("| K | ring | R2 | grid |")
    print("|---|---|---|---|")
    for k in range(2, 17):
        n = int(round(np.sqrt(k)))
        grid = "-"
        if n * n == k:
            c = (np.arange(n) + 0.5) / n - 0.5
            grid = f"{rms(np.stack(np.meshgrid(c, c), -1).reshape(-1, 2)):.3f}"
        print(f"| {k} | {rms(edge_pattern(k)):.3f} | {rms(r2(k)):.3f} | {grid} |")


if __name__ == "__main__":
    main()
