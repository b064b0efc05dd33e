"""LaunchSettings.path_wavefront: the path tracer a launch a step over queues of live paths
(WavefrontPathPass) gives the megakernel's frame (PathTracePass), bit for bit on the CPU: the
image, every display AOV, the rays and every buffer of the graph, over 0 to 3 bounces (Russian
roulette from the third), an environment, emitters, cut-outs and two frames with the denoiser's
history. And its queues hold what the megakernel traces: in a scene without light the
megakernel's rays are its bounce rays alone, so bounces b + 1 trace the bounce rays of depth b
more than bounces b, which is the count of depth b's extend queue."""

from __future__ import annotations

import pytest

from analytic_scenes import HEAD, box, make_scene, quad
from fovray.errors import FovrayError
from fovray.render import Foveation, Renderer
from frame_records import assert_same_records, record
from fovray.scene import Environment, Light, Material, load_scene

WIDTH = 40  # per eye; the scenes' aspect sets the height
GAZES = ((0.45, 0.55), (0.52, 0.47))


def cutout_room(lights=True, environment=None):
    """A closed box seen from inside, a BLEND quad (alpha 0.5: stochastic cut-outs), a
    single-sided glossy card (its back face culled) and an emissive panel; a point light."""
    v, i, uv = box((-2.0, -1.5, -6.0), (2.0, 1.5, 1.0))
    parts = [(v, i, uv, 0), (*quad((0.0, 0.0, -3.0), (0.8, 0.0, 0.0), (0.0, 0.8, 0.0)), 1),
             (*quad((0.9, -0.3, -4.0), (0.5, 0.0, 0.0), (0.0, 0.5, 0.0)), 2)]
    mats = [Material("wall", (0.7, 0.6, 0.5, 1.0)), Material("glass", (0.2, 0.8, 0.3, 0.5), alpha_mode="BLEND"),
            Material("card", (0.8, 0.2, 0.2, 1.0), double_sided=False, metallic=0.5, roughness=0.3)]
    if lights:
        parts.append((*quad((0.0, 1.45, -3.5), (0.6, 0.0, 0.0), (0.0, 0.0, 0.6)), 3))
        mats.append(Material("lamp", (0.1, 0.1, 0.1, 1.0), emissive=(4.0, 4.0, 3.5)))
    s = make_scene(parts, mats, [Light("point", (3.0, 3.0, 3.0), position=(-1.0, 1.0, -2.0))] if lights else [],
                   camera=HEAD)
    s.environment = environment
    return s


def frames(scene, wavefront: bool, **kw):
    kw.setdefault("denoise", False)
    r = Renderer(scene, width=WIDTH, device="cpu", notice=None, shading="path", path_wavefront=wavefront, **kw)
    return r, record(r, GAZES)


def assert_same_frames(scene, **kw):
    mega, two = frames(scene, False, **kw)
    wave, one = frames(scene, True, **kw)
    k = mega.pass_names.index("path")
    assert wave.pass_names == mega.pass_names[:k] + ("path-wavefront",) + mega.pass_names[k + 1:]
    assert_same_records(two, one)
    assert one[0][-1][2]["shadow"] > 0  # the paths traced something
    return wave


ANALYTIC = {
    "cutout_b0": dict(bounces=0),
    "cutout_b1": dict(bounces=1),
    "cutout_b3": dict(bounces=3),  # Russian roulette at depth 2 and 3
    "cutout_env_b2_full": dict(bounces=2, foveation=Foveation(enabled=False), environment=True),
    "cutout_env_b3_denoised": dict(bounces=3, environment=True, denoise=True),
    "cutout_classic_fill": dict(bounces=2, foveation=Foveation(map="classic")),  # texels under the inset
    # resident threads striding over each queue (768 on the CPU: fewer than the 2400 texels)
    "cutout_persistent_full": dict(bounces=3, foveation=Foveation(enabled=False), persistent=True),
}


@pytest.mark.parametrize("case", ANALYTIC)
def test_the_wavefront_gives_the_megakernels_frame(case):
    kw = dict(ANALYTIC[case])
    env = Environment(radiance=(0.3, 0.35, 0.4)) if kw.pop("environment", False) else None
    wave = assert_same_frames(cutout_room(environment=env), **kw)
    p = wave.graph.pass_named("path-wavefront")
    counts = p.queue_counts()
    if kw.get("persistent"):
        assert p.step_dim < counts[0]  # a thread takes several paths of a queue
    else:
        assert p.step_dim == p.walk.n_items
    assert len(counts) == 2 * (kw["bounces"] + 1)
    assert all(a >= b for a, b in zip(counts, counts[1:]))  # a queue only loses paths
    if kw["bounces"] == 3:
        assert counts[-2] < counts[4]  # roulette ended some at depth 2


@pytest.fixture(scope="module")
def cornell(shared_scenes_dir):
    return load_scene(shared_scenes_dir / "cornell_box")


@pytest.mark.parametrize("bounces", (0, 1, 2, 3))
def test_the_wavefront_gives_the_megakernels_cornell_box(cornell, bounces):
    assert_same_frames(cornell, bounces=bounces)


def test_the_wavefront_gives_the_megakernels_cornell_box_under_the_sky(shared_scenes_dir):
    s = load_scene(shared_scenes_dir / "cornell_box")
    s.environment = Environment(radiance=(0.5, 0.6, 0.7))
    assert_same_frames(s, bounces=2)


def test_the_wavefront_gives_the_megakernels_living_room(shared_scenes_dir):
    """Textures, normal maps, the inset, the denoiser's history."""
    assert_same_frames(load_scene(shared_scenes_dir / "modern_living_room_wig42"), bounces=2, denoise=True)


def _render(scene, bounces, wavefront):
    r = Renderer(scene, width=WIDTH, device="cpu", notice=None, shading="path", bounces=bounces, denoise=False,
                 path_wavefront=wavefront)
    f = r.render(gaze=GAZES[0])
    return r, f


def test_the_queues_hold_the_paths_the_megakernel_traces():
    """No light, emitter or sky: every ray the megakernel counts is a bounce ray, and a path's
    depth-b bounce does not depend on how many bounces follow (roulette draws by depth), so
    rays(b + 1) - rays(b) is depth b's bounce rays: the extend queue's count. The last shade's
    bounce is never traced (it could find no light), and the first shade queue holds every
    texel whose primary ray hit."""
    scene, top = cutout_room(lights=False), 3
    rays = [_render(scene, b, False)[1].rays["shadow"] for b in range(top + 1)]
    r, f = _render(scene, top, True)
    counts = r.graph.pass_named("path-wavefront").queue_counts()
    assert f.rays["shadow"] == rays[-1]
    assert [counts[2 * b + 1] for b in range(top)] == [rays[b + 1] - rays[b] for b in range(top)]
    assert counts[2 * top + 1] == 0
    hits = sum(int((r.graph.output(p + "material").numpy() >= 0).sum()) for p in ("", "inset_"))
    assert counts[0] == hits > 0
    assert all(counts[2 * b + 1] > 0 for b in range(top))  # the oracle is not 0 == 0


def test_the_wavefront_with_the_fused_launch_is_refused(default_scene):
    with pytest.raises(FovrayError, match=r"path_wavefront with path_fused is not usable: allowed one of them"):
        Renderer(default_scene, width=32, height=24, device="cpu", notice=None, shading="path", path_fused=True,
                 path_wavefront=True)


def test_the_store_follows_a_new_buffer():
    """A new foveation resizes the buffers and rebinds the pass: the store is made again for the
    new walk, and the frame is still the megakernel's."""
    scene = cutout_room()
    images = []
    for wavefront in (False, True):
        r = Renderer(scene, width=WIDTH, device="cpu", notice=None, shading="path", bounces=1, denoise=False,
                     path_wavefront=wavefront)
        r.render()
        r.set_foveation(Foveation(ratio=0.5))
        images.append(r.render().aov("color"))
    p = r.graph.pass_named("path-wavefront")
    assert p.store.vertex.shape[0] == p.walk.n_items
    assert images[0].tobytes() == images[1].tobytes()
