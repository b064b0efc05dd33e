"""glTF conformance over generated fixtures, one feature each, on the spec's own small cases:
vertex colours, MASK and BLEND, instancing, morph targets, skins, sampler wrap modes, spot cones,
single-sided materials, negative scale, strips and fans, percent-encoded URIs, quantized and
Draco-compressed attributes, material fields, the warnings for what fovray does not honour, and
the default camera's framing. CPU, tiny images; each expectation is closed-form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from analytic_scenes import HEAD, eye_half, renderer
from gltf_fixtures import Gltf, cube, quad_xy
from fovray.errors import FovrayError
from fovray.render.textures import wrap_index
from fovray.scene import Light, load_scene

W = 48


def lit(scene, lights=(), camera=HEAD):
    scene.camera, scene.lights = camera, list(lights)
    return scene


def render(scene, w=W, **kw):
    kw.setdefault("ambient", 0.0)
    kw.setdefault("background", (0.0, 0.0, 0.0))
    return renderer(scene, w, w, **kw).render()


def at(f, name, point, eye=0, w=W):
    """AOV `name` at the pixel where world `point` projects in `eye`."""
    x, y, _ = f.eyes[eye].project(np.asarray(point, float))
    return eye_half(f.aov(name), eye, w)[int(y), int(x)]


DIRECT = [Light("directional", (1.0, 1.0, 1.0), direction=(0.0, 0.0, -1.0))]


# --- vertex colours --------------------------------------------------------------------------


@pytest.mark.parametrize("form", ["u8 normalized VEC4", "float VEC3"])
def test_vertex_coloured_box(tmp_path, form):
    g = Gltf()
    p, idx = cube((0, 0, -3), 0.5)
    rgb = np.repeat(np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, 0, 1], [0, 1, 1]], np.float32), 4, axis=0)
    col = (g.acc(np.concatenate([rgb, np.ones((24, 1), np.float32)], 1).__mul__(255).astype(np.uint8), normalized=True)
           if form.startswith("u8") else g.acc(rgb))
    m = g.material(pbrMetallicRoughness={"baseColorFactor": [0.5, 1.0, 1.0, 1.0]})
    g.node(mesh=g.mesh(p, idx, material=m, COLOR_0=col))
    s = load_scene(g.write(tmp_path / "box.gltf"))
    assert s.colors is not None and s.colors.shape == (24, 4)
    f = render(lit(s, DIRECT))
    # the +Z face (faces: -X +X -Y +Y -Z +Z; colour 5 = cyan) times the factor
    for eye in (0, 1):
        np.testing.assert_allclose(at(f, "albedo", (0, 0, -2.5), eye), [0.0, 1.0, 1.0], atol=1e-3)
    np.testing.assert_allclose(at(f, "color", (0, 0, -2.5)), [0.0, 1.0, 1.0], atol=1e-3)  # n.l = 1, directional


# --- alpha modes -----------------------------------------------------------------------------

TO_LIGHT_X = Light("directional", (1.0, 1.0, 1.0), direction=(-1 / math.sqrt(2), 0.0, -1 / math.sqrt(2)))


def _masked(tmp_path, mode: str, alpha_left: int = 0):
    """A quad at z = -2 whose left half has texture alpha `alpha_left` (right half opaque), before
    a wall at z = -3 that stops at y = 0.1 (above it: background)."""
    g = Gltf()
    tex = g.texture(np.array([[[255, 255, 255, alpha_left], [255, 255, 255, 255]]], np.uint8),
                    {"magFilter": 9728, "minFilter": 9728})
    front = g.material(pbrMetallicRoughness={"baseColorFactor": [0.9, 0.1, 0.1, 1.0], "baseColorTexture": {"index": tex}},
                       alphaMode=mode, doubleSided=True)
    wall = g.material(pbrMetallicRoughness={"baseColorFactor": [0.2, 0.9, 0.2, 1.0]}, doubleSided=True)
    p, idx, uv = quad_xy(-2.0)
    g.node(mesh=g.mesh(p, idx, material=front, TEXCOORD_0=uv))
    wp_ = np.array([[-5, -5, -3], [5, -5, -3], [5, 0.1, -3], [-5, 0.1, -3]], np.float32)
    g.node(mesh=g.mesh(wp_, [0, 1, 2, 0, 2, 3], material=wall))
    return load_scene(g.write(tmp_path / "mask.gltf"))


def test_masked_quad_shows_what_is_behind_and_lets_shadows_through(tmp_path):
    s = _masked(tmp_path, "MASK")
    assert s.materials[0].alpha_mode == "MASK" and s.materials[0].alpha_cutoff == 0.5
    f = render(lit(s, [TO_LIGHT_X]))
    for eye in (0, 1):
        assert at(f, "material", (0.25, -0.3, -2), eye) == 0  # opaque half: the quad
        assert at(f, "material", (-0.25, -0.3, -2), eye) == 1  # cut-out: the wall behind
        assert at(f, "material", (-0.25, 0.3, -2), eye) == -1  # cut-out, nothing behind: background
    # the light comes from +X+Z: at z = -2 the shadow ray from wall point x passes at x + 1
    wall_lit = 0.2 * math.sqrt(0.5)
    assert at(f, "color", (-1.25, -0.3, -3))[0] == pytest.approx(wall_lit, rel=1e-3)  # through the cut-out
    assert at(f, "color", (-0.8, -0.3, -3))[0] == pytest.approx(0.0, abs=1e-6)  # behind the opaque half
    opaque = render(lit(_masked(tmp_path, "OPAQUE"), [TO_LIGHT_X]))  # the control: the same quad opaque
    assert at(opaque, "material", (-0.25, -0.3, -2)) == 0
    assert at(opaque, "color", (-1.25, -0.3, -3))[0] == pytest.approx(0.0, abs=1e-6)


def test_blend_is_stochastic_coverage_stable_across_frames(tmp_path):
    s = _masked(tmp_path, "BLEND", alpha_left=128)  # left half alpha 0.5, right half 1
    r = renderer(lit(s, DIRECT), W, W, ambient=0.0, background=(0.0, 0.0, 0.0))
    a = r.render().aov("material")[..., 0]
    b = r.render().aov("material")[..., 0]
    np.testing.assert_array_equal(a, b)  # hashed per texel: the same choice every frame
    f = r.render()
    x0, y0, _ = f.eyes[0].project(np.array([-0.45, -0.05, -2.0]))
    x1, y1, _ = f.eyes[0].project(np.array([-0.05, -0.45, -2.0]))
    left = eye_half(a, 0)[int(y0) + 1 : int(y1), int(x0) + 1 : int(x1)]
    frac = float(np.mean(left == 0))
    assert left.size > 40 and 0.3 < frac < 0.7  # about half the quad's texels kept
    assert set(np.unique(left)) <= {0, 1}


# --- instancing, morph targets, skins ---------------------------------------------------------


def test_instanced_grid_of_cubes_counts_its_triangles(tmp_path):
    g = Gltf()
    p, idx = cube((0, 0, 0), 0.25)
    grid = np.stack(np.meshgrid(*[np.arange(5.0)] * 3, indexing="ij"), -1).reshape(-1, 3).astype(np.float32)
    node = g.node(mesh=g.mesh(p, idx), extensions={"EXT_mesh_gpu_instancing": {"attributes": {
        "TRANSLATION": g.acc(grid), "ROTATION": g.acc(np.tile(np.float32([0, 0, 0, 1]), (125, 1))),
        "SCALE": g.acc(np.full((125, 3), 2.0, np.float32))}}})
    g.j["extensionsUsed"] = g.j["extensionsRequired"] = ["EXT_mesh_gpu_instancing"]
    s = load_scene(g.write(tmp_path / "inst.glb", "glb"))
    assert node == 0 and s.triangle_count == 125 * 12
    lo, hi = s.bounds
    np.testing.assert_allclose(lo, [-0.5] * 3, atol=1e-6)  # scale 2 of a 0.5 m cube at the origin
    np.testing.assert_allclose(hi, [4.5] * 3, atol=1e-6)


def test_morphed_triangle_takes_the_default_weights(tmp_path):
    g = Gltf()  # the SimpleMorph case: two targets moving vertex 2
    base = np.float32([[0, 0, 0], [1, 0, 0], [0.5, 0.5, 0]])
    t0 = np.float32([[0, 0, 0], [0, 0, 0], [-1, 0, 0]])
    t1 = np.float32([[0, 0, 0], [0, 0, 0], [1, 1, 0]])
    mi = g.mesh(base, [0, 1, 2])
    g.j["meshes"][mi]["primitives"][0]["targets"] = [{"POSITION": g.acc(t0)}, {"POSITION": g.acc(t1)}]
    g.j["meshes"][mi]["weights"] = [1.0, 0.5]
    g.node(mesh=mi)
    s = load_scene(g.write(tmp_path / "morph.gltf"))
    np.testing.assert_allclose(s.vertices[2], [0.5 - 1 + 0.5, 0.5 + 0.5, 0], atol=1e-6)
    g.j["nodes"][0]["weights"] = [0.0, 0.0]  # the node's weights win over the mesh's
    s = load_scene(g.write(tmp_path / "morph.gltf"))
    np.testing.assert_allclose(s.vertices[2], base[2], atol=1e-6)


def test_skin_is_posed_by_its_joints_in_the_rest_pose_and_warns(tmp_path, capsys):
    g = Gltf()  # the SimpleSkin idea: vertex 2 bound to joint 1, which sits 1 m up and turns 90 deg about Z
    base = np.float32([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    joints = g.acc(np.uint8([[0, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0]]))
    weights = g.acc(np.float32([[1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]))
    ibm = np.stack([np.eye(4), np.eye(4)]).astype(np.float32)
    ibm[1][:3, 3] = [0, -1, 0]  # joint 1's bind: 1 m up
    mi = g.mesh(base, [0, 1, 2], JOINTS_0=joints, WEIGHTS_0=weights)
    j0 = g.node(children=[2], translation=[0, 0, 0])
    skinned = g.node(mesh=mi, skin=0, translation=[100, 0, 0])  # ignored for a skinned mesh, as the spec says
    g.node(root=False, translation=[0, 1, 0], rotation=[0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)])
    g.j["skins"] = [{"joints": [j0, 2], "inverseBindMatrices": g.acc(ibm.transpose(0, 2, 1).reshape(2, 16))}]
    s = load_scene(g.write(tmp_path / "skin.gltf"))
    assert skinned == 1
    np.testing.assert_allclose(s.vertices[:2], base[:2], atol=1e-6)
    np.testing.assert_allclose(s.vertices[2], [0, 1, 0], atol=1e-6)  # at the joint: its turn leaves it there
    err = capsys.readouterr().err
    assert err.count("warning") == 1 and "skin" in err and "rest pose" in err and "skin.gltf" in err


# --- samplers and texture transforms ---------------------------------------------------------

TEX = np.array([[[255, 0, 0, 255], [0, 255, 0, 255]], [[0, 0, 255, 255], [255, 255, 0, 255]]], np.uint8)


@pytest.mark.parametrize("wrap,code", [(10497, 0), (33071, 1), (33648, 2)])
def test_wrap_modes_on_a_uv_tiled_quad(tmp_path, wrap, code):
    g = Gltf()
    tex = g.texture(TEX, {"magFilter": 9728, "minFilter": 9728, "wrapS": wrap, "wrapT": wrap})
    m = g.material(pbrMetallicRoughness={"baseColorFactor": [1, 1, 1, 1], "baseColorTexture": {"index": tex}})
    p, idx, uv = quad_xy(-2.0, half=1.0, uv_max=3.0)  # three tiles each way
    g.node(mesh=g.mesh(p, idx, material=m, TEXCOORD_0=uv))
    s = load_scene(g.write(tmp_path / "wrap.gltf"))
    assert s.materials[0].wrap == (wrap, wrap) and s.materials[0].filter == (9728, 9728)
    f = render(lit(s, DIRECT), w=64)
    linear = TEX[..., :3] / 255.0  # 0 and 1 are their own sRGB decoding
    checked = 0
    for u in np.arange(0.25, 3.0, 0.5):
        for v in np.arange(0.25, 3.0, 0.5):
            point = (-1 + 2 * u / 3, 1 - 2 * v / 3, -2)
            col = int(wrap_index(int(math.floor(u * 2)), 2, code))
            row = int(wrap_index(int(math.floor(v * 2)), 2, code))
            np.testing.assert_allclose(at(f, "albedo", point, w=64), linear[row, col], atol=1e-3, err_msg=f"uv {(u, v)}")
            checked += 1
    assert checked == 36


def test_texture_transform_honoured_when_only_used(tmp_path):
    g = Gltf()
    tex = g.texture(TEX[:1], {"magFilter": 9728, "minFilter": 9728})  # red | green
    m = g.material(pbrMetallicRoughness={"baseColorFactor": [1, 1, 1, 1], "baseColorTexture": {
        "index": tex, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0]}}}})
    p, idx, uv = quad_xy(-2.0)
    g.node(mesh=g.mesh(p, idx, material=m, TEXCOORD_0=uv))
    g.j["extensionsUsed"] = ["KHR_texture_transform"]
    s = load_scene(g.write(tmp_path / "tt.gltf"))
    assert s.materials[0].uv_transform.offset == (0.5, 0.0)
    f = render(lit(s, DIRECT))
    np.testing.assert_allclose(at(f, "albedo", (-0.25, 0, -2)), [0, 1, 0], atol=1e-3)  # u 0.25 -> 0.75: green
    np.testing.assert_allclose(at(f, "albedo", (0.25, 0, -2)), [1, 0, 0], atol=1e-3)  # u 0.75 -> 1.25: red


# --- lights ------------------------------------------------------------------------------------


def _spot_file(tmp_path, rng=None):
    g = Gltf()
    wall = np.float32([[-5, -5, -2], [5, -5, -2], [5, 5, -2], [-5, 5, -2]])
    g.node(mesh=g.mesh(wall, [0, 1, 2, 0, 2, 3], material=g.material(pbrMetallicRoughness={"baseColorFactor": [0.5, 0.5, 0.5, 1]})))
    spot = {"type": "spot", "intensity": 8.0, "spot": {"innerConeAngle": 0.15, "outerConeAngle": 0.3}}
    if rng is not None:
        spot["range"] = rng
    g.j["extensions"] = {"KHR_lights_punctual": {"lights": [spot]}}
    g.j["extensionsUsed"] = ["KHR_lights_punctual"]
    g.node(extensions={"KHR_lights_punctual": {"light": 0}})  # at the origin, shining down -Z
    return load_scene(g.write(tmp_path / "spot.gltf"))


def test_spot_cone_lit_inside_dark_outside(tmp_path):
    s = _spot_file(tmp_path)
    (spot,) = s.lights
    assert spot.kind == "spot" and spot.inner_cone == 0.15 and spot.outer_cone == 0.3
    s.camera = HEAD
    f = render(s)
    co, ci = math.cos(0.3), math.cos(0.15)

    def expected(angle):
        d = 2.0 / math.cos(angle)
        cone = min(max((math.cos(angle) - co) / (ci - co), 0.0), 1.0) ** 2  # the spec's sample code
        return 0.5 * 8.0 / d ** 2 * math.cos(angle) * cone

    for angle in (0.0, 0.1, 0.22, 0.27, 0.35, 0.45):
        point = (2.0 * math.tan(angle), 0.0, -2.0)
        got = at(f, "color", point)[0]
        x, _, _ = f.eyes[0].project(np.asarray(point))
        # the pixel centre's angle, not the point's: the image is 48 px wide
        c = f.eyes[0].ray_direction(np.array([int(x) + 0.5]), np.array([int(f.eyes[0].project(np.asarray(point))[1]) + 0.5]))[0]
        hit = f.eyes[0].position + c * (-2.0 - f.eyes[0].position[2]) / c[2]
        true_angle = math.atan2(math.hypot(hit[0], hit[1]), 2.0)
        assert got == pytest.approx(expected(true_angle), rel=2e-3, abs=1e-6), f"angle {angle}"
    assert at(f, "color", (0, 0, -2))[0] > 0.9 and at(f, "color", (2 * math.tan(0.4), 0, -2))[0] == 0.0


def test_spot_range_windows_the_light(tmp_path):
    s = _spot_file(tmp_path, rng=1.5)  # the wall is 2 m away: out of range
    assert s.lights[0].range == 1.5
    s.camera = HEAD
    assert at(render(s), "color", (0, 0, -2))[0] == 0.0


# --- faces: single-sided, negative scale, strips and fans --------------------------------------


@pytest.mark.parametrize("double_sided,facing,scale,visible", [
    (False, "front", 1, True), (False, "back", 1, False), (True, "back", 1, True),
    (False, "front", -1, True), (False, "back", -1, False),  # the mirroring node's winding is flipped back
])
def test_double_sided_false_culls_back_faces(tmp_path, double_sided, facing, scale, visible):
    g = Gltf()
    p, idx, _ = quad_xy(-2.0)
    if facing == "back":
        idx = idx.reshape(-1, 3)[:, ::-1].reshape(-1)
    if scale < 0:  # mirror in x, and mirror the quad's own x so that it lands where it was
        p = p * np.float32([-1, 1, 1])
        idx = idx.reshape(-1, 3)[:, ::-1].reshape(-1)
    m = g.material(doubleSided=double_sided)
    g.node(mesh=g.mesh(p, idx, material=m), scale=[scale, 1, 1])
    s = load_scene(g.write(tmp_path / "sided.gltf"))
    assert s.materials[0].double_sided is double_sided
    f = render(lit(s, DIRECT))
    assert bool(at(f, "material", (0, 0, -2))[0] == 0) is visible


@pytest.mark.parametrize("mode,order", [(5, [0, 1, 3, 2]), (6, [0, 1, 2, 3])])
def test_triangle_strip_and_fan_become_two_front_facing_triangles(tmp_path, mode, order):
    g = Gltf()
    p, _, _ = quad_xy(0.0)
    g.node(mesh=g.mesh(p, order, mode=mode))
    s = load_scene(g.write(tmp_path / "strip.gltf"))
    assert s.triangle_count == 2
    v = s.vertices[s.indices].astype(np.float64)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert (n[:, 2] > 0).all()  # counter-clockwise from +Z, as the list would be
    assert abs(0.5 * np.linalg.norm(n, axis=1).sum() - 1.0) < 1e-6  # the whole quad


# --- files: URIs, quantization, Draco, images --------------------------------------------------


def test_percent_encoded_uri_is_decoded(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(quad_xy()[0], quad_xy()[1]))
    (tmp_path / "Box With Spaces.bin").write_bytes(g.data)
    g.j["buffers"][0]["uri"] = "Box%20With%20Spaces.bin"
    (tmp_path / "spaces.gltf").write_text(json.dumps(g.j))
    s = load_scene(tmp_path / "spaces.gltf")
    assert s.triangle_count == 2 and any(x.endswith("Box With Spaces.bin") for x in s.input_files)


def test_quantized_attributes_are_dequantised(tmp_path):
    g = Gltf()  # KHR_mesh_quantization: normalized shorts, scaled back by the node
    pos = np.int16([[-32767, -32767, 0], [32767, -32767, 0], [32767, 32767, 0], [-32767, 32767, 0]])
    uv = np.uint8([[0, 255], [255, 255], [255, 0], [0, 0]])
    nrm = np.int8([[0, 0, 127]] * 4)
    g.node(mesh=g.mesh(g.acc(pos, normalized=True, minmax=True), [0, 1, 2, 0, 2, 3],
                       TEXCOORD_0=g.acc(uv, normalized=True), NORMAL=g.acc(nrm, normalized=True)), scale=[2, 2, 2])
    g.j["extensionsUsed"] = g.j["extensionsRequired"] = ["KHR_mesh_quantization"]
    s = load_scene(g.write(tmp_path / "quant.glb", "glb"))
    np.testing.assert_allclose(s.vertices, [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]], atol=1e-6)
    np.testing.assert_allclose(s.uvs, [[0, 1], [1, 1], [1, 0], [0, 0]], atol=1e-6)
    np.testing.assert_allclose(s.normals, [[0, 0, 1]] * 4, atol=1e-6)


def test_draco_compressed_primitive(tmp_path):
    DracoPy = pytest.importorskip("DracoPy")
    p, idx, uv = quad_xy(-2.0)
    blob = DracoPy.encode(p, idx.reshape(-1, 3), tex_coord=uv.astype(np.float64), preserve_order=True,
                          quantization_bits=16, tex_coord_quantization_bits=16)
    ids = {a["attribute_type"]: a["unique_id"] for a in DracoPy.decode(blob).attributes}
    g = Gltf()
    view = g.view(blob)
    g.j["accessors"] = [{"componentType": 5126, "count": 4, "type": "VEC3", "min": p.min(0).tolist(), "max": p.max(0).tolist()},
                        {"componentType": 5126, "count": 4, "type": "VEC2"}, {"componentType": 5125, "count": 6, "type": "SCALAR"}]
    g.j["meshes"] = [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "extensions": {
        "KHR_draco_mesh_compression": {"bufferView": view, "attributes": {"POSITION": ids[0], "TEXCOORD_0": ids[3]}}}}]}]
    g.node(mesh=0)
    g.j["extensionsUsed"] = g.j["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    s = load_scene(g.write(tmp_path / "draco.glb", "glb"))
    assert s.triangle_count == 2
    np.testing.assert_allclose(np.sort(s.vertices, axis=0), np.sort(p, axis=0), atol=1e-3)
    f = render(lit(s, DIRECT))
    assert at(f, "material", (0.2, 0.2, -2)) == 0 and at(f, "material", (0.7, 0, -2)) == -1


def test_ktx2_image_is_named_and_an_unused_missing_map_only_warns(tmp_path, capsys):
    g = Gltf()
    g.j["images"] = [{"uri": "gone.png"}, {"uri": "data:image/ktx2;base64,q0tUWCAyMLsNChoK", "mimeType": "image/ktx2"}]
    g.j["textures"] = [{"source": 0}, {"source": 1}]
    m = g.material(normalTexture={"index": 0}, pbrMetallicRoughness={"metallicRoughnessTexture": {"index": 0}})
    g.node(mesh=g.mesh(*quad_xy()[:2], material=m))
    s = load_scene(g.write(tmp_path / "maps.gltf"))
    assert s.materials[0].normal_texture == -1 and s.materials[0].metallic_roughness_texture == -1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("maps.gltf" in e and "warning" in e and "gone.png" in e for e in err)
    g.j["materials"][0]["pbrMetallicRoughness"] = {"baseColorTexture": {"index": 1}}
    with pytest.raises(FovrayError) as ei:
        load_scene(g.write(tmp_path / "maps.gltf"))
    assert "KTX2" in str(ei.value) and "\n" not in str(ei.value)


def test_material_fields_and_emissive_strength(tmp_path):
    g = Gltf()
    m = g.material(pbrMetallicRoughness={"roughnessFactor": 0.3}, emissiveFactor=[1.0, 0.5, 0.0], alphaMode="MASK",
                   alphaCutoff=0.25, doubleSided=True, extensions={"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}})
    g.node(mesh=g.mesh(*quad_xy()[:2], material=m))
    g.node(mesh=g.mesh(*quad_xy(1.0)[:2]))  # no material: glTF's default one
    mat, default = load_scene(g.write(tmp_path / "mat.gltf")).materials
    assert (mat.metallic, mat.roughness, mat.emissive) == (1.0, 0.3, (4.0, 2.0, 0.0))  # metallicFactor defaults to 1
    assert (mat.alpha_mode, mat.alpha_cutoff, mat.double_sided, mat.emits) == ("MASK", 0.25, True, True)
    assert default.metallic == 1.0 and default.double_sided is False


def test_features_without_meaning_for_fovray_warn_once_each(tmp_path, capsys):
    g = Gltf()
    g.node(mesh=g.mesh(*quad_xy()[:2]))
    g.node(mesh=g.mesh(quad_xy()[0], [0, 1, 1, 2], mode=1))  # lines
    g.j["extensionsUsed"] = ["KHR_materials_clearcoat"]
    g.j["animations"] = [{"channels": [], "samplers": []}]
    s = load_scene(g.write(tmp_path / "extra.gltf"))
    assert s.triangle_count == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all("extra.gltf" in e for e in err)
    assert any("KHR_materials_clearcoat" in e for e in err) and any("animations" in e for e in err)
    assert any("line" in e for e in err)


# --- framing ------------------------------------------------------------------------------------


def test_a_7mm_model_is_seen_by_both_eyes(tmp_path):
    g = Gltf()
    p, idx = cube((0, 0, 0), 0.0035)
    g.node(mesh=g.mesh(p, idx))
    s = load_scene(g.write(tmp_path / "tiny.gltf"))
    f = render(s, w=64)
    mat = f.aov("material")[..., 0]
    for eye in (0, 1):
        assert (eye_half(mat, eye, 64) == 0).sum() >= 4, f"eye {eye} does not see the model"


@pytest.mark.parametrize("plane", ["xz", "yz", "xy"])
def test_a_flat_model_is_not_framed_edge_on(tmp_path, plane):
    g = Gltf()
    p, idx, _ = quad_xy(0.0)
    order = {"xz": [0, 2, 1], "yz": [2, 0, 1], "xy": [0, 1, 2]}[plane]
    g.node(mesh=g.mesh(p[:, order], idx, material=g.material(doubleSided=True)))
    s = load_scene(g.write(tmp_path / "flat.gltf"))
    f = render(s, w=32)
    covered = float(np.mean(f.aov("material")[..., 0] == 0))
    assert covered > 0.1, f"{plane}: {covered:.3f} of the pixels see the model"


def test_an_emissive_quad_glows_without_lights(tmp_path):
    g = Gltf()
    m = g.material(emissiveFactor=[0.5, 0.25, 0.0], extensions={"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}})
    g.node(mesh=g.mesh(*quad_xy(-2.0)[:2], material=m))
    g.j["extensionsUsed"] = ["KHR_materials_emissive_strength"]
    f = render(lit(load_scene(g.write(tmp_path / "glow.gltf"))))
    np.testing.assert_allclose(at(f, "color", (0, 0, -2)), [1.0, 0.5, 0.0], atol=1e-6)
