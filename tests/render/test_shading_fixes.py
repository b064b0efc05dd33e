"""Review fixes in shading and the log-polar buffer: shadow rays leave the surface along the
geometric normal by a distance-scaled offset, a light on the surface is harmless, and reading
the buffer after the frame shows what the display used."""

from __future__ import annotations

import json
import math

import numpy as np

from analytic_scenes import grey, make_scene, point_light, quad, renderer
from fovray.octahedral import oct_decode, oct_encode
from fovray.render import Foveation
from fovray.scene import Light


def _floor_scene(normals_tilt_deg: float, light_dir, far: float = 1.0):
    """A floor y = -far, seen from the origin looking down -Z, 40 far wide, with vertex normals tilted
    towards +x by `normals_tilt_deg` (a bumpy-surface normal map, in effect)."""
    v, i, uv = quad((0.0, -far, -20.0 * far), (20.0 * far, 0, 0), (0, 0, -20.0 * far))
    t = math.radians(normals_tilt_deg)
    n = np.tile([math.sin(t), math.cos(t), 0.0], (4, 1))
    lights = [Light("directional", direction=tuple(light_dir), intensity=(1.0, 1.0, 1.0))]
    return make_scene([(v, i, uv, 0)], [grey()], lights, normals=n)


def test_the_octahedral_normal_code_is_tight_and_matches_its_warp_twin():
    rng = np.random.default_rng(3)
    n = rng.normal(size=(4000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    back = oct_decode(oct_encode(n))
    assert np.degrees(np.arccos(np.clip(np.sum(back * n, axis=1), -1, 1))).max() < 0.01
    # the kernels' twin: the G-buffer's code for a known plane decodes to its facing normal
    s = _floor_scene(0.0, (0.3, -1.0, 0.2))
    r = renderer(s, 32, 24, foveation=Foveation(enabled=False))
    r.render()
    hit = r.read_buffer("material").numpy() >= 0
    code = r.read_buffer("geo_normal").numpy()[hit]
    assert np.allclose(oct_decode(code), [0.0, 1.0, 0.0], atol=1e-4)
    assert np.array_equal(code, np.broadcast_to(oct_encode(np.array([0.0, 1.0, 0.0])), code.shape))


def test_tilted_shading_normals_do_not_shadow_their_own_surface():
    # Light at 60 deg from the floor's normal; shading normals tilted 70 deg towards it. An offset
    # along the shading normal is nearly tangential and the shadow ray re-hits the floor; along
    # the geometric normal it clears it: every floor pixel is lit, far away too.
    for far in (1.0, 300.0):
        s = _floor_scene(70.0, (-math.sin(math.radians(60)), -math.cos(math.radians(60)), 0.0), far)
        r = renderer(s, 64, 48, foveation=Foveation(enabled=False))
        f = r.render()
        mat = f.aov("material")[..., 0]
        color = f.aov("color")
        lit = color[mat >= 0, 0]
        assert lit.size > 500
        assert lit.min() > 0.05 + 1e-3, f"self-shadowed texels at distance {far}"


def test_a_point_light_on_the_surface_gives_finite_colour_and_strict_json(tmp_path):
    v, i, uv = quad((0.0, 0.0, -3.0), (2.0, 0, 0), (0, 2.0, 0))
    s = make_scene([(v, i, uv, 0)], [grey()], [point_light((0.0, 0.0, -3.0), 5.0)])
    r = renderer(s, 33, 25, foveation=Foveation(enabled=False))
    f = r.render()
    assert np.all(np.isfinite(f.lp_aov("color")))
    assert np.all(np.isfinite(f.aov("color")))
    paths = f.save(tmp_path / "x.png")
    json.loads(paths[1].read_text(), parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))


def test_reading_the_buffer_after_a_blurred_frame_shows_what_the_display_used():
    from fovray.scene import default_scene

    r = renderer(default_scene(), 96, 72, foveation=Foveation(blur=4.0, alpha=1.0, ratio=0.5, map="classic"))
    f = r.render(gaze=(0.4, 0.6))
    assert r.plan.inset_side > 0 and f.inset[0][1] > 0  # an inset, with filled columns
    shown = r.read_buffer("color").numpy().copy()  # as the inverse pass read it
    assert np.array_equal(f.lp_aov("color"), shown)  # after the G-buffer under the inset is completed
