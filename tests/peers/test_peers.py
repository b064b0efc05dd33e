"""fovray.peers: the hit comparison, and Warp's own query on the peers' ray arrays (CPU, tiny)."""

from __future__ import annotations

import numpy as np
import pytest

from fovray.errors import FovrayError

W, H = 24, 16


@pytest.fixture(scope="module")
def renderer(cpu_renderer):
    return cpu_renderer(W, H)


def test_compare_hits_counts_mask_and_depth_disagreements():
    from fovray.peers import compare_hits

    hit_ref = np.array([True, True, True, False, False])
    depth_ref = np.array([1.0, 2.0, 4.0, np.inf, np.inf])
    hit = np.array([True, True, False, False, True])
    t = np.array([1.0, 2.01, np.inf, np.inf, 3.0])  # ray 1: 0.5 % off; ray 2 and 4: mask differs
    c = compare_hits(hit_ref, depth_ref, hit, t, tolerance=1e-3)
    assert c["hit_mismatch"] == pytest.approx(2 / 5)
    assert c["agreement"] == pytest.approx(2 / 5)  # rays 0 and 3
    assert c["depth_rel_err_max"] == pytest.approx(0.005)
    assert compare_hits(hit_ref, depth_ref, hit, t, tolerance=1e-2)["agreement"] == pytest.approx(3 / 5)


def test_warp_peer_traces_the_same_hits_as_the_frame(renderer):
    from fovray.peers import run_peers

    rows = run_peers(renderer, peers=("warp",), frames=1, warmup=0, notice=None)
    assert len(rows) == 1
    r = rows[0]
    assert r["peer"] == "warp" and r["rays"]["primary"] == 2 * W * H
    assert r["hits"] > 0 and r["rays"]["shadow"] > 0
    assert r["agreement"] > 0.99 and r["depth_rel_err_median"] < 1e-5
    assert r["primary_ms"] > 0 and r["shadow_ms"] > 0
    if r["shadow_rays_vs_fovray"] is not None:  # the renderer counted its rays
        assert r["shadow_rays_vs_fovray"] == pytest.approx(1.0, abs=0.01)


def test_unknown_peer_is_one_line():
    from fovray.peers import run_peers

    with pytest.raises(FovrayError, match="peer 'optix' is unknown: allowed warp, embree, mitsuba"):
        run_peers(None, peers=("optix",), notice=None)


def test_peers_skip_the_pixels_under_the_hidden_area():
    from fovray.peers import run_peers
    from fovray.render import Foveation, Renderer
    from fovray.scene import load_scene

    r = Renderer(load_scene(None), preset="quest3", width=32, height=32, device="cpu", notice=None,
                 foveation=Foveation(enabled=False))
    traced = r.render().rays["primary"]
    assert traced < 2 * 32 * 32  # the preset's hidden-area mesh covers some pixels
    row = run_peers(r, peers=("warp",), frames=1, warmup=0, notice=None)[0]
    assert row["rays"]["primary"] == traced
    assert row["agreement"] > 0.99 and row["shadow_rays_vs_fovray"] == pytest.approx(1.0, abs=0.01)
