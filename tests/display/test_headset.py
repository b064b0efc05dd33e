"""Headset model: asymmetric frusta, presets against their cited records, hidden-area masks, bad files."""

from __future__ import annotations

import copy
import json
import math
import os
from importlib import resources

import numpy as np
import pytest

from fovray.errors import FovrayError
from fovray.display.headset import (EyeView, Fov, Pose, eccentricity_deg, hidden_area_mask, hidden_fraction, mesh_area,
                                    outline_hidden_area, pixel_angle_deg, pixels_per_degree, triangle_mask)
from fovray.display.headset_file import headset_from_json, load_headset, preset_names

D = math.radians


def _eye(left=-50.0, right=40.0, up=35.0, down=-45.0, w=90, h=80, **kw):
    return EyeView("left", Fov(D(left), D(right), D(up), D(down)), w, h, **kw)


# ------------------------------------------------------------------------ asymmetric projection

def test_point_at_known_angles_lands_on_known_pixel():
    eye = _eye()
    tl, tr, tu, td = math.tan(D(-50)), math.tan(D(40)), math.tan(D(35)), math.tan(D(-45))
    # the four frustum edges and the optical axis, written out from the DESIGN.md formula
    cases = [((tl, 0.0), (0.0, tu / (tu - td) * 80)), ((tr, 0.0), (90.0, tu / (tu - td) * 80)),
             ((0.0, tu), (-tl / (tr - tl) * 90, 0.0)), ((0.0, td), (-tl / (tr - tl) * 90, 80.0)),
             ((0.0, 0.0), (90 * 1.1917535925942100 / (1.1917535925942100 + 0.8390996311772800),
                           80 * 0.7002075382097097 / (0.7002075382097097 + 1.0)))]
    for (a, b), (x, y) in cases:
        px, py = eye.project(np.array([a, b, -1.0]) * 3.7)  # any point on the ray
        assert px == pytest.approx(x, abs=1e-9) and py == pytest.approx(y, abs=1e-9)
    # a point 20 deg right of and 10 deg above the axis (azimuth / elevation on the tangent plane)
    a, b = math.tan(D(20)), math.tan(D(10))
    px, py = eye.project([a, b, -1.0])
    assert px == pytest.approx(90 * (a - tl) / (tr - tl)) and py == pytest.approx(80 * (tu - b) / (tu - td))
    assert eye.directions(px, py) @ np.array([a, b, -1.0]) / math.sqrt(a * a + b * b + 1) == pytest.approx(1.0)
    assert eye.directions(px, py)[2] < 0  # looks along -z


def test_mirrored_eyes_mirror_pixels():
    left = _eye()
    right = EyeView("right", left.angles.mirrored(), left.width, left.height)
    rng = np.random.default_rng(3)
    a, b = rng.uniform(-0.8, 0.8, 50), rng.uniform(-0.6, 0.6, 50)
    xl, yl = left.project(np.stack([a, b, -np.ones_like(a)], -1))
    xr, yr = right.project(np.stack([-a, b, -np.ones_like(a)], -1))
    np.testing.assert_allclose(xl, left.width - xr, atol=1e-9)
    np.testing.assert_allclose(yl, yr, atol=1e-12)
    q = load_headset("quest2")  # the preset's eyes are mirror images too
    xl, _ = q.left.project([0.3, 0.1, -1.0])
    xr, _ = q.right.project([-0.3, 0.1, -1.0])
    assert xl == pytest.approx(q.left.width - xr, abs=1e-6)


def test_intrinsics_agree_with_pinhole():
    pinhole = pytest.importorskip("fovray.display.pinhole")
    eye = _eye()
    k, p = eye.intrinsics(), eye.intrinsics_params()
    for name in ("width", "height", "fx", "fy", "cx", "cy"):
        assert getattr(k, name) == pytest.approx(p[name], rel=1e-12)
    x, y = np.array([0.5, 44.0, 89.5]), np.array([0.5, 40.0, 79.5])
    a, b = pinhole.pixel_to_tangent(x, y, k)
    ta, tb = eye.tangents_at(x, y)
    np.testing.assert_allclose(a, ta, atol=1e-12)
    np.testing.assert_allclose(b, tb, atol=1e-12)


def test_cant_turns_the_eye_outward():
    index = load_headset("index")
    fl, ul, rl = index.left.axes_in_head()
    fr, _, _ = index.right.axes_in_head()
    s, c = math.sin(D(5)), math.cos(D(5))  # the record's matrices: 0.087156, 0.996195
    np.testing.assert_allclose(fl, [-s, 0, -c], atol=1e-6)
    np.testing.assert_allclose(fr, [s, 0, -c], atol=1e-6)
    np.testing.assert_allclose(ul, [0, 1, 0], atol=1e-9)
    # Index_Native_R144.md's eye-to-head matrices, 3x3 part
    np.testing.assert_allclose(index.left.pose.rotation(), [[0.996195, 0, 0.087156], [0, 1, 0], [-0.087156, 0, 0.996195]], atol=1e-6)
    np.testing.assert_allclose(index.right.pose.rotation(), [[0.996195, 0, -0.087156], [0, 1, 0], [0.087156, 0, 0.996195]], atol=1e-6)
    np.testing.assert_allclose(Pose().rotation(), np.eye(3))
    q = Pose(orientation=(0.0, 0.0, math.sin(D(45)), math.cos(D(45)))).rotation()  # 90 deg about z: x -> y
    np.testing.assert_allclose(q @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    pos, f, u, r = index.left.world_frame([1, 2, 3], [0, 0, 1], [0, 1, 0], [-1, 0, 0])  # head looks +z
    np.testing.assert_allclose(pos, [1.029, 2, 3], atol=1e-9)  # 29 mm left of the head: +x here
    np.testing.assert_allclose(f, [s, 0, c], atol=1e-6)


def test_default_gaze_is_the_optical_axis():
    eye = _eye()
    p = eye.intrinsics_params()
    assert eye.default_gaze_px() == pytest.approx((p["cx"], p["cy"]))
    np.testing.assert_allclose(eye.directions(*eye.default_gaze_px()), [0, 0, -1], atol=1e-12)
    lensed = _eye(lens_centre=(0.25, 0.75))
    assert lensed.default_gaze_px() == pytest.approx((22.5, 60.0))
    for name in preset_names():
        for e in load_headset(name).eyes:
            np.testing.assert_allclose(e.directions(*e.default_gaze_px()), [0, 0, -1], atol=1e-9)


# ------------------------------------------------------------------------------- pixel angles

def test_pixels_per_degree_and_pixel_solid_angles():
    eye = _eye(w=120, h=100)
    p = eye.intrinsics_params()
    assert pixels_per_degree(eye) == pytest.approx((p["fx"] * math.pi / 180, p["fy"] * math.pi / 180))
    ang = pixel_angle_deg(eye)
    assert ang.shape == (100, 120)
    axis = pixel_angle_deg(eye, p["cx"], p["cy"])
    assert axis == pytest.approx(math.degrees(1 / math.sqrt(p["fx"] * p["fy"])))
    assert ang.max() <= axis + 1e-12

    # the pixels' solid angles add up to the frustum's (closed form over a tangent rectangle)
    def omega(a, b):
        return math.atan(a * b / math.sqrt(1 + a * a + b * b))
    tl, tr, tu, td = eye.angles.tangents()
    exact = omega(tr, tu) - omega(tl, tu) - omega(tr, td) + omega(tl, td)
    assert float((np.radians(ang) ** 2).sum()) == pytest.approx(exact, rel=1e-4)


def test_eccentricity_of_known_directions():
    eye = _eye()
    gaze = eye.default_gaze_px()
    x, y = eye.project([math.tan(D(30)), 0.0, -1.0])
    assert float(eccentricity_deg(eye, gaze, x, y)) == pytest.approx(30.0, abs=1e-9)
    x, y = eye.project([math.tan(D(20)), 0.0, -1.0])
    assert float(eccentricity_deg(eye, eye.project([-math.tan(D(10)), 0, -1.0]), x, y)) == pytest.approx(30.0, abs=1e-9)
    assert eccentricity_deg(eye, gaze).shape == (80, 90)


# ----------------------------------------------------------------------------------- hidden area

def test_hidden_mask_of_a_known_triangle():
    n = 16
    tri = [[0, 0], [1, 0], [0, 1]]  # the hypotenuse is a right/bottom edge: centres on it stay out
    m = triangle_mask(tri, n, n)
    assert int(m.sum()) == n * (n - 1) // 2
    eye = _eye(w=n, h=n, hidden_area=np.array([tri], float))
    assert hidden_fraction(eye) == pytest.approx((n - 1) / (2 * n))
    # a thin, tilted triangle: area 0.3 of a 200 x 150 target, error bounded by its outline
    tri = np.array([[[0.1, 0.05], [0.9, 0.35], [0.3, 0.8]]])
    assert mesh_area(tri) == pytest.approx(0.5 * abs(0.8 * 0.75 - 0.3 * 0.2))
    eye = _eye(w=200, h=150, hidden_area=tri)
    assert hidden_fraction(eye) == pytest.approx(mesh_area(tri), abs=2.5 / 150)


def test_top_left_rule_covers_each_centre_once():
    w, h = 24, 16
    halves = [[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]]  # the diagonal hits centres exactly
    counts = sum(triangle_mask(t, w, w).astype(int) for t in halves)
    assert counts.min() == 1 and counts.max() == 1
    fan = [[[0.5, 0.5], a, b] for a, b in (([0, 0], [1, 0]), ([1, 0], [1, 1]), ([1, 1], [0, 1]), ([0, 1], [0, 0]))]
    counts = sum(triangle_mask(t, w, h).astype(int) for t in fan)
    assert counts.min() == 1 and counts.max() == 1
    assert triangle_mask([[0, 0], [0.5, 0.5], [1, 1]], w, h).sum() == 0  # degenerate: nothing


def test_outline_approximation_hits_its_fraction_and_extents():
    fov = Fov(D(-52), D(45), D(48), D(-50))
    ext = Fov(D(-50), D(45), D(46), D(-50))
    tris = outline_hidden_area(fov, 0.12, ext)
    assert mesh_area(tris) == pytest.approx(0.12, abs=1e-6)
    eye = EyeView("left", fov, 400, 400, hidden_area=tris)
    m = hidden_area_mask(eye)
    assert m.mean() == pytest.approx(0.12, abs=0.01)
    cx, cy = eye.default_gaze_px()
    row = np.nonzero(~m[int(cy)])[0]
    col = np.nonzero(~m[:, int(cx)])[0]
    tx, _ = eye.tangents_at(np.array([row[0], row[-1] + 1.0]), cy)
    _, ty = eye.tangents_at(cx, np.array([col[0], col[-1] + 1.0]))
    np.testing.assert_allclose(np.degrees(np.arctan(tx)), [-50, 45], atol=0.3)
    np.testing.assert_allclose(np.degrees(np.arctan(ty)), [46, -50], atol=0.3)
    assert not m[int(cy), int(cx)]
    with pytest.raises(FovrayError, match="fraction 0.01 is not usable"):
        outline_hidden_area(fov, 0.01, Fov(D(-30), D(30), D(30), D(-30)))  # the extents alone hide more
    with pytest.raises(FovrayError, match="optical axis"):
        outline_hidden_area(Fov(D(5), D(45), D(40), D(-40)), 0.1)


# ---------------------------------------------------------------------------------------- presets

# Independent transcription of the cited records (HMD Geometry Database, github.com/risa2000/hmdgdb,
# hmd_cfgs/<record>.md): raw LRBT tangents per eye (left, right, bottom, top), recommended size,
# eye x offset (m), hidden mesh area. Maker/estimate figures as written in the data file's sources.
CITED = {
    # Quest2_Native_R72.md, 2020-10-14 20:24:44: size [2352, 2368], x -/+0.03175, mesh area 7.12 %
    "quest2": dict(left=(-1.279942, 1.000000, -1.191754, 1.110613), right=(-1.000000, 1.279942, -1.191754, 1.110613),
                   size=(2352, 2368), x=0.03175, area=0.0712, hz=90.0),
    # MetaQuest3_Native_R72.md, 2023-10-13 21:03:24: size [2064, 2240], x -/+0.034147, mesh area 10.66 %
    "quest3": dict(left=(-1.376382, 0.839100, -1.428148, 0.965689), right=(-0.839100, 1.376382, -1.428148, 0.965689),
                   size=(2064, 2240), x=0.034147, area=0.1066, hz=90.0),
    # Index_Native_R144.md, 2019-08-30 20:51:12: size [2468, 2740], x -/+0.029, 5 deg cant, mesh area 24.88 %
    "index": dict(left=(-1.279120, 1.258676, -1.408557, 1.413973), right=(-1.257541, 1.281748, -1.407222, 1.415720),
                  size=(2468, 2740), x=0.029, area=0.2488, hz=90.0),
    # PICO4_Native_R90.md, 2022-10-03 19:32:53: size [2160, 2160], x -/+0.032, no mesh
    "pico4": dict(left=(-1.279942, 1.279942, -1.279942, 1.279942), right=(-1.279942, 1.279942, -1.279942, 1.279942),
                  size=(2160, 2160), x=0.032, area=0.0, hz=90.0),
    # VarjoXR-4_Native_R90.md, 2025-04-11 15:36:59: angles, x -/+0.035746, no mesh; size: the panel, 3840 x 3744
    "varjo_xr4": dict(left=(-1.548176, 1.006582, -1.268762, 1.258663), right=(-1.006582, 1.548176, -1.268762, 1.258663),
                      size=(3840, 3744), x=0.035746, area=0.0, hz=90.0),
    # ESTIMATE (no geometry published): 3660 x 3200 (iFixit), -54/+46 H, +40.39/-51.52 V deg, 63 mm IPD
    "visionpro_class": dict(left=tuple(math.tan(D(v)) for v in (-54.0, 46.0, -51.52, 40.39)),
                            right=tuple(math.tan(D(v)) for v in (-46.0, 54.0, -51.52, 40.39)),
                            size=(3660, 3200), x=0.0315, area=0.0, hz=90.0),
}


def test_presets_match_their_cited_values():
    doc = json.loads(resources.files("fovray").joinpath("data/headsets.json").read_text())["headsets"]
    assert sorted(doc) == sorted(CITED) == sorted(preset_names())
    for name, want in CITED.items():
        h = load_headset(name)
        for key in ("angles", "size", "pose", "hidden_area", "refresh_hz", "lens_centre", "k1_k2"):
            assert doc[name]["sources"].get(key), f"{name}: no source for {key}"
        assert h.nominal_hz == want["hz"] and h.budget_ms == pytest.approx(1000 / want["hz"])
        for eye, side, sign in ((h.left, "left", -1), (h.right, "right", 1)):
            tl, tr, tu, td = eye.angles.tangents()
            np.testing.assert_allclose((tl, tr, td, tu), want[side], atol=2e-6, err_msg=f"{name} {side}")
            assert (eye.width, eye.height) == want["size"]
            assert eye.pose.position == pytest.approx((sign * want["x"], 0.0, 0.0))
            assert mesh_area(eye.hidden_area) == pytest.approx(want["area"], abs=6e-5)
        assert h.ipd == pytest.approx(2 * want["x"], abs=1e-6)


def test_oculus_sizes_match_the_records_pixels_per_tan():
    # the Oculus records also give "pixels per tan" (Quest2_Native_R72.md: 1029.04, 1026.28;
    # MetaQuest3_Native_R72.md: 931.75, 933.94): the recommended size is that density over the frustum
    for name, ppt in (("quest2", (1029.04, 1026.28)), ("quest3", (931.75, 933.94))):
        for eye in load_headset(name).eyes:
            p = eye.intrinsics_params()
            assert (p["fx"], p["fy"]) == pytest.approx(ppt, rel=0.005)


def test_index_mesh_reproduces_the_records_visible_field():
    # Index_Native_R144.md's "raw FOV" is the visible extent after the hidden area: left eye -49.00 / +47.98
    # deg on the horizontal axis, right eye -47.95 / +49.06; the mesh comes from another source (OpenXR).
    index = load_headset("index")
    for eye, want in ((index.left, (-49.00, 47.98)), (index.right, (-47.95, 49.06))):
        m = hidden_area_mask(eye)
        cx, cy = eye.default_gaze_px()
        vis = np.nonzero(~m[int(cy)])[0]
        tx, _ = eye.tangents_at(np.array([vis[0], vis[-1] + 1.0]), cy)
        np.testing.assert_allclose(np.degrees(np.arctan(tx)), want, atol=0.1)


def test_presets_hidden_fraction_matches_mesh_area_at_small_size():
    # a quarter-size Quest 3 keeps the fraction: the mask is resolution independent up to the outline
    q3 = load_headset("quest3").left
    small = EyeView("left", q3.angles, 258, 280, hidden_area=q3.hidden_area)
    assert hidden_fraction(small) == pytest.approx(0.1066, abs=0.005)
    # and its outline passes through the record's visible "head FOV" on the axes: -54.00 / +40.00 H,
    # +43.98 / -54.27 V deg (MetaQuest3_Native_R72.md, left eye)
    m = hidden_area_mask(small)
    cx, cy = small.default_gaze_px()
    row, col = np.nonzero(~m[int(cy)])[0], np.nonzero(~m[:, int(cx)])[0]
    tx, _ = small.tangents_at(np.array([row[0], row[-1] + 1.0]), cy)
    _, ty = small.tangents_at(cx, np.array([col[0], col[-1] + 1.0]))
    np.testing.assert_allclose(np.degrees(np.arctan(tx)), [-54.00, 40.00], atol=0.4)
    np.testing.assert_allclose(np.degrees(np.arctan(ty)), [43.98, -54.27], atol=0.4)


# ----------------------------------------------------------------------------------- user files

def _user() -> dict:
    tl, tu = math.tan(-0.9), math.tan(0.8)
    return {"schema": "fovray.headset/1", "name": "my-headset", "title": "pasted from a runtime",
            "refresh_hz": [72, 90.0], "nominal_hz": 90, "ipd": 0.064,
            "eyes": {"left": {"angles": {"angleLeft": -0.9, "angleRight": 0.7, "angleUp": 0.8, "angleDown": -0.85},
                              "width": 40, "height": 36,
                              "pose": {"position": [-0.032, 0, 0], "orientation": [0, 0.0436194, 0, 0.9990482]},
                              "hidden_area": {"convention": "tangent",
                                              "triangles": [[[tl, tu], [tl + 0.5, tu], [tl, tu - 0.5]]]},
                              "lens_centre": [0.55, 0.5], "k1": 0.22, "k2": 0.24},
                     "right": {"angles": {"angleLeft": -0.7, "angleRight": 0.9, "angleUp": 0.8, "angleDown": -0.85},
                               "width": 40, "height": 36,
                               "pose": {"position": [0.032, 0, 0], "orientation": [0, -0.0436194, 0, 0.9990482]},
                               "hidden_area": {"convention": "target_y_up", "triangles": [[[1, 1], [0.8, 1], [1, 0.7]]]}}},
            "sources": {"angles": "xrLocateViews"}, "notes": ["a test"]}


def _write(tmp_path, d, name="h.json"):
    p = tmp_path / name
    p.write_text(json.dumps(d))
    return p


def test_user_file_round_trips(tmp_path):
    path = _write(tmp_path, _user())
    before = path.read_bytes()
    h = load_headset(path)
    assert path.read_bytes() == before
    left, right = h.eyes
    # conventions converted to target_y_down: the tangent-space corner (tl, tu) is the target's (0, 0)
    np.testing.assert_allclose(left.hidden_area[0, 0], [0, 0], atol=1e-12)
    np.testing.assert_allclose(right.hidden_area[0], [[1, 0], [0.8, 0], [1, 0.3]], atol=1e-12)
    assert left.lens_centre_px() == pytest.approx((22.0, 18.0))
    again = load_headset(_write(tmp_path, json.loads(json.dumps(h.to_json())), "again.json"))
    assert again.to_json() == h.to_json()
    for a, b in zip(h.eyes, again.eyes):
        assert a.angles == b.angles and a.pose == b.pose and (a.width, a.height) == (b.width, b.height)
        assert (a.lens_centre, a.k1, a.k2) == (b.lens_centre, b.k1, b.k2)
        np.testing.assert_array_equal(a.hidden_area, b.hidden_area)
    assert (again.refresh_hz, again.nominal_hz, again.ipd, again.title) == ((72.0, 90.0), 90.0, 0.064, "pasted from a runtime")
    for name in preset_names():  # presets too (their approximate meshes are written out as triangles)
        p = load_headset(name)
        assert headset_from_json(json.loads(json.dumps(p.to_json()))).to_json() == p.to_json()


def test_with_ipd_moves_eyes_symmetrically():
    h = load_headset("quest3").with_ipd(0.06)
    assert h.left.pose.position == pytest.approx((-0.03, 0, 0)) and h.right.pose.position == pytest.approx((0.03, 0, 0))
    assert h.ipd == 0.06
    with pytest.raises(FovrayError, match="ipd"):
        h.with_ipd(float("nan"))


def _set(d, keys, value):
    d = copy.deepcopy(d)
    node = d
    for k in keys[:-1]:
        node = node[k]
    if value is _DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return d


_DELETE = object()
L = ("eyes", "left")
BAD = [
    ((*L, "angles", "angleLeft"), 0.75, "angleRight"),  # left >= right
    ((*L, "angles", "angleUp"), -0.9, "angleUp"),  # up <= down
    ((*L, "angles", "angleLeft"), -1.5708, "angleLeft"),  # outside (-pi/2, pi/2)
    ((*L, "angles", "angleDown"), "-0.8", "angleDown"),
    ((*L, "width"), 7, "width"),
    ((*L, "height"), 16385, "height"),
    ((*L, "width"), 40.0, "width"),
    ((*L, "width"), True, "width"),
    ((*L, "height"), 10 ** 400, "height"),
    ((*L, "k2"), 10 ** 400, "k2"),
    ((*L, "k1"), None, "k1"),
    ((*L, "pose", "orientation"), [0, 0, 0, 2], "orientation"),
    ((*L, "pose", "position"), [0, 0], "position"),
    ((*L, "lens_centre"), [1.5, 0.5], "lens_centre"),
    ((*L, "k1"), 11, "k1"),
    ((*L, "hidden_area", "convention"), "uv", "convention"),
    ((*L, "hidden_area", "triangles"), [[[0, 0], [1, 0]]], "triangles"),
    (("eyes", "right", "hidden_area", "triangles"), [[[0, 0], [2, 0], [0, 1]]], "triangles"),
    ((*L, "angles", "angleWide"), 1.0, "angleWide"),
    (("refresh_hz",), [], "refresh_hz"),
    (("nominal_hz",), 120, "nominal_hz"),
    (("ipd",), 0.07, "ipd"),
    (("schema",), "fovray.headset/2", "schema"),
    (("name",), "", "name"),
    (("eyes", "right"), _DELETE, "eyes.right"),
    (("colour",), "blue", "colour"),
]


@pytest.mark.parametrize("keys,value,named", BAD, ids=[b[2] + str(i) for i, b in enumerate(BAD)])
def test_bad_values_give_one_line_naming_file_and_key(tmp_path, keys, value, named):
    path = _write(tmp_path, _set(_user(), keys, value))
    with pytest.raises(FovrayError) as e:
        load_headset(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg and named in msg and "allowed" in msg, msg


def test_bad_files_give_one_line(tmp_path):
    nan = json.dumps(_user()).replace("0.7,", "NaN,", 1)
    cases = {"missing": tmp_path / "nope.json", "directory": tmp_path}
    cases["nan"] = _write(tmp_path, {}, "nan.json")
    cases["nan"].write_text(nan)
    cases["not json"] = _write(tmp_path, {}, "broken.json")
    cases["not json"].write_text('{"schema": ')
    cases["not utf-8"] = tmp_path / "latin.json"
    cases["not utf-8"].write_bytes(b'{"name": "\xe9"}')
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "fifo.json")
        cases["fifo"] = tmp_path / "fifo.json"
    for what, path in cases.items():
        with pytest.raises(FovrayError) as e:
            load_headset(path)
        assert "\n" not in str(e.value) and "allowed" in str(e.value), (what, str(e.value))
    with pytest.raises(FovrayError, match="quest2"):
        load_headset("quest9")


def test_readme_example_loads(tmp_path):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs/headsets.md").read_text()
    block = text.split("```json\n", 1)[1].split("```", 1)[0]
    h = load_headset(_write(tmp_path, json.loads(block), "readme.json"))
    assert h.name == "my-headset" and len(h.left.hidden_area) == 1 and len(h.right.hidden_area) == 0


def test_non_regular_files_are_refused_unread(tmp_path):
    with pytest.raises(FovrayError, match="allowed a regular file"):
        load_headset(tmp_path)
    if hasattr(os, "mkfifo"):  # opening a FIFO to read would block: it must be refused before that
        os.mkfifo(tmp_path / "pipe.json")
        with pytest.raises(FovrayError, match="allowed a regular file"):
            load_headset(tmp_path / "pipe.json")


def test_hidden_area_values_are_plain_numbers(tmp_path):
    for tri in ([[["0", 0], [1, 0], [0, 1]]], [[[True, 0], [1, 0], [0, 1]]], [[[0, 0], [1, 0], [0, 1, 2]]]):
        d = _set(_user(), ("eyes", "right", "hidden_area", "triangles"), tri)
        with pytest.raises(FovrayError, match="eyes.right.hidden_area.triangles"):
            load_headset(_write(tmp_path, d))
    d = _set(_user(), ("eyes", "right", "hidden_area"), {"approximate": "outline", "fraction": 0.1,
                                                          "extents": {"angleLeft": 0.5, "angleRight": 0.4,
                                                                      "angleUp": 0.5, "angleDown": -0.5}})
    with pytest.raises(FovrayError, match="extents.angleRight"):
        load_headset(_write(tmp_path, d))


def test_symmetric_headset_is_the_centred_display():
    from fovray.display.headset_file import symmetric_headset

    h = symmetric_headset(90.0, 64, 48, ipd=0.06)
    e = h.left
    assert e.default_gaze_px() == pytest.approx((32.0, 24.0))
    assert e.angles.tangents() == pytest.approx((-4 / 3, 4 / 3, 1.0, -1.0))
    p = e.intrinsics_params()
    assert p["fx"] == pytest.approx(24.0) and p["fy"] == pytest.approx(24.0)
    assert h.right.pose.position == pytest.approx((0.03, 0, 0)) and h.budget_ms == pytest.approx(1000 / 90)
    for bad in (dict(vfov_deg=0.5), dict(width=7), dict(ipd=-1.0)):
        args = dict(vfov_deg=90.0, width=64, height=48, ipd=0.06) | bad
        with pytest.raises(FovrayError, match="allowed"):
            symmetric_headset(**args)


def test_python_api_is_checked_too():
    with pytest.raises(FovrayError, match="angleRight"):
        _eye(left=30.0, right=20.0)
    with pytest.raises(FovrayError, match="width"):
        _eye(w=4)
    with pytest.raises(FovrayError, match="hidden_area"):
        _eye(hidden_area=np.zeros((2, 2)))
    with pytest.raises(FovrayError, match="hidden_area"):
        _eye(hidden_area=[[[0, 0], [1, 0]], [[0, 0]]])  # ragged
    assert _eye(hidden_area=[]).hidden_area.shape == (0, 3, 2)
    with pytest.raises(FovrayError, match="preset name or a path"):
        load_headset(42)
    with pytest.raises(FovrayError, match="width"):
        _eye().with_size(0, 10)
