"""The frame graph: the pass contract, the registry every table reads, a pinned default frame,
and a pass added from outside without touching the Renderer."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import warp as wp

from fovray.display.transform import DisplaySettings
from fovray.errors import FovrayError
from fovray.render import Foveation, Renderer
from fovray.render import FRAME_PASSES, PASS_NAMES
from fovray.render.graph import BUFFER, DISPLAY, Context, FrameGraph, Pass, Reflection, Resource
from fovray.render.plan import FoveationPlan
from fovray.scene import default_scene

# The default scene at 96 x 72 per eye, gaze (0.45, 0.55), on the CPU: image hash and rays traced,
# under the display transform of the frames before it existed (clip at EV 0: the plain sRGB encode),
# so these hashes date from before the render refactor: no pixel of it moved. A change here is a
# change of the picture: make it on purpose, and say why in the commit.
CLIP = DisplaySettings("clip")
PINNED = {
    "foveated": (Foveation(), "00065644639d8814", {"primary": 3260, "shadow": 6158}),
    "full": (Foveation(enabled=False), "2111fad9ee70b46b", {"primary": 13824, "shadow": 25775}),
    "no_inset": (Foveation(inset=False, ratio=0.5, alpha=2.0), "c2f5a7a8436bec1b", {"primary": 6624, "shadow": 12591}),
    "classic": (Foveation(map="classic", shape="display"), "e4a6580731e23ad6", {"primary": 3372, "shadow": 6306}),
}


@pytest.fixture(scope="module")
def scene():
    return default_scene()


@pytest.mark.parametrize("name", PINNED)
def test_the_default_frame_is_pinned(scene, name):
    fov, digest, rays = PINNED[name]
    f = Renderer(scene, width=96, height=72, device="cpu", foveation=fov, display=CLIP,
                 notice=None).render(gaze=(0.45, 0.55))
    assert hashlib.sha256(f.image.tobytes()).hexdigest()[:16] == digest
    assert f.rays == rays


# The same frames with the default display transform (agx at EV 0, docs/display_transform.md).
PINNED_DEFAULT = {"foveated": "30da76cb7f195542", "full": "d4a157c06e4f9ffc"}


@pytest.mark.parametrize("name", PINNED_DEFAULT)
def test_the_default_display_transform_is_pinned(scene, name):
    f = Renderer(scene, width=96, height=72, device="cpu", foveation=PINNED[name][0],
                 notice=None).render(gaze=(0.45, 0.55))
    assert hashlib.sha256(f.image.tobytes()).hexdigest()[:16] == PINNED_DEFAULT[name]


def test_one_registry_names_the_passes_and_each_reflects_what_it_touches():
    assert PASS_NAMES == ("gbuffer", "gbuffer+shade", "shade", "path", "gbuffer+path", "path-wavefront",
                          "edge-samples", "fill", "accumulate", "denoise", "blur", "exposure", "inverse", "taa", "supersample")
    plan = FoveationPlan.make(Foveation(), 64, 48, 60.0)
    for cls in FRAME_PASSES:
        refl = cls().reflect(plan)
        assert refl.outputs and all(isinstance(r, Resource) for r in refl.outputs), cls.name


def test_which_passes_run_follows_the_plan(scene):
    r = Renderer(scene, width=64, height=48, device="cpu", notice=None, fused=False)
    assert r.pass_names == ("gbuffer", "shade", "blur", "inverse")  # the annular map: nothing to fill
    r.set_foveation(Foveation(map="classic"))
    assert r.pass_names == ("gbuffer", "shade", "fill", "blur", "inverse")
    r.set_foveation(Foveation(enabled=False))
    assert r.pass_names == ("gbuffer", "shade", "inverse")
    fused = Renderer(scene, width=64, height=48, device="cpu", notice=None,  # fused: the default
                     foveation=Foveation(blur=0, map="classic"))
    assert fused.pass_names == ("gbuffer+shade", "fill", "inverse")
    assert set(fused.render(profile=True).timings_ms) == {"gbuffer+shade", "fill", "inverse", "frame"}


class _ReadsNothingWritten(Pass):
    name = "orphan"

    def reflect(self, plan):
        return Reflection(inputs=("history",), outputs=(Resource("x", BUFFER, float),))


def test_an_input_without_a_producer_is_refused():
    plan = FoveationPlan.make(Foveation(), 64, 48, 60.0)
    with pytest.raises(FovrayError, match="reads 'history', which no earlier pass writes"):
        FrameGraph([_ReadsNothingWritten()], plan, "cpu")


# -- a pass added from outside: the README's example ---------------------------------------------


@wp.kernel
def _luma(color: wp.array2d(dtype=wp.vec3), out: wp.array2d(dtype=float)):
    i, j = wp.tid()
    c = color[i, j]
    out[i, j] = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


class LumaPass(Pass):
    """Rec. 709 luminance of the shaded buffer, for an exposure meter."""

    name = "luma"

    def reflect(self, plan):
        return Reflection(inputs=("color",), outputs=(Resource("luma", BUFFER, float, "linear luminance"),))

    def bind(self, ctx: Context):  # once per configuration: the launch's arguments, from the plan
        self.dim = (ctx.plan.rows, 2 * ctx.plan.cols)
        self.inputs = [ctx.buffers["color"], ctx.buffers["luma"]]

    def execute(self, ctx: Context):  # every frame: launches only
        wp.launch(_luma, dim=self.dim, device=ctx.device, inputs=self.inputs)


def test_a_new_pass_is_a_class_and_a_line_in_the_list(scene):
    k = PASS_NAMES.index("inverse")
    passes = FRAME_PASSES[:k] + (LumaPass,) + FRAME_PASSES[k:]
    r = Renderer(scene, width=48, height=32, device="cpu", notice=None, passes=passes)
    f = r.render(profile=True)
    assert "luma" in f.timings_ms and r.pass_names[-2:] == ("luma", "inverse")
    c = f.lp_aov("color")
    expected = 0.2126 * c[..., 0] + 0.7152 * c[..., 1] + 0.0722 * c[..., 2]
    assert np.allclose(r.graph.output("luma").numpy(), expected, atol=1e-6)
    # the frame itself is unchanged by a pass that only reads
    plain = Renderer(scene, width=48, height=32, device="cpu", notice=None).render()
    assert np.array_equal(plain.image, f.image)


def test_display_resources_take_the_display_shape():
    plan = FoveationPlan.make(Foveation(), 64, 48, 60.0)

    class Writes(Pass):
        name = "w"

        def reflect(self, plan):
            return Reflection(outputs=(Resource("d", DISPLAY, wp.uint32),))

    g = FrameGraph([Writes()], plan, "cpu")
    assert g.buffers["d"].shape == (48, 128)


@pytest.mark.parametrize("fov", [Foveation(), Foveation(enabled=False)])
@pytest.mark.parametrize("tile", [(8, 4), (0, 0)])
def test_pairing_the_eyes_in_neighbouring_threads_gives_the_same_frame(scene, fov, tile):
    a = Renderer(scene, width=50, height=38, device="cpu", foveation=fov, tile=tile, notice=None).render(gaze=(0.4, 0.6))
    b = Renderer(scene, width=50, height=38, device="cpu", foveation=fov, tile=tile, pair_eyes=True,
                 notice=None).render(gaze=(0.4, 0.6))
    assert np.array_equal(a.image, b.image) and a.rays == b.rays
    assert np.array_equal(a.lp_aov("depth"), b.lp_aov("depth"), equal_nan=True)


@pytest.mark.parametrize("fov", [Foveation(), Foveation(enabled=False)])
def test_the_thread_tile_changes_which_thread_traces_a_texel_not_the_frame(scene, fov):
    frames = [Renderer(scene, width=50, height=38, device="cpu", foveation=fov, tile=t, notice=None).render(gaze=(0.4, 0.6))
              for t in ((16, 8), (8, 4), (3, 5), (0, 0))]
    for f in frames[1:]:
        assert np.array_equal(frames[0].image, f.image) and frames[0].rays == f.rays


def test_the_default_tile_is_one_everywhere():
    """The CLI's --tile and a sweep task's tile default to LaunchSettings.tile (they are spelled
    out there to keep those modules free of the renderer's imports)."""
    import inspect

    from fovray.cli import build_parser
    from fovray.options import parse_tile
    from fovray.render.settings import LaunchSettings
    from fovray.sweep.tasks import RendererSpec

    assert inspect.signature(Renderer).parameters["tile"].default == LaunchSettings.tile
    assert RendererSpec().tile == LaunchSettings.tile
    assert parse_tile(build_parser().parse_args(["render"]).tile) == LaunchSettings.tile


@pytest.mark.parametrize("fov", [Foveation(), Foveation(enabled=False)])
@pytest.mark.parametrize("fused", [True, False])
def test_persistent_threads_drawing_texels_from_a_counter_give_the_same_frame(scene, fov, fused):
    from fovray.render.settings import LaunchSettings, resident_threads

    a = Renderer(scene, width=50, height=38, device="cpu", foveation=fov, fused=fused, notice=None)
    b = Renderer(scene, width=50, height=38, device="cpu", foveation=fov, fused=fused, persistent=True, notice=None)
    walk = b.graph.passes[0].walk  # the trace pass's own
    assert b.graph.passes[0].name.startswith("gbuffer")
    assert walk.n_resident < walk.n_items  # most texels are drawn from the counter
    for _ in range(2):  # the counter starts again each frame
        fa, fb = a.render(gaze=(0.4, 0.6)), b.render(gaze=(0.4, 0.6))
        assert np.array_equal(fa.image, fb.image) and fa.rays == fb.rays
        assert np.array_equal(fa.lp_aov("depth"), fb.lp_aov("depth"), equal_nan=True)
    assert int(walk.work.numpy()[0]) >= walk.n_items - walk.n_resident
    # an H100 (132 SMs) at the default cap 80 keeps 6 blocks of 128 an SM; uncapped, a guessed 128
    assert resident_threads(LaunchSettings(), 132) == 132 * 768
    assert resident_threads(LaunchSettings(max_registers=None, block_dim=32), 2) == 2 * 16 * 32
