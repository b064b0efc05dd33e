"""Two ways to render one frame compared by bytes (tests/render/test_path_fused.py and
test_path_wavefront.py): what a renderer's frames give, and every buffer of its graph."""

from __future__ import annotations

from fovray.render import AOV_NAMES


def record(r, gazes) -> tuple[list, dict]:
    """([(image, {aov: array}, rays) per frame at each gaze], {buffer: bytes} after the last)."""
    out = []
    for gaze in gazes:
        f = r.render(gaze=gaze)
        out.append((f.image.copy(), {n: f.aov(n).copy() for n in AOV_NAMES}, f.rays))
    return out, {n: a.numpy().tobytes() for n, a in r.graph.buffers.items()}


def assert_same_records(a, b) -> None:
    """Every frame's image, display AOVs and rays, and every graph buffer, the same bytes (NaN,
    a miss's position, compares too); and a frame, not two blank ones."""
    (frames_a, buf_a), (frames_b, buf_b) = a, b
    for (img_a, aov_a, rays_a), (img_b, aov_b, rays_b) in zip(frames_a, frames_b, strict=True):
        assert img_b.tobytes() == img_a.tobytes()
        for n in AOV_NAMES:
            assert aov_b[n].tobytes() == aov_a[n].tobytes(), n
        assert rays_b == rays_a
    assert buf_b.keys() == buf_a.keys()
    for n in buf_a:
        assert buf_b[n] == buf_a[n], n
    assert frames_b[-1][2]["primary"] > 0 and frames_b[-1][0].std() > 0
